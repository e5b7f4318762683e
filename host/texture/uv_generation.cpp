#include "host/texture/uv_generation.h"

#include <algorithm>
#include <cmath>
#include <unordered_map>

#include "host/common/errors.h"

namespace clshade {
namespace {

// A point's spherical coordinates about `centre` (see generate_uvs).
glm::vec2 spherical_uv(const glm::dvec3& p, const glm::dvec3& centre)
{
    const double pi = 3.14159265358979323846;
    glm::dvec3 d = p - centre;
    double len = glm::length(d);
    double u = 0.5 + std::atan2(d.x, d.z) / (2 * pi);
    double v = len > 0 ? 0.5 + std::asin(std::clamp(d.y / len, -1.0, 1.0)) / pi : 0.5;
    return glm::vec2(static_cast<float>(u), static_cast<float>(v));
}

} // namespace

Mesh generate_uvs(const Mesh& mesh, UvMapping mapping)
{
    Mesh out = mesh;
    out.has_uvs = true;
    if (mapping == UvMapping::Mesh || mesh.positions.empty())
        return out;
    glm::dvec3 lo(HUGE_VAL), hi(-HUGE_VAL);
    for (const glm::vec3& p : mesh.positions) {
        lo = glm::min(lo, glm::dvec3(p));
        hi = glm::max(hi, glm::dvec3(p));
    }
    const glm::dvec3 centre = (lo + hi) * 0.5, extent = hi - lo;
    for (size_t i = 0; i < mesh.positions.size(); ++i) {
        const glm::dvec3 p(mesh.positions[i]);
        if (mapping == UvMapping::Planar)
            out.uvs[i] = glm::vec2(extent.x > 0 ? static_cast<float>((p.x - lo.x) / extent.x) : 0.0f,
                                   extent.y > 0 ? static_cast<float>((p.y - lo.y) / extent.y) : 0.0f);
        else
            out.uvs[i] = spherical_uv(p, centre);
    }
    if (mapping != UvMapping::Spherical)
        return out;
    // Seam: a triangle whose u spans more than half the turn wraps around u = 0 | 1; its
    // vertices with u < 0.5 get copies with u + 1 (one copy per vertex, shared by the
    // seam triangles), so that interpolation runs across the seam, not back over the sphere.
    std::unordered_map<uint32_t, uint32_t> copies;
    for (size_t t = 0; t < out.triangle_count(); ++t) {
        uint32_t* idx = &out.indices[3 * t];
        float umin = std::min({out.uvs[idx[0]].x, out.uvs[idx[1]].x, out.uvs[idx[2]].x});
        float umax = std::max({out.uvs[idx[0]].x, out.uvs[idx[1]].x, out.uvs[idx[2]].x});
        if (umax - umin <= 0.5f)
            continue;
        for (int k = 0; k < 3; ++k) {
            if (out.uvs[idx[k]].x >= 0.5f)
                continue;
            auto [it, inserted] = copies.try_emplace(idx[k], static_cast<uint32_t>(out.positions.size()));
            if (inserted) {
                const glm::vec3 p = out.positions[idx[k]], n = out.normals[idx[k]];
                const glm::vec2 uv = out.uvs[idx[k]] + glm::vec2(1, 0);
                out.positions.push_back(p);
                out.normals.push_back(n);
                out.uvs.push_back(uv);
            }
            idx[k] = it->second;
        }
    }
    return out;
}

const Mesh& mesh_with_uvs(const Mesh& mesh, const Scene& scene, size_t object, Mesh* storage)
{
    CLS_CHECK_OP(object, <, scene.objects.size());
    const Object& o = scene.objects[object];
    // With per-face materials (MTL), the first that samples a map decides; they all take
    // the mesh's coordinates (a from_mtl material has no uv).
    const Material* used = &scene.materials[o.material];
    for (const auto& [name, index] : o.face_materials)
        if (!used->uses_uvs())
            used = &scene.materials[index];
    const Material& m = *used;
    if (!m.uses_uvs())
        return mesh;
    if (m.uv != UvMapping::Mesh) {
        *storage = generate_uvs(mesh, m.uv);
        return *storage;
    }
    if (!mesh.has_uvs)
        throw input_error(scene.file.string(), ": objects[", object, "]: the mesh \"", o.mesh.string(),
                          "\" has no texture coordinates, but its material \"", m.name, "\" has a ",
                          m.has_texture() ? "base_map"
                          : m.has_mask()  ? "mask_map"
                                          : std::string("mapping \"") + mapping_name(m.mapping) + "\"",
                          "; expected a mesh with texture coordinates (OBJ vt, PLY u v or s t) or "
                          "\"uv\": \"spherical\" or \"planar\" in the material");
    return mesh;
}

} // namespace clshade
