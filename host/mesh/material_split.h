// Per-vertex (Gouraud) shading of a mesh with per-face materials (OBJ usemtl): a vertex has
// one material there, so a vertex that faces of several materials share is split into one
// copy per material. Positions, normals, uvs and tangents are copied unchanged, so the
// per-pixel path renders the split mesh exactly as the original.
#pragma once

#include <cstdint>
#include <vector>

#include "host/mesh/mesh.h"

namespace clshade {

// `mesh` with its vertices grouped by the material name of their faces
// (mesh.triangle_material): the vertices of name 0 first, then those of name 1, ...; a
// vertex used by faces of k names appears k times. group_first gets, per name, the index
// of its first vertex, and a last entry equal to the vertex count (group n is
// [group_first[n], group_first[n + 1])). Triangles keep their order and their material.
// A mesh without triangle_material is returned as it is, as one group.
Mesh split_vertices_by_material(const Mesh& mesh, std::vector<uint32_t>& group_first);

} // namespace clshade
