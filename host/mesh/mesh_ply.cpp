// The PLY reader: the header line by line, then the body value by value (ASCII tokens
// or binary scalars of either byte order), with the rules of host/mesh.h's contract.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <vector>

#include "host/common/errors.h"
#include "host/mesh/mesh_readers.h"
#include "host/mesh/mesh_text.h"

namespace clshade {
namespace {

using mesh_text::quoted;

enum class Type { None, I8, U8, I16, U16, I32, U32, F32, F64 };

Type type_of(std::string_view t)
{
    if (t == "char" || t == "int8")
        return Type::I8;
    if (t == "uchar" || t == "uint8")
        return Type::U8;
    if (t == "short" || t == "int16")
        return Type::I16;
    if (t == "ushort" || t == "uint16")
        return Type::U16;
    if (t == "int" || t == "int32")
        return Type::I32;
    if (t == "uint" || t == "uint32")
        return Type::U32;
    if (t == "float" || t == "float32")
        return Type::F32;
    if (t == "double" || t == "float64")
        return Type::F64;
    return Type::None;
}

int size_of(Type t)
{
    switch (t) {
    case Type::I8:
    case Type::U8: return 1;
    case Type::I16:
    case Type::U16: return 2;
    case Type::I32:
    case Type::U32:
    case Type::F32: return 4;
    case Type::F64: return 8;
    default: return 0;
    }
}

// What a property means to the mesh.
enum class Role { Other, X, Y, Z, NX, NY, NZ, U, V, FaceIndices, FaceTexcoord, StripIndices };

struct Property {
    std::string name, type_name, count_type_name; // count type non-empty for a list
    Type type = Type::None, count_type = Type::None;
    Role role = Role::Other;
};

struct Element {
    std::string name;
    long long count = 0;
    std::vector<Property> properties;
};

// One binary value of `type` at p, byte-swapped when `swap`.
double load(Type type, const char* p, bool swap)
{
    unsigned char b[8];
    const int size = size_of(type);
    std::memcpy(b, p, static_cast<size_t>(size));
    if (swap)
        std::reverse(b, b + size);
    auto as = [&](auto v) {
        std::memcpy(&v, b, sizeof v);
        return static_cast<double>(v);
    };
    switch (type) {
    case Type::I8: return as(int8_t());
    case Type::U8: return as(uint8_t());
    case Type::I16: return as(int16_t());
    case Type::U16: return as(uint16_t());
    case Type::I32: return as(int32_t());
    case Type::U32: return as(uint32_t());
    case Type::F32: return as(float());
    default: return as(double());
    }
}

template <typename T>
T load_native(const char* p)
{
    T v;
    std::memcpy(&v, p, sizeof v);
    return v;
}

bool is_integer(Type type) { return type != Type::F32 && type != Type::F64; }

// The body, read one value at a time.
class Body {
public:
    Body(std::string_view text, size_t at, bool ascii, bool swap) : text_(text), at_(at), ascii_(ascii), swap_(swap) {}

    // The next value of `type`; where() names it in messages.
    template <typename Where>
    double next(Type type, const std::string& type_name, Where where)
    {
        if (ascii_) {
            const std::string_view token = mesh_text::next_token(text_, at_);
            if (token.empty())
                throw input_error(where(), ": the file ends early, expected a value");
            return mesh_text::checked_coordinate(token, where);
        }
        const size_t size = static_cast<size_t>(size_of(type));
        if (at_ + size > text_.size())
            throw input_error(where(), ": the file ends early, expected a ", type_name);
        const double v = load(type, text_.data() + at_, swap_);
        at_ += size;
        return v;
    }

