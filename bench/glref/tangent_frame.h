// clshade-glref's own per-vertex tangent frame (the mapping specification's "Tangent frame",
// MikkTSpace convention), written independently of clshade's.
#pragma once

#include <glm/glm.hpp>

#include <cstdint>
#include <vector>

namespace glref {

// A triangle mesh's vertex attributes, one entry per vertex, and its triangles (3 indices
// each). Normals are unit length.
struct TangentInput {
    std::vector<glm::dvec3> positions, normals;
    std::vector<glm::dvec2> uvs;
    std::vector<uint32_t> triangles;
};

// The result: per output vertex its tangent (xyz unit, orthogonal to the normal; w = +1 or -1,
// the handedness) and the input vertex it copies (`source`: the input vertices in their order,
// then one copy of each vertex whose faces have both handednesses, which the faces of
// handedness -1 use); `triangles` are the input's, renumbered accordingly.
struct TangentFrame {
    std::vector<glm::dvec4> tangents;
    std::vector<uint32_t> source;
    std::vector<uint32_t> triangles;
    size_t splitVertices = 0; // vertices copied because of mirrored uvs
};

// Per face: handedness s = sign(du1*dv2 - du2*dv1) (0: the face has degenerate uvs and
// contributes nothing), T_f = s * (e1*dv2 - e2*dv1), the direction of dP/du. Per corner: T_f projected onto the plane of the
// vertex normal, normalised, weighted by the corner's angle; summed per vertex and per
// handedness, normalised. A vertex without a usable face gets a unit tangent orthogonal to
// its normal and w = +1.
TangentFrame computeTangents(const TangentInput& in);

} // namespace glref
