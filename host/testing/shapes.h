// Meshes made in code, for the tests and the benchmarks.
#pragma once

#include <filesystem>

#include "host/mesh/mesh.h"

namespace clshade {

// A UV sphere of `radius` centred at the origin: `rings` x `segments` quads split into
// two counter-clockwise triangles each (one at each pole), (rings + 1) x (segments + 1) vertices (the seam doubled), exact unit
// normals, (u, v) = (longitude, latitude) in [0, 1].
Mesh make_uv_sphere(int rings, int segments, float radius = 1.0f);

// Writes `mesh` as an OBJ file (v, vt, vn and v/vt/vn faces, 9 significant digits, so that
// load_mesh reads back the same floats); throws InputError naming the file when it cannot.
std::filesystem::path write_obj(const Mesh& mesh, const std::filesystem::path& file);

} // namespace clshade