    size_t at() const { return at_; }
    void seek(size_t at) { at_ = at; }

private:
    std::string_view text_;
    size_t at_;
    bool ascii_, swap_;
};

bool little_endian_host()
{
    const uint16_t one = 1;
    unsigned char c;
    std::memcpy(&c, &one, 1);
    return c == 1;
}

} // namespace

RawMesh read_ply(std::string_view text, const std::string& name)
{
    // ---- Header: "ply", format, elements with their properties, end_header.
    std::vector<Element> elements;
    std::string format;
    size_t body = std::string_view::npos;
    std::vector<std::string_view> t;
    mesh_text::Lines lines(text);
    std::string_view line;
    while (body == std::string_view::npos && lines.next(line)) {
        t.clear();
        size_t at = 0;
        for (std::string_view token = mesh_text::next_token(line, at); !token.empty();
             token = mesh_text::next_token(line, at))
            t.push_back(token);
        const std::string where = name + ": header line " + std::to_string(lines.number());
        if (lines.number() == 1) {
            if (t.size() != 1 || t[0] != "ply")
                throw input_error(where, ": ", quoted(line), ", expected \"ply\"");
            continue;
        }
        if (t.empty() || t[0] == "comment" || t[0] == "obj_info")
            continue;
        if (t[0] == "format" && t.size() >= 2) {
            format = std::string(t[1]);
        } else if (t[0] == "element" && t.size() == 3) {
            Element e;
            e.name = std::string(t[1]);
            bool overflow = false;
            if (!mesh_text::parse_integer(t[2], e.count, &overflow) || overflow || e.count < 0)
                throw input_error(where, ": element count ", quoted(t[2]), ", expected a whole number >= 0");
            elements.push_back(e);
        } else if (t[0] == "property" && !elements.empty() &&
                   ((t.size() == 3 && type_of(t[1]) != Type::None) ||
                    (t.size() == 5 && t[1] == "list" && type_of(t[2]) != Type::None && type_of(t[3]) != Type::None))) {
            Element& e = elements.back();
            Property p;
            p.name = std::string(t.back());
            p.type_name = std::string(t.size() == 3 ? t[1] : t[3]);
            p.type = type_of(p.type_name);
            if (t.size() == 5) {
                p.count_type_name = std::string(t[2]);
                p.count_type = type_of(p.count_type_name);
                const bool indices = p.name == "vertex_indices" || p.name == "vertex_index";
                if (e.name == "face" && indices)
                    p.role = Role::FaceIndices;
                else if (e.name == "face" && p.name == "texcoord")
                    p.role = Role::FaceTexcoord;
                else if (e.name == "tristrips" && indices)
                    p.role = Role::StripIndices;
            } else if (e.name == "vertex") {
                static const std::pair<const char*, Role> kRoles[] = {
                    {"x", Role::X},   {"y", Role::Y}, {"z", Role::Z}, {"nx", Role::NX}, {"ny", Role::NY},
                    {"nz", Role::NZ}, {"u", Role::U}, {"s", Role::U}, {"v", Role::V},   {"t", Role::V}};
                for (const auto& [n, role] : kRoles)
                    if (p.name == n)
                        p.role = role;
            }
            e.properties.push_back(p);
        } else if (t[0] == "end_header") {
            body = lines.offset();
        } else {
            throw input_error(where, ": ", quoted(line), ", expected a PLY header line");
        }
    }
    if (body == std::string_view::npos)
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

    // ---- What the mesh takes from the elements.
    RawMesh raw;
    bool has_position[3] = {false, false, false};
    for (const Element& e : elements)
        for (const Property& p : e.properties) {
            if (p.role == Role::X || p.role == Role::Y || p.role == Role::Z)
                has_position[static_cast<int>(p.role) - static_cast<int>(Role::X)] = true;
            raw.has_normals = raw.has_normals || p.role == Role::NX || p.role == Role::NY || p.role == Role::NZ;
            raw.has_uvs = raw.has_uvs || p.role == Role::U || p.role == Role::V || p.role == Role::FaceTexcoord;
        }
    bool vertex_uvs = false, corner_uvs = false;
    for (const Element& e : elements)
        for (const Property& p : e.properties) {
            vertex_uvs = vertex_uvs || p.role == Role::U || p.role == Role::V;
            corner_uvs = corner_uvs || p.role == Role::FaceTexcoord;
        }

    // ---- Body.
    Body in(text, body, ascii, !ascii && big == little_endian_host());
    std::vector<uint32_t> polygon; // one face's vertex indices
    std::vector<double> texcoord;  // one face's texcoord list
    std::vector<long long> strip;  // the strip being read
    auto add_polygon = [&](const uint32_t* v, size_t n, const double* uv, size_t uv_stride) {
        for (size_t k = 0; k < n; ++k) {
            raw.corners.push_back(v[k]);
            if (corner_uvs)
                raw.corner_uvs.push_back(
                    uv ? glm::vec2(static_cast<float>(uv[uv_stride * k]), static_cast<float>(uv[uv_stride * k + 1]))
                       : glm::vec2(0));
        }
        raw.end_polygon();
    };
    // GL_TRIANGLE_STRIP: triangle k is (s[k], s[k+1], s[k+2]) for even k and (s[k+1], s[k],
    // s[k+2]) for odd k; a triangle with a repeated vertex (a strip's joint) is skipped.
    auto add_strip = [&]() {
        for (size_t k = 0; k + 2 < strip.size(); ++k) {
            uint32_t tri[3] = {static_cast<uint32_t>(strip[k]), static_cast<uint32_t>(strip[k + 1]),
                               static_cast<uint32_t>(strip[k + 2])};
            if (k % 2 == 1)
                std::swap(tri[0], tri[1]);
            if (tri[0] != tri[1] && tri[1] != tri[2] && tri[0] != tri[2])
                add_polygon(tri, 3, nullptr, 0);
        }
        strip.clear();
    };
    // One item of element e at the body's position: every property, checked.
    auto read_item = [&](const Element& e, long long i, bool is_vertex) {
        double attribute[9] = {0, 0, 0, 0, 0, 0, 0, 0, 0}; // x y z nx ny nz u v, by Role - 1
        polygon.clear();
        texcoord.clear();
        for (const Property& p : e.properties) {
            auto field = [&] { return name + ": " + e.name + " " + std::to_string(i) + ": " + p.name; };
            if (p.count_type_name.empty()) {
                const double v = in.next(p.type, p.type_name, field);
                if (p.role == Role::Other)
                    continue;
                if (is_vertex && (p.role == Role::X || p.role == Role::Y || p.role == Role::Z) &&
                    (!std::isfinite(v) || std::fabs(v) > FLT_MAX))
                    throw input_error(field(), ": ", v, " is not finite, expected a finite number");
                attribute[static_cast<int>(p.role) - 1] = v;
                continue;
            }
            const double n = in.next(p.count_type, p.count_type_name, field);
            const bool strip_list = p.role == Role::StripIndices;
            // A strip list may be as long as the file allows; other lists are shorter
            // than a million.
            if (!(n >= 0 && n == std::floor(n) && (n < 1e6 || (strip_list && n < 4294967296.0))))
                throw input_error(field(), ": list length ", n, ", expected a whole number >= 0");
            const bool indices = p.role == Role::FaceIndices;
            if (indices && n < 3)
                throw input_error(field(), ": ", n, " vertices, expected 3 or more");
            for (long long k = 0; k < static_cast<long long>(n); ++k) {
                const double v = in.next(p.type, p.type_name, field);
                if (indices) {
                    if (!(v >= 0 && v < static_cast<double>(vertex_count) && v == std::floor(v)))
                        throw input_error(field(), ": vertex index ", v, " is out of range, expected 0 to ",
                                          vertex_count - 1, " (the file has ", vertex_count, " vertices)");
                    polygon.push_back(static_cast<uint32_t>(v));
                } else if (strip_list) {
                    if (v == -1) {
                        add_strip();
                        continue;
                    }
                    if (!(v >= 0 && v < static_cast<double>(vertex_count) && v == std::floor(v)))
                        throw input_error(field(), ": vertex index ", v,
                                          " is out of range, expected -1 (a restart) or 0 to ", vertex_count - 1,
                                          " (the file has ", vertex_count, " vertices)");
                    strip.push_back(static_cast<long long>(v));
                } else if (p.role == Role::FaceTexcoord) {
                    texcoord.push_back(v);
                }
            }
            if (strip_list)
                add_strip();
        }
        if (is_vertex) {
            raw.positions.emplace_back(static_cast<float>(attribute[0]), static_cast<float>(attribute[1]),
                                       static_cast<float>(attribute[2]));
            if (raw.has_normals)
                raw.normals.emplace_back(static_cast<float>(attribute[3]), static_cast<float>(attribute[4]),
                                         static_cast<float>(attribute[5]));
            if (vertex_uvs)
                raw.uvs.emplace_back(static_cast<float>(attribute[6]), static_cast<float>(attribute[7]));
        }
        if (!polygon.empty()) {
            // Per-corner texture coordinates: (u, v) or (u, v, w) for each corner.
            const size_t k = polygon.size();
            const size_t stride = texcoord.size() == 2 * k ? 2 : texcoord.size() == 3 * k ? 3 : 0;
            add_polygon(polygon.data(), k, stride ? texcoord.data() : nullptr, stride);
        }
    };
    // The plainly valid items of a binary element, read without a dispatch on property
    // names per value; returns how many it read from the body's position. It stops at
    // the first item that it cannot take as is, which read_item then reads again (and
    // refuses with its message, or takes).
    const bool swap = !ascii && big == little_endian_host();
    auto read_binary_fast = [&](const Element& e, bool is_vertex) -> long long {
        long long i = 0;
        size_t at = in.at();
        const bool all_scalar = std::all_of(e.properties.begin(), e.properties.end(),
                                            [](const Property& p) { return p.count_type_name.empty(); });
        if (all_scalar && is_vertex) {
            size_t stride = 0;
            struct Field {
                size_t offset;
                Type type;
                int slot; // in `attribute`
            };
            std::vector<Field> fields;
            for (const Property& p : e.properties) {
                if (p.role != Role::Other)
                    fields.push_back({stride, p.type, static_cast<int>(p.role) - 1});
                stride += static_cast<size_t>(size_of(p.type));
            }
            for (; i < e.count && at + stride <= text.size(); ++i, at += stride) {
                double attribute[8] = {0, 0, 0, 0, 0, 0, 0, 0};
                bool finite = true;
                for (const Field& f : fields) {
                    const double v = f.type == Type::F32 && !swap ? load_native<float>(text.data() + at + f.offset)
                                                                  : load(f.type, text.data() + at + f.offset, swap);
                    attribute[f.slot] = v;
                    if (f.slot < 3)
                        finite = finite && std::fabs(v) <= FLT_MAX; // false for nan too
                }
                if (!finite)
                    break;
                raw.positions.emplace_back(static_cast<float>(attribute[0]), static_cast<float>(attribute[1]),
                                           static_cast<float>(attribute[2]));
                if (raw.has_normals)
                    raw.normals.emplace_back(static_cast<float>(attribute[3]), static_cast<float>(attribute[4]),
                                             static_cast<float>(attribute[5]));
                if (vertex_uvs)
                    raw.uvs.emplace_back(static_cast<float>(attribute[6]), static_cast<float>(attribute[7]));
            }
        } else if (e.properties.size() == 1 && e.properties[0].role == Role::FaceIndices) {
            const Property& p = e.properties[0];
            const size_t count_size = static_cast<size_t>(size_of(p.count_type));
            const size_t index_size = static_cast<size_t>(size_of(p.type));
            const bool whole = is_integer(p.type);
            const double vertices = static_cast<double>(vertex_count);
            const bool common = !swap && p.count_type == Type::U8 && (p.type == Type::I32 || p.type == Type::U32);
            raw.corners.reserve(raw.corners.size() + std::min(3 * static_cast<size_t>(e.count), text.size() / 4));
            for (; common && i < e.count && at + 1 <= text.size(); ++i) {
                // uchar counts and 32-bit indices in the host's byte order, as most files have.
                const size_t k = static_cast<unsigned char>(text[at]);
                if (k < 3 || at + 1 + 4 * k > text.size())
                    break;
                const char* q = text.data() + at + 1;
                const size_t mark = raw.corners.size();
                bool valid = true;
                for (size_t j = 0; j < k; ++j) {
                    const int64_t v = p.type == Type::I32 ? int64_t(load_native<int32_t>(q + 4 * j))
                                                          : int64_t(load_native<uint32_t>(q + 4 * j));
                    valid = valid && v >= 0 && v < vertex_count;
                    raw.corners.push_back(static_cast<uint32_t>(v));
                }
                if (!valid) {
                    raw.corners.resize(mark);
                    break;
                }
                if (corner_uvs)
                    raw.corner_uvs.resize(raw.corners.size(), glm::vec2(0));
                raw.end_polygon();
                at += 1 + 4 * k;
            }
            for (; !common && i < e.count && at + count_size <= text.size(); ++i) {
                const double n = load(p.count_type, text.data() + at, swap);
                if (!(n >= 3 && n < 1e6 && n == std::floor(n)))
                    break;
                const size_t k = static_cast<size_t>(n);
                if (at + count_size + k * index_size > text.size())
                    break;
                const char* q = text.data() + at + count_size;
                const size_t mark = raw.corners.size();
                bool valid = true;
                for (size_t j = 0; j < k && valid; ++j) {
                    const double v = load(p.type, q + j * index_size, swap);
                    valid = v >= 0 && v < vertices && (whole || v == std::floor(v));
                    raw.corners.push_back(static_cast<uint32_t>(valid ? v : 0));
                }
                if (!valid) {
                    raw.corners.resize(mark);
                    break;
                }
                if (corner_uvs)
                    raw.corner_uvs.resize(raw.corners.size(), glm::vec2(0));
                raw.end_polygon();
                at += count_size + k * index_size;
            }
        }
        in.seek(at);
        return i;
    };
    for (const Element& e : elements) {
        if (e.properties.empty())
            continue;
        const bool is_vertex = e.name == "vertex";
        if (is_vertex) {
            // Each vertex takes at least a byte, whatever the header claims.
            const size_t reserve = std::min(static_cast<size_t>(e.count), text.size());
            raw.positions.reserve(reserve);
            if (raw.has_normals)
                raw.normals.reserve(reserve);
            if (vertex_uvs)
                raw.uvs.reserve(reserve);
        }
        long long i = 0;
        if (!ascii)
            i = read_binary_fast(e, is_vertex);
        for (; i < e.count; ++i)
            read_item(e, i, is_vertex);
    }
    if (!has_position[0] || !has_position[1] || !has_position[2])
        throw input_error(name, ": the vertex element has no x, y and z properties, expected a position per vertex");
    // Faces may precede the vertices in the file; indices were checked against the
    // declared count, which the vertex element then filled.
    if (raw.positions.size() != static_cast<size_t>(vertex_count))
        throw input_error(name, ": ", raw.positions.size(), " vertices, expected ", vertex_count);
    return raw;
}

} // namespace clshade
