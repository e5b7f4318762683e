#include "host/mesh/mesh_raw.h"

#include <cstring>
#include <unordered_map>

#include "host/common/errors.h"

namespace clshade {
namespace {

constexpr uint32_t kNoVertex = UINT32_MAX;
constexpr uint32_t kRepeated = UINT32_MAX - 1; // a stamp: this polygon has used the position

uint32_t bits(float f)
{
    uint32_t b;
    std::memcpy(&b, &f, 4);
    return b;
}

// A position with the bits of one texture coordinate: an output vertex.
struct Corner {
    uint32_t position, u_bits, v_bits;
    bool operator==(const Corner& o) const
    {
        return position == o.position && u_bits == o.u_bits && v_bits == o.v_bits;
    }
};
struct CornerHash {
    size_t operator()(const Corner& c) const
    {
        return (static_cast<size_t>(c.position) * 0x9E3779B97F4A7C15ull) ^
               (static_cast<size_t>(c.u_bits) * 0xC2B2AE3D27D4EB4Full) ^ c.v_bits;
    }
};

} // namespace

Mesh build_mesh(RawMesh& raw, const std::string& file)
{
    const size_t n = raw.positions.size();
    const bool corner_uvs = !raw.corner_uvs.empty();
    const bool vertex_uvs = !raw.uvs.empty();
    Mesh mesh;
    mesh.has_normals = raw.has_normals;
    mesh.has_uvs = raw.has_uvs;
    mesh.material_libraries = raw.material_libraries;
    mesh.material_names = raw.material_names;
    const bool materials = !raw.polygon_material.empty();
    uint32_t polygon_material = 0; // the material of the polygon being emitted

    std::vector<uint32_t> first(n, kNoVertex); // the first output vertex of each position
    std::vector<uint32_t> stamp;           // the last polygon that used each position (not for triangles)
    std::vector<uint32_t> source;          // the position of each output vertex
    // Output vertices of a position after its first, one per other texture coordinate.
    std::unordered_map<Corner, uint32_t, CornerHash> splits;
    mesh.positions.reserve(n);
    mesh.normals.reserve(n);
    mesh.uvs.reserve(n);
    source.reserve(n);
    // At most k - 2 triangles a polygon of k corners: the indices' size, cut to fit below.
    size_t most = 0;
    for (size_t p = 0, begin = 0; p < raw.polygon_ends.size(); begin = raw.polygon_ends[p++])
        most += raw.polygon_ends[p] - begin > 2 ? raw.polygon_ends[p] - begin - 2 : 0;
    if (raw.polygon_ends.empty())
        most = raw.triangles;
    mesh.indices.resize(3 * most);
    if (materials)
        mesh.triangle_material.resize(most);
    size_t triangles = 0;
    auto emit = [&](uint32_t a, uint32_t b, uint32_t c) {
        if (materials)
            mesh.triangle_material[triangles] = polygon_material;
        uint32_t* out = mesh.indices.data() + 3 * triangles++;
        out[0] = a;
        out[1] = b;
        out[2] = c;
    };
    auto add = [&](uint32_t position, glm::vec2 uv) {
        const uint32_t out = static_cast<uint32_t>(mesh.positions.size());
        mesh.positions.push_back(raw.positions[position]);
        mesh.normals.push_back(raw.has_normals ? raw.normals[position] : glm::vec3(0));
        mesh.uvs.push_back(uv);
        source.push_back(position);
        return out;
    };
    std::vector<uint32_t> polygon; // output vertices of one polygon's corners
    uint32_t begin = 0;
    const size_t polygons = raw.polygon_count();
    for (size_t p = 0; p < polygons; ++p) {
        const uint32_t end = raw.polygon_end(p);
        if (materials)
            polygon_material = raw.polygon_material[p];
        if (end - begin == 3 && !corner_uvs) {
            // A triangle, the common case: no repeats to look for beyond its three.
            const uint32_t a = raw.corners[begin], b = raw.corners[begin + 1], c = raw.corners[begin + 2];
            begin = end;
            if (a == b || b == c || a == c)
                continue; // fewer than three vertices, whatever the format's rule
            uint32_t out[3];
            const uint32_t v[3] = {a, b, c};
            for (int k = 0; k < 3; ++k) {
                out[k] = first[v[k]];
                if (out[k] == kNoVertex)
                    out[k] = first[v[k]] = add(v[k], vertex_uvs ? raw.uvs[v[k]] : glm::vec2(0));
            }
            emit(out[0], out[1], out[2]);
            continue;
        }
        polygon.clear();
        if (stamp.empty())
            stamp.assign(n, kNoVertex);
        size_t distinct = 0;
        for (uint32_t c = begin; c < end; ++c) {
            const uint32_t v = raw.corners[c];
            distinct += stamp[v] != p;
            stamp[v] = static_cast<uint32_t>(p);
        }
        const bool repeats = distinct < end - begin;
        if ((repeats && raw.drop_repeating_polygons) || distinct < 3) {
            begin = end;
            continue;
        }
        for (uint32_t c = begin; c < end; ++c) {
            const uint32_t v = raw.corners[c];
            if (repeats && stamp[v] == kRepeated)
                continue; // a repeated vertex
            stamp[v] = kRepeated;
            const glm::vec2 uv = corner_uvs ? raw.corner_uvs[c] : vertex_uvs ? raw.uvs[v] : glm::vec2(0);
            uint32_t out = first[v];
            if (out == kNoVertex) {
                out = first[v] = add(v, uv);
            } else if (corner_uvs && (bits(mesh.uvs[out].x) != bits(uv.x) || bits(mesh.uvs[out].y) != bits(uv.y))) {
                auto [it, inserted] = splits.try_emplace(Corner{v, bits(uv.x), bits(uv.y)}, 0);
                if (inserted)
                    it->second = add(v, uv);
                out = it->second;
            }
            polygon.push_back(out);
        }
        begin = end;
        // A fan from the first corner.
        for (size_t k = 1; k + 1 < polygon.size(); ++k)
            emit(polygon[0], polygon[k], polygon[k + 1]);
    }
    mesh.indices.resize(3 * triangles);
    if (materials)
        mesh.triangle_material.resize(triangles);
    if (mesh.indices.empty())
        throw input_error(file, ": the mesh has no faces, expected at least one polygon");

    // Normals from the file, normalised; a vertex without a usable one gets the
    // area-weighted normal instead.
    bool missing = !raw.has_normals;
    if (raw.has_normals)
        for (auto& normal : mesh.normals) {
            const float len = glm::length(normal);
            normal = len > 0 && std::isfinite(len) ? normal / len : glm::vec3(0);
            missing = missing || normal == glm::vec3(0);
        }
    if (missing) {
        // Area-weighted normals over the positions (the welded mesh), so that vertices
        // split at texture seams keep one shared normal and the seams stay invisible.
        // Without splits, output vertices and used positions correspond one to one, and
        // the sums are kept per output vertex (numbered as the faces use them: fewer cache
        // misses than the file's numbering).
        const bool one_to_one = splits.empty();
        auto slot = [&](uint32_t out) { return one_to_one ? out : source[out]; };
        std::vector<glm::dvec3> sum(one_to_one ? mesh.positions.size() : n, glm::dvec3(0));
        for (size_t t = 0; t < mesh.indices.size(); t += 3) {
            const uint32_t a = mesh.indices[t], b = mesh.indices[t + 1], c = mesh.indices[t + 2];
            const glm::dvec3 pa(mesh.positions[a]), pb(mesh.positions[b]), pc(mesh.positions[c]);
            const glm::dvec3 normal = glm::cross(pb - pa, pc - pa); // length = twice the area
            sum[slot(a)] += normal;
            sum[slot(b)] += normal;
            sum[slot(c)] += normal;
        }
        for (size_t i = 0; i < source.size(); ++i)
            if (!raw.has_normals || mesh.normals[i] == glm::vec3(0)) {
                const glm::dvec3& s = sum[slot(static_cast<uint32_t>(i))];
                const double len = glm::length(s);
                mesh.normals[i] = len > 0 ? glm::vec3(s / len) : glm::vec3(0);
            }
    }
    return mesh;
}

} // namespace clshade
