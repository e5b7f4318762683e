// Texture coordinates generated from a mesh's object-space shape, for materials that ask
// for them ("uv": "spherical" or "planar").
#pragma once

#include <cstddef>

#include "host/mesh/mesh.h"
#include "host/scene/scene.h"

namespace clshade {

// Texture coordinates generated from the object-space position, relative to the
// bounding box (centre c, extent lo..hi) of the mesh:
//   spherical: d = p - c, u = 0.5 + atan2(d.x, d.z) / 2pi, v = 0.5 + asin(d.y / |d|) / pi
//              (u grows counter-clockwise seen from +y, v = 1 at the top). Triangles that
//              straddle the seam u = 0 | 1 get their own vertices with u continued past 1,
//              so the seam interpolates like the rest (use "wrap": "repeat").
//   planar:    u = (x - lo.x) / (hi.x - lo.x), v = (y - lo.y) / (hi.y - lo.y) (the xy
//              plane, projected along z; 0 on a flat axis).
// Returns a copy of `mesh` with those uvs (has_uvs set).
Mesh generate_uvs(const Mesh& mesh, UvMapping mapping);

// The mesh object `object` of the scene is drawn with: `mesh` itself, or a copy with
// generated texture coordinates (stored in *storage) when its material asks for them.
// Throws InputError naming the object, the mesh file and the material when the material
// has a map, takes the mesh's coordinates ("uv": "mesh") and the mesh has none.
const Mesh& mesh_with_uvs(const Mesh& mesh, const Scene& scene, size_t object, Mesh* storage);

} // namespace clshade
