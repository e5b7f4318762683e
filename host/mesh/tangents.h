// Per-vertex tangent frames for surface mapping, in the MikkTSpace convention
// (kernels/surface_mapping.md, "Tangent frame"): per face the tangent of the uv parametrisation
// and its handedness; per vertex the angle-weighted sum of the faces' tangents projected
// onto the vertex normal's plane, over the faces of one handedness.
#pragma once

#include "host/mesh/mesh.h"

namespace clshade {

// A copy of `mesh` with tangents: tangents[v].xyz is a unit vector orthogonal to
// normals[v] and tangents[v].w = +1 or -1, the bitangent being w * cross(N, T). A vertex
// whose faces have both handednesses (mirrored uvs) is split in two: the copy (appended
// after the original vertices) takes the faces of handedness -1. Faces with degenerate
// uvs (det = 0) contribute to no tangent and keep their vertices. A vertex without any
// contributing face gets a unit tangent orthogonal to its normal and w = +1.
// The mesh's normals must be unit length (or zero) and its uvs meaningful.
Mesh with_tangents(const Mesh& mesh);

} // namespace clshade
