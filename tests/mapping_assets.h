// Assets of the surface-mapping tests, made in code: a brick height map and the normal map
// computed from it, simple maps with hand-computable effects, grid meshes with plain and
// mirrored uvs, and an OBJ + MTL pair with two materials and a map_d mask.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace clshade::test {

// The height of a brick wall at (u, v), periodic with period 1 in both: 4 rows of 2 bricks
// (each 0.5 x 0.25 in uv), odd rows shifted by a quarter; 0.1 in the mortar grooves (half
// width 0.012), rising over smooth bevels (0.03 wide, smoothstep) to 1 on the bricks' tops.
double brick_height(double u, double v);

// An image's pixels, `channels` floats each, the top row first.
struct FloatImage {
    int width = 0, height = 0, channels = 1;
    std::vector<float> values;
};

// brick_height at the texel centres of a size x size image; uv (0, 0) is the bottom left.
FloatImage brick_height_image(int size = 256);

// The tangent-space normal map of `height` by central differences one texel apart (wrapping),
// in uv units: n = normalize(-strength * dh/du, -strength * dh/dv, 1), stored as rgb = (n + 1) / 2.
FloatImage normal_map_from_height(const FloatImage& height, double strength);

// Writes `image` with OpenImageIO: a .exr as 32-bit float, a .png as 16 bits (`bits` 16) or 8
// bits (`bits` 8), values clamped to [0, 1] and rounded. Returns the path; fails the test
// (ADD_FAILURE) when it cannot.
std::filesystem::path write_image(const FloatImage& image, const std::filesystem::path& file, int bits = 16);

// A width x height image of one colour (RGB).
FloatImage constant_image(int width, int height, float r, float g, float b);

// An OBJ grid over [-1, 1]^2 in the plane z = 0, normal +Z, n x n cells (n even), each cell two
// counter-clockwise triangles, uv = uv_scale * ((x + 1) / 2, (y + 1) / 2). With `mirrored`, the
// right half's u is mirrored about the centre line: u = uv_scale * (1 - (x + 1) / 2) for x > 0, so
// its faces have the opposite uv handedness, and the vertices on x = 0 are shared by both
// (same v/vt/vn indices). `before_faces` is written before the face lines (e.g. mtllib),
// `left_prefix` and `right_prefix` before the faces of the left (x < 0) and right half (e.g.
// usemtl).
std::string grid_obj_text(int n, double uv_scale, bool mirrored, const std::string& before_faces = "",
                          const std::string& left_prefix = "", const std::string& right_prefix = "");

// An opacity mask (8-bit grey PNG): 0 inside 6 x 6 circular holes of radius 0.3 cells, 1
// elsewhere.
FloatImage holes_image(int size = 128);

// A brick colour texture from brick_height: red-brown bricks, grey mortar (RGB).
FloatImage brick_colour_image(int size = 256);

} // namespace clshade::test
