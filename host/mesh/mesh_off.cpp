// The OFF reader: "[ST][C][N]OFF [BINARY]", the counts, then the vertices and faces, as
// text (one vertex or face per line, '#' comments) or little-endian binary.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <vector>

#include "host/common/errors.h"
#include "host/mesh/mesh_readers.h"
#include "host/mesh/mesh_text.h"

namespace clshade {
namespace {

using mesh_text::checked_coordinate;
using mesh_text::quoted;

// The first line's keyword: which optional fields each vertex carries.
struct OffFields {
    bool texcoords = false, colours = false, normals = false;
};

RawMesh read_off_binary(std::string_view text, size_t at, const OffFields& h, const std::string& name)
{
    // Little-endian uint32 counts, then per vertex x y z [normal] [colour: 3 x uint32]
    // [u v] as float32, then per face a uint32 count and that many uint32 indices.
    auto u32 = [&](const char* what) {
        if (at + 4 > text.size())
            throw input_error(name, ": binary OFF: the file ends inside ", what, ", expected a uint32");
        const auto* b = reinterpret_cast<const unsigned char*>(text.data() + at);
        at += 4;
        return uint32_t(b[0]) | uint32_t(b[1]) << 8 | uint32_t(b[2]) << 16 | uint32_t(b[3]) << 24;
    };
    auto f32 = [&](const char* what) {
        const uint32_t b = u32(what);
        float f;
        std::memcpy(&f, &b, 4);
        return f;
    };
    const uint32_t vertices = u32("the counts"), faces = u32("the counts");
    u32("the counts");
    RawMesh raw;
    raw.has_normals = h.normals;
    raw.has_uvs = h.texcoords;
    const size_t reserve = std::min<size_t>(vertices, text.size() / 12);
    raw.positions.reserve(reserve);
    for (uint32_t v = 0; v < vertices; ++v) {
        float p[3];
        for (int k = 0; k < 3; ++k) {
            p[k] = f32("the vertices");
            if (!std::isfinite(p[k]))
                throw input_error(name, ": vertex ", v, ": coordinate ", p[k],
                                  " is not finite, expected a finite number");
        }
        raw.positions.emplace_back(p[0], p[1], p[2]);
        if (h.normals) {
            const float nx = f32("the vertices"), ny = f32("the vertices"), nz = f32("the vertices");
            raw.normals.emplace_back(nx, ny, nz);
        }
        if (h.colours)
            for (int k = 0; k < 3; ++k)
                u32("the vertices");
        if (h.texcoords) {
            const float u = f32("the vertices"), w = f32("the vertices");
            raw.uvs.emplace_back(u, w);
        }
    }
    for (uint32_t f = 0; f < faces; ++f) {
        const uint32_t k = u32("the faces");
        if (static_cast<uint64_t>(k) * 4 > text.size() - at)
            throw input_error(name, ": binary OFF: face ", f, " claims ", k,
                              " vertices, more than the rest of the file holds");
        for (uint32_t j = 0; j < k; ++j) {
            const uint32_t index = u32("the faces");
            if (index >= vertices)
                throw input_error(name, ": binary OFF: face ", f, ": vertex index ", index,
                                  " is out of range, expected 0 to ", static_cast<long long>(vertices) - 1,
                                  " (the file has ", vertices, " vertices)");
            raw.corners.push_back(index);
        }
        raw.end_polygon(); // fewer than three corners: dropped by build_mesh
    }
    return raw;
}

} // namespace

RawMesh read_off(std::string_view text, const std::string& name)
{
    // Header: [ST][C][N]OFF [BINARY], then "vertices faces edges", then one vertex per line
    // (position first), then one face per line ("k i0 ... ik-1 [colour]").
    enum { Header, Counts, Vertices, Faces, Done } state = Header;
    long long vertices = 0, faces = 0, seen = 0;
    OffFields h;
    RawMesh raw;
    size_t values = 0; // numbers a vertex line needs
    std::vector<std::string_view> t;
    mesh_text::Lines lines(text);
    std::string_view line;
    while (state != Done && lines.next(line)) {
        // The tokens of the line, without a trailing '#' comment.
        t.clear();
        size_t at = 0;
        for (std::string_view token = mesh_text::next_token(line, at); !token.empty() && token[0] != '#';
             token = mesh_text::next_token(line, at))
            t.push_back(token);
        if (t.empty())
            continue;
        const size_t number = lines.number();
        auto where = [&] { return name + ": line " + std::to_string(number); };
        size_t first = 0;
        if (state == Header) {
            const std::string_view keyword = t[0];
            if (keyword.size() < 3 || keyword.substr(keyword.size() - 3) != "OFF")
                throw input_error(where(), ": header ", quoted(keyword), ", expected OFF (or COFF, NOFF, STOFF...)");
            std::string_view prefix = keyword.substr(0, keyword.size() - 3);
            if (prefix.find('4') != std::string_view::npos || prefix.find('n') != std::string_view::npos)
                throw input_error(where(), ": header ", quoted(keyword),
                                  ": 4D and n-dimensional OFF are not supported, expected 3D vertices");
            // [ST][C][N], in this order.
            h.texcoords = prefix.substr(0, 2) == "ST";
            prefix.remove_prefix(h.texcoords ? 2 : 0);
            h.colours = !prefix.empty() && prefix[0] == 'C';
            prefix.remove_prefix(h.colours ? 1 : 0);
            h.normals = !prefix.empty() && prefix[0] == 'N';
            prefix.remove_prefix(h.normals ? 1 : 0);
            if (!prefix.empty())
                throw input_error(where(), ": header ", quoted(keyword), ", expected OFF (or COFF, NOFF, STOFF...)");
            if (t.size() > 1 && t[1] == "BINARY")
                return read_off_binary(text, lines.offset(), h, name);
            raw.has_normals = h.normals;
            raw.has_uvs = h.texcoords;
            values = h.normals ? 6 : 3;
            state = Counts;
            first = 1;
            if (t.size() == 1)
                continue;
        }
        if (state == Counts) {
            bool overflow_v = false, overflow_f = false;
            long long edges = 0;
            bool overflow_e = false;
            if (t.size() < first + 3 || !mesh_text::parse_integer(t[first], vertices, &overflow_v) ||
                !mesh_text::parse_integer(t[first + 1], faces, &overflow_f) ||
                !mesh_text::parse_integer(t[first + 2], edges, &overflow_e) || overflow_v || overflow_f || overflow_e ||
                vertices < 0 || faces < 0 || edges < 0)
                throw input_error(where(), ": counts ", quoted(line),
                                  ", expected \"VERTICES FACES EDGES\" (whole numbers >= 0)");
            // The counts are bounded by the file's size (host/mesh_header.h checks them).
            raw.positions.reserve(std::min<size_t>(static_cast<size_t>(vertices), text.size() / 6));
            state = vertices > 0 ? Vertices : faces > 0 ? Faces : Done;
            continue;
        }
        if (state == Vertices) {
            if (t.size() < 3)
                throw input_error(where(), ": vertex ", seen, ": ", t.size(), " numbers, expected x y z");
            if (t.size() < values)
                throw input_error(name, ": malformed OFF file: vertex ", seen, ": expected ", values, " numbers");
            auto vertex_where = [&] { return where() + ": vertex " + std::to_string(seen); };
            double x[6];
            for (size_t k = 0; k < values; ++k)
                x[k] = checked_coordinate(t[k], vertex_where);
            raw.positions.emplace_back(static_cast<float>(x[0]), static_cast<float>(x[1]), static_cast<float>(x[2]));
            if (h.normals)
                raw.normals.emplace_back(static_cast<float>(x[3]), static_cast<float>(x[4]), static_cast<float>(x[5]));
            if (h.texcoords) {
                // u v end the line when there is a colour, else follow the normal.
                glm::vec2 uv(0);
                const size_t rest = t.size() - values;
                const size_t from = h.colours ? t.size() - std::min<size_t>(rest, 2) : values;
                for (size_t k = 0; k < 2 && from + k < t.size(); ++k)
                    uv[static_cast<int>(k)] = static_cast<float>(checked_coordinate(t[from + k], vertex_where));
                raw.uvs.push_back(uv);
            }
            if (++seen == vertices) {
                seen = 0;
                state = faces > 0 ? Faces : Done;
            }
            continue;
        }
        // Faces.
        long long k = 0;
        bool overflow = false;
        if (!mesh_text::parse_integer(t[0], k, &overflow) || overflow || k < 3 ||
            static_cast<long long>(t.size()) - 1 < k)
            throw input_error(where(), ": face ", seen, ": ", quoted(line),
                              ", expected a vertex count of 3 or more and that many indices");
        for (long long j = 1; j <= k; ++j) {
            long long index = 0;
            if (!mesh_text::parse_integer(t[static_cast<size_t>(j)], index) || index < 0 || index >= vertices)
                throw input_error(where(), ": face ", seen, ": vertex index ", quoted(t[static_cast<size_t>(j)]),
                                  " is out of range, expected 0 to ", vertices - 1, " (the file has ", vertices,
                                  " vertices)");
            raw.corners.push_back(static_cast<uint32_t>(index));
        }
        raw.end_polygon();
        if (++seen == faces)
            state = Done; // trailing text is ignored
    }
    if (state != Done)
        throw input_error(name, ": the file ends at line ", lines.number(), " inside the ",
                          state == Faces      ? "faces"
                          : state == Vertices ? "vertices"
                                              : "header",
                          " (the header declares ", vertices, " vertices and ", faces,
                          " faces), expected the whole mesh");
    return raw;
}

} // namespace clshade
