// Vertices split where per-face materials meet (host/mesh/material_split.h).
#include "host/mesh/material_split.h"

#include <unordered_map>

#include "host/common/errors.h"

namespace clshade {

Mesh split_vertices_by_material(const Mesh& mesh, std::vector<uint32_t>& group_first)
{
    const size_t names = mesh.material_names.empty() ? 1 : mesh.material_names.size();
    if (mesh.triangle_material.empty()) {
        group_first = {0, static_cast<uint32_t>(mesh.positions.size())};
        return mesh;
    }
    CLS_CHECK_OP(mesh.triangle_material.size(), ==, mesh.triangle_count());
    // Per name, the original vertices its faces use, in order of first use.
    std::vector<std::vector<uint32_t>> used(names);
    std::vector<std::unordered_map<uint32_t, uint32_t>> local(names); // original -> position in used[n]
    for (size_t t = 0; t < mesh.triangle_count(); ++t) {
        const uint32_t n = mesh.triangle_material[t];
        CLS_CHECK_OP(n, <, names);
        for (int c = 0; c < 3; ++c) {
            const uint32_t v = mesh.indices[3 * t + c];
            if (local[n].emplace(v, static_cast<uint32_t>(used[n].size())).second)
                used[n].push_back(v);
        }
    }
    group_first.assign(names + 1, 0);
    for (size_t n = 0; n < names; ++n)
        group_first[n + 1] = group_first[n] + static_cast<uint32_t>(used[n].size());

    Mesh out;
    out.has_normals = mesh.has_normals;
    out.has_uvs = mesh.has_uvs;
    out.material_libraries = mesh.material_libraries;
    out.material_names = mesh.material_names;
    out.triangle_material = mesh.triangle_material;
    for (size_t n = 0; n < names; ++n)
        for (uint32_t v : used[n]) {
            out.positions.push_back(mesh.positions[v]);
            if (!mesh.normals.empty())
                out.normals.push_back(mesh.normals[v]);
            if (!mesh.uvs.empty())
                out.uvs.push_back(mesh.uvs[v]);
            if (!mesh.tangents.empty())
                out.tangents.push_back(mesh.tangents[v]);
        }
    out.indices.resize(mesh.indices.size());
    for (size_t t = 0; t < mesh.triangle_count(); ++t) {
        const uint32_t n = mesh.triangle_material[t];
        for (int c = 0; c < 3; ++c)
            out.indices[3 * t + c] = group_first[n] + local[n].at(mesh.indices[3 * t + c]);
    }
    return out;
}

} // namespace clshade
