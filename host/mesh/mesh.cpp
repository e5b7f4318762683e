#include "host/mesh/mesh.h"

#include <algorithm>
#include <cerrno>
#include <cfloat>
#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string_view>
#include <unordered_map>

// OpenMesh's property containers trip GCC 12's -Wmaybe-uninitialized inside std::vector
// when its templates are instantiated here; the warning is about OpenMesh's code.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
#include <OpenMesh/Core/IO/MeshIO.hh>
#include <OpenMesh/Core/Mesh/PolyMesh_ArrayKernelT.hh>

#include "host/common/errors.h"
#include "host/mesh/mesh_header.h"

namespace clshade {
namespace {

struct MeshTraits : public OpenMesh::DefaultTraits {
    using Point = OpenMesh::Vec3f;
    using Normal = OpenMesh::Vec3f;
    using TexCoord2D = OpenMesh::Vec2f;
};
// A polygon mesh, triangulated here: OpenMesh's TriMesh splits a polygon into triangles
// before its reader assigns the per-corner texture coordinates, and then walks the wrong
// halfedges, leaving uninitialised UVs at the corners of the diagonals.
using OMesh = OpenMesh::PolyMesh_ArrayKernelT<MeshTraits>;

bool is_supported_extension(std::string ext)
{
    for (char& c : ext)
        c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return ext == ".obj" || ext == ".ply" || ext == ".off" || ext == ".stl";
}

// OpenMesh reports problems on its own log streams; clshade reports them itself.
void silence_openmesh()
{
    static bool done = [] {
        omerr().disable();
        omlog().disable();
        omout().disable();
        return true;
    }();
    (void)done;
}

// ---- Checks of the file before OpenMesh reads it -------------------------------------
//
// OpenMesh's readers drop, without a word, faces whose vertex indices are out of range
// and vertices whose coordinates do not parse as a float (nan, inf, 1e999): a broken file
// would render with holes, or fail later as "no faces". So the file is scanned here first
// (OBJ, ASCII OFF, PLY in all three encodings, STL in both) and refused naming the line,
// the field and the value at fault.

std::string read_whole_file(const std::filesystem::path& file)
{
    std::ifstream in(file, std::ios::binary);
    if (!in)
        throw input_error(file.string(), ": cannot read mesh file: ", std::strerror(errno));
    std::ostringstream text;
    text << in.rdbuf();
    return text.str();
}

bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\v' || c == '\f'; }

// The whitespace-separated tokens of one line, without a trailing '#' comment. The views
// point into a null-terminated buffer, so strtod/strtol may be called on them directly.
void tokens_of(std::string_view line, std::vector<std::string_view>& out, bool comments = true)
{
    out.clear();
    size_t i = 0;
    while (i < line.size()) {
        while (i < line.size() && is_space(line[i]))
            ++i;
        if (i == line.size() || (comments && line[i] == '#'))
            break;
        size_t start = i;
        while (i < line.size() && !is_space(line[i]))
            ++i;
        out.push_back(line.substr(start, i - start));
    }
}

// Calls visit(line_number, line) for each line of text (1-based numbers); stops when
// visit returns false.
template <typename Visit>
void for_each_line(const std::string& text, Visit visit)
{
    size_t number = 1, from = 0;
    while (from < text.size()) {
        size_t end = text.find('\n', from);
        if (end == std::string::npos)
            end = text.size();
        if (!visit(number, std::string_view(text).substr(from, end - from)))
            return;
        from = end + 1;
        ++number;
    }
}

std::string quoted(std::string_view token)
{
    std::string s(token.substr(0, 40));
    return "\"" + s + (token.size() > 40 ? "...\"" : "\"");
}

// A coordinate as OpenMesh stores it (float): throws unless the whole token is a decimal
// number that is finite in float. where() names the place (built only for the message).
// Decimal only: strtod also reads hexadecimal ("0x1p3"), but OpenMesh's readers use
// operator>>, which stops at the 'x', so it would drop or misread the vertex.
template <typename Where>
double checked_coordinate(std::string_view token, Where where)
{
    char* end = nullptr;
    double value = std::strtod(token.data(), &end);
    if (end != token.data() + token.size())
        throw input_error(where(), ": ", quoted(token), " is not a number, expected a finite number");
    if (!std::isfinite(value) || std::fabs(value) > FLT_MAX)
        throw input_error(where(), ": ", quoted(token), " is not finite (as a float), expected a finite number");
    if (token.find_first_not_of("0123456789+-.eE") != std::string_view::npos)
        throw input_error(where(), ": ", quoted(token), " is not a decimal number, expected digits, sign, "
                          "point and exponent only");
    return value;
}

// A whole number token (an index or a count); false when the token is not one.
bool parse_integer(std::string_view token, long long& value)
{
    if (token.empty())
        return false;
    char* end = nullptr;
    errno = 0;
    value = std::strtoll(token.data(), &end, 10);
    return end == token.data() + token.size() && errno == 0;
}

void check_obj(const std::string& text, const std::string& name)
{
    static const char* const kind_name[3] = {"vertex", "texture coordinate", "normal"};
    static const char* const kind_plural[3] = {"vertices", "texture coordinates", "normals"};
    long long count[3] = {0, 0, 0}; // v, vt, vn seen so far
    // References past the count seen so far (OBJ allows forward references), checked at
    // the end against the file's totals.
    struct Forward {
        size_t line;
        int kind;
        long long index;
    };
    std::vector<Forward> forward;
    std::vector<std::string_view> t;
    for_each_line(text, [&](size_t line, std::string_view text_line) {
        // Every token, '#' included: OpenMesh reads face lines whole ("f 1 2 3 # 4" has four
        // vertices for it, and "#/2" gives vertex -1), so a comment is cut off below only
        // from the other lines.
        tokens_of(text_line, t, false);
        if (t.empty() || t[0][0] == '#')
            return true;
        if (t[0] != "f")
            t.erase(std::find_if(t.begin(), t.end(), [](std::string_view s) { return s[0] == '#'; }), t.end());
        // OpenMesh trims only " \t\r\n" and then skips a line that still starts with white
        // space, so a '\v' or '\f' there would hide a "v" or "f" line from it but not from
        // this count, and shift every index after it.
        const size_t first = text_line.find_first_not_of(" \t\r\n");
        if (text_line[first] == '\v' || text_line[first] == '\f')
            throw input_error(name, ": line ", line, ": starts with a ",
                              text_line[first] == '\v' ? "vertical tab" : "form feed",
                              ", expected a keyword (OpenMesh would skip the line)");
        auto where = [&] { return name + ": line " + std::to_string(line) + ": " + std::string(t[0]); };
        const int kind = t[0] == "v" ? 0 : t[0] == "vt" ? 1 : t[0] == "vn" ? 2 : -1;
        if (kind >= 0) {
            const size_t needed = kind == 1 ? 1 : 3;
            if (t.size() < needed + 1)
                throw input_error(where(), ": ", t.size() - 1, " numbers, expected ", needed,
                                  kind == 1 ? " or more" : "");
            for (size_t k = 1; k <= std::min<size_t>(t.size() - 1, 3); ++k)
                checked_coordinate(t[k], where);
            ++count[kind];
        } else if (t[0] == "f") {
            if (t.size() < 4)
                throw input_error(where(), ": ", t.size() - 1, " vertices, expected 3 or more");
            for (size_t k = 1; k < t.size(); ++k) {
                // v, v/vt, v//vn or v/vt/vn
                std::string_view ref = t[k];
                for (int part = 0; part < 3 && !ref.empty(); ++part) {
                    size_t slash = ref.find('/');
                    std::string_view field = ref.substr(0, slash);
                    ref = slash == std::string_view::npos ? std::string_view() : ref.substr(slash + 1);
                    if (field.empty() && part > 0)
                        continue;
                    // strtoll stops at the '/' or the space; the field must be all of it.
                    long long index = 0;
                    char* end = nullptr;
                    index = std::strtoll(field.data(), &end, 10);
                    if (field.empty() || end != field.data() + field.size() || index == 0)
                        throw input_error(where(), ": ", quoted(t[k]), ": ", kind_name[part], " index ",
                                          quoted(field), ", expected a whole number other than 0",
                                          field.find('#') != std::string_view::npos
                                              ? " (a face line cannot hold a comment)"
                                              : "");
                    if (index < 0 && count[part] + index < 0)
                        throw input_error(where(), ": ", kind_name[part], " index ", index,
                                          " is out of range, expected -1 to -", count[part], " (",
                                          count[part], " ", kind_plural[part], " before this line)");
                    if (index > count[part])
                        forward.push_back({line, part, index});
                }
            }
        }
        return true;
    });
    for (const Forward& f : forward)
        if (f.index > count[f.kind])
            throw input_error(name, ": line ", f.line, ": f: ", kind_name[f.kind], " index ", f.index,
                              " is out of range, expected 1 to ", count[f.kind], " (the file has ",
                              count[f.kind], " ", kind_plural[f.kind], ")");
}

void check_off(const std::string& text, const std::string& name)
{
    // Header: [ST][C][N][4][n]OFF [BINARY], then "vertices faces edges", then one vertex
    // per line (position first), then one face per line ("k i0 ... ik-1 [colour]").
    enum { Header, Counts, Vertices, Faces, Done } state = Header;
    long long vertices = 0, faces = 0, seen = 0;
    size_t last_line = 0;
    bool skip = false;
    std::vector<std::string_view> t;
    for_each_line(text, [&](size_t line, std::string_view text_line) {
        last_line = line;
        tokens_of(text_line, t);
        if (t.empty())
            return true;
        auto where = [&] { return name + ": line " + std::to_string(line); };
        size_t first = 0;
        if (state == Header) {
            std::string_view h = t[0];
            if (h.size() < 3 || h.substr(h.size() - 3) != "OFF")
                throw input_error(where(), ": header ", quoted(h), ", expected OFF (or COFF, NOFF, STOFF...)");
            std::string_view prefix = h.substr(0, h.size() - 3);
            // 4D and n-dimensional OFF and binary OFF: left to OpenMesh.
            if (prefix.find('4') != std::string_view::npos || prefix.find('n') != std::string_view::npos ||
                (t.size() > 1 && t[1] == "BINARY")) {
                skip = true;
                return false;
            }
            state = Counts;
            first = 1;
            if (t.size() == 1)
                return true;
        }
        if (state == Counts) {
            if (t.size() < first + 2 || !parse_integer(t[first], vertices) ||
                !parse_integer(t[first + 1], faces) || vertices < 0 || faces < 0)
                throw input_error(where(), ": counts ", quoted(text_line),
                                  ", expected \"VERTICES FACES EDGES\" (whole numbers >= 0)");
            state = vertices > 0 ? Vertices : faces > 0 ? Faces : Done;
            return true;
        }
        if (state == Vertices) {
            if (t.size() < 3)
                throw input_error(where(), ": vertex ", seen, ": ", t.size(),
                                  " numbers, expected x y z");
            for (int k = 0; k < 3; ++k)
                checked_coordinate(t[k], [&] { return where() + ": vertex " + std::to_string(seen); });
            if (++seen == vertices) {
                seen = 0;
                state = faces > 0 ? Faces : Done;
            }
            return true;
        }
        if (state == Faces) {
            long long k = 0;
            if (!parse_integer(t[0], k) || k < 3 || static_cast<long long>(t.size()) < k + 1)
                throw input_error(where(), ": face ", seen, ": ", quoted(text_line),
                                  ", expected a vertex count of 3 or more and that many indices");
            for (long long j = 1; j <= k; ++j) {
                long long index = 0;
                if (!parse_integer(t[j], index) || index < 0 || index >= vertices)
                    throw input_error(where(), ": face ", seen, ": vertex index ", quoted(t[j]),
                                      " is out of range, expected 0 to ", vertices - 1, " (the file has ",
                                      vertices, " vertices)");
            }
            if (++seen == faces)
                state = Done;
            return true;
        }
        return false; // Done: trailing text is OpenMesh's business
    });
    if (!skip && state != Done)
        throw input_error(name, ": the file ends at line ", last_line, " inside the ",
                          state == Faces ? "faces" : state == Vertices ? "vertices" : "header",
                          " (the header declares ", vertices, " vertices and ", faces,
                          " faces), expected the whole mesh");
}

void check_ply(const std::string& text, const std::string& name)
{
    // Property types by name, with their size in bytes.
    auto type_size = [](std::string_view t) -> int {
        if (t == "char" || t == "uchar" || t == "int8" || t == "uint8")
            return 1;
        if (t == "short" || t == "ushort" || t == "int16" || t == "uint16")
            return 2;
        if (t == "int" || t == "uint" || t == "int32" || t == "uint32" || t == "float" || t == "float32")
            return 4;
        if (t == "double" || t == "float64")
            return 8;
        return 0;
    };
    struct Property {
        std::string name, type, count_type; // count_type non-empty for a list
    };
    struct Element {
        std::string name;
        long long count = 0;
        std::vector<Property> properties;
    };
    std::vector<Element> elements;
    std::string format;
    size_t body = std::string::npos;
    std::vector<std::string_view> t;
    for_each_line(text, [&](size_t line, std::string_view text_line) {
        tokens_of(text_line, t, false);
        const std::string where = name + ": header line " + std::to_string(line);
        if (line == 1) {
            if (t.empty() || t[0] != "ply")
                throw input_error(where, ": ", quoted(text_line), ", expected \"ply\"");
            return true;
        }
        if (t.empty() || t[0] == "comment" || t[0] == "obj_info")
            return true;
        if (t[0] == "format" && t.size() >= 2) {
            format = std::string(t[1]);
        } else if (t[0] == "element" && t.size() == 3) {
            Element e;
            e.name = std::string(t[1]);
            if (!parse_integer(t[2], e.count) || e.count < 0)
                throw input_error(where, ": element count ", quoted(t[2]), ", expected a whole number >= 0");
            elements.push_back(e);
        } else if (t[0] == "property" && !elements.empty() &&
                   ((t.size() == 3 && type_size(t[1])) ||
                    (t.size() == 5 && t[1] == "list" && type_size(t[2]) && type_size(t[3])))) {
            Property p;
            p.name = std::string(t.back());
            p.type = std::string(t.size() == 3 ? t[1] : t[3]);
            p.count_type = t.size() == 5 ? std::string(t[2]) : "";
            elements.back().properties.push_back(p);
        } else if (t[0] == "end_header") {
            body = static_cast<size_t>(text_line.data() + text_line.size() - text.data()) + 1;
            return false;
        } else {
            throw input_error(where, ": ", quoted(text_line), ", expected a PLY header line");
        }
        return true;
    });
    if (body == std::string::npos)
        throw input_error(name, ": no end_header line, expected a PLY header");
    const bool ascii = format == "ascii";
    const bool big = format == "binary_big_endian";
    if (!ascii && !big && format != "binary_little_endian")
        throw input_error(name, ": format ", quoted(format),
                          ", expected ascii, binary_little_endian or binary_big_endian");
    long long vertex_count = 0;
    for (const Element& e : elements)
        if (e.name == "vertex")
            vertex_count = e.count;

    // Reads the next value of `type` from the body; where() names it in messages.
    const bool little_host = [] {
        uint16_t one = 1;
        unsigned char c;
        std::memcpy(&c, &one, 1);
        return c == 1;
    }();
    size_t at = body;
    auto next = [&](const std::string& type, auto where) -> double {
        if (ascii) {
            while (at < text.size() && is_space(text[at]))
                ++at;
            size_t start = at;
            while (at < text.size() && !is_space(text[at]))
                ++at;
            if (start == at)
                throw input_error(where(), ": the file ends early, expected a value");
            return checked_coordinate(std::string_view(text.data() + start, at - start), where);
        }
        const int size = type_size(type);
        if (at + size > text.size())
            throw input_error(where(), ": the file ends early, expected a ", type);
        unsigned char b[8];
        std::memcpy(b, text.data() + at, size);
        at += size;
        if (big == little_host)
            std::reverse(b, b + size);
        if (type == "float" || type == "float32") {
            float f;
            std::memcpy(&f, b, 4);
            return f;
        }
        if (type == "double" || type == "float64") {
            double d;
            std::memcpy(&d, b, 8);
            return d;
        }
        uint64_t u = 0;
        std::memcpy(&u, b, size); // little-endian host after the swap above
        const bool negative = type[0] != 'u' && ((u >> (8 * size - 1)) & 1);
        if (negative && size < 8)
            u |= ~uint64_t(0) << (8 * size); // sign-extend
        return negative ? static_cast<double>(static_cast<int64_t>(u)) : static_cast<double>(u);
    };
    for (const Element& e : elements) {
        const bool is_vertex = e.name == "vertex", is_face = e.name == "face";
        for (long long i = 0; i < e.count; ++i) {
            for (const Property& p : e.properties) {
                auto field = [&] { return name + ": " + e.name + " " + std::to_string(i) + ": " + p.name; };
                if (p.count_type.empty()) {
                    double v = next(p.type, field);
                    if (is_vertex && (p.name == "x" || p.name == "y" || p.name == "z") &&
                        (!std::isfinite(v) || std::fabs(v) > FLT_MAX))
                        throw input_error(field(), ": ", v, " is not finite, expected a finite number");
                    continue;
                }
                double n = next(p.count_type, field);
                if (!(n >= 0 && n == std::floor(n) && n < 1e6))
                    throw input_error(field(), ": list length ", n, ", expected a whole number >= 0");
                const bool indices = is_face && (p.name == "vertex_indices" || p.name == "vertex_index");
                if (indices && n < 3)
                    throw input_error(field(), ": ", n, " vertices, expected 3 or more");
                for (long long k = 0; k < static_cast<long long>(n); ++k) {
                    double v = next(p.type, field);
                    if (indices && !(v >= 0 && v < static_cast<double>(vertex_count) && v == std::floor(v)))
                        throw input_error(field(), ": vertex index ", v, " is out of range, expected 0 to ",
                                          vertex_count - 1, " (the file has ", vertex_count, " vertices)");
                }
            }
        }
    }
}

void check_stl(const std::string& text, const std::string& name)
{
    // Binary when the size matches the triangle count in the header (as OpenMesh decides).
    if (text.size() >= 84) {
        uint32_t n = 0;
        std::memcpy(&n, text.data() + 80, 4);
        if (84 + 50 * static_cast<uint64_t>(n) == text.size()) {
            for (uint32_t t = 0; t < n; ++t)
                for (int k = 0; k < 9; ++k) {
                    float f;
                    std::memcpy(&f, text.data() + 84 + 50 * static_cast<size_t>(t) + 12 + 4 * k, 4);
                    if (!std::isfinite(f))
                        throw input_error(name, ": triangle ", t, ": vertex ", k / 3, ": coordinate ",
                                          f, " is not finite, expected a finite number");
                }
            return;
        }
    }
    std::vector<std::string_view> t;
    for_each_line(text, [&](size_t line, std::string_view text_line) {
        tokens_of(text_line, t, false);
        if (!t.empty() && t[0] == "vertex") {
            auto where = [&] { return name + ": line " + std::to_string(line) + ": vertex"; };
            if (t.size() < 4)
                throw input_error(where(), ": ", t.size() - 1, " numbers, expected x y z");
            for (int k = 1; k <= 3; ++k)
                checked_coordinate(t[k], where);
        }
        return true;
    });
}

void check_mesh_file(const std::filesystem::path& file, std::string ext)
{
    for (char& c : ext)
        c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    const std::string text = read_whole_file(file);
    const std::string name = file.string();
    if (ext == ".obj")
        check_obj(text, name);
    else if (ext == ".off")
        check_off(text, name);
    else if (ext == ".ply")
        check_ply(text, name);
    else if (ext == ".stl")
        check_stl(text, name);
}

} // namespace

void compute_vertex_normals(Mesh& mesh)
{
    std::vector<glm::dvec3> sum(mesh.positions.size(), glm::dvec3(0));
    for (size_t t = 0; t < mesh.triangle_count(); ++t) {
        uint32_t a = mesh.indices[3 * t], b = mesh.indices[3 * t + 1], c = mesh.indices[3 * t + 2];
        glm::dvec3 pa(mesh.positions[a]), pb(mesh.positions[b]), pc(mesh.positions[c]);
        glm::dvec3 n = glm::cross(pb - pa, pc - pa); // length = twice the area
        sum[a] += n;
        sum[b] += n;
        sum[c] += n;
    }
    mesh.normals.resize(mesh.positions.size());
    for (size_t i = 0; i < sum.size(); ++i) {
        double len = glm::length(sum[i]);
        mesh.normals[i] = len > 0 ? glm::vec3(sum[i] / len) : glm::vec3(0);
    }
}

void validate_mesh(const Mesh& mesh, const std::string& what)
{
    if (mesh.indices.empty() || mesh.indices.size() % 3 != 0)
        throw input_error(what, ": the mesh has no faces, expected at least one triangle");
    for (size_t i = 0; i < mesh.positions.size(); ++i) {
        const glm::vec3& p = mesh.positions[i];
        if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
            throw input_error(what, ": vertex ", i, ": position (", p.x, ", ", p.y, ", ", p.z,
                              ") is not finite, expected finite coordinates");
    }
    for (size_t i = 0; i < mesh.indices.size(); ++i)
        if (mesh.indices[i] >= mesh.positions.size())
            throw input_error(what, ": face ", i / 3, ": vertex index ", mesh.indices[i],
                              " is out of range, expected < ", mesh.positions.size());
    if (mesh.normals.size() != mesh.positions.size() || mesh.uvs.size() != mesh.positions.size())
        throw input_error(what, ": ", mesh.normals.size(), " normals and ", mesh.uvs.size(),
                          " uvs for ", mesh.positions.size(), " vertices, expected one each");
}

Mesh load_mesh(const std::filesystem::path& file, size_t max_bytes)
{
    silence_openmesh();
    const std::string name = file.string();
    std::error_code ec;
    if (!std::filesystem::is_regular_file(file, ec))
        throw input_error(name, ": cannot open mesh file (",
                          std::filesystem::exists(file, ec) ? "not a regular file" : "no such file",
                          ")");
    if (!is_supported_extension(file.extension().string()))
        throw input_error(name, ": unknown mesh format \"", file.extension().string(),
                          "\", expected .obj, .ply, .off or .stl");
    {
        std::FILE* probe = std::fopen(name.c_str(), "rb");
        if (probe == nullptr)
            throw input_error(name, ": cannot read mesh file: ", std::strerror(errno));
        std::fclose(probe);
    }
    check_mesh_size(file, max_bytes); // before anything reads or reserves for the whole file
    check_mesh_file(file, file.extension().string());
    check_off_reads(file);

    OMesh om;
    om.request_vertex_normals();
    om.request_vertex_texcoords2D();
    om.request_halfedge_texcoords2D();
    OpenMesh::IO::Options options = OpenMesh::IO::Options::VertexNormal |
                                    OpenMesh::IO::Options::VertexTexCoord |
                                    OpenMesh::IO::Options::FaceTexCoord;
    if (!OpenMesh::IO::read_mesh(om, name, options))
        throw input_error(name, ": not a readable mesh (OpenMesh could not parse it)");
    if (om.n_faces() == 0)
        throw input_error(name, ": the mesh has no faces, expected at least one polygon");

    Mesh mesh;
    const bool file_normals = options.check(OpenMesh::IO::Options::VertexNormal);
    const bool corner_uvs = options.check(OpenMesh::IO::Options::FaceTexCoord);
    const bool vertex_uvs = options.check(OpenMesh::IO::Options::VertexTexCoord);
    mesh.has_normals = file_normals;
    mesh.has_uvs = corner_uvs || vertex_uvs;

    // One output vertex per distinct (OpenMesh vertex, texture coordinate bits) pair.
    struct Corner {
        uint32_t vertex, u_bits, v_bits;
        bool operator==(const Corner& o) const
        {
            return vertex == o.vertex && u_bits == o.u_bits && v_bits == o.v_bits;
        }
    };
    struct CornerHash {
        size_t operator()(const Corner& c) const
        {
            return (static_cast<size_t>(c.vertex) * 0x9E3779B97F4A7C15ull) ^
                   (static_cast<size_t>(c.u_bits) * 0xC2B2AE3D27D4EB4Full) ^ c.v_bits;
        }
    };
    std::unordered_map<Corner, uint32_t, CornerHash> remap;
    std::vector<uint32_t> source; // per output vertex: its OpenMesh vertex
    remap.reserve(om.n_vertices() * 2);
    mesh.indices.reserve(om.n_faces() * 3);
    std::vector<uint32_t> polygon; // output vertices of one face's corners
    for (const auto& face : om.faces()) {
        polygon.clear();
        for (const auto& he : om.fh_range(face)) {
            auto vh = om.to_vertex_handle(he);
            OpenMesh::Vec2f uv(0, 0);
            if (corner_uvs)
                uv = om.texcoord2D(he);
            else if (vertex_uvs)
                uv = om.texcoord2D(vh);
            Corner corner{static_cast<uint32_t>(vh.idx()), 0, 0};
            std::memcpy(&corner.u_bits, &uv[0], 4);
            std::memcpy(&corner.v_bits, &uv[1], 4);
            auto [it, inserted] =
                remap.try_emplace(corner, static_cast<uint32_t>(mesh.positions.size()));
            if (inserted) {
                const auto& p = om.point(vh);
                const auto& n = om.normal(vh);
                mesh.positions.emplace_back(p[0], p[1], p[2]);
                mesh.normals.emplace_back(n[0], n[1], n[2]);
                mesh.uvs.emplace_back(uv[0], uv[1]);
                source.push_back(corner.vertex);
            }
            polygon.push_back(it->second);
        }
        // A fan from the first corner, as OpenMesh's TriMesh triangulates.
        for (size_t k = 1; k + 1 < polygon.size(); ++k)
            mesh.indices.insert(mesh.indices.end(), {polygon[0], polygon[k], polygon[k + 1]});
    }
    // Normals from the file, normalised; a vertex without a usable one (OpenMesh leaves
    // zero normals on the copies it makes of vertices at non-manifold "complex edges")
    // gets the area-weighted normal instead.
    bool missing = !file_normals;
    if (file_normals)
        for (auto& n : mesh.normals) {
            float len = glm::length(n);
            n = len > 0 && std::isfinite(len) ? n / len : glm::vec3(0);
            missing = missing || n == glm::vec3(0);
        }
    if (missing) {
        // Area-weighted normals over the welded mesh, so that vertices split at texture
        // seams keep one shared normal and the seams stay invisible.
        Mesh welded;
        welded.positions.resize(om.n_vertices());
        for (size_t i = 0; i < source.size(); ++i)
            welded.positions[source[i]] = mesh.positions[i];
        welded.indices.reserve(mesh.indices.size());
        for (uint32_t index : mesh.indices)
            welded.indices.push_back(source[index]);
        compute_vertex_normals(welded);
        for (size_t i = 0; i < source.size(); ++i)
            if (!file_normals || mesh.normals[i] == glm::vec3(0))
                mesh.normals[i] = welded.normals[source[i]];
    }
    validate_mesh(mesh, name);
    return mesh;
}

} // namespace clshade
