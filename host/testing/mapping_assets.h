// Assets of the surface-mapping tests, benchmarks and tools, made in code: a brick height
// map and the normal map computed from it, a brick colour texture, simple maps with
// hand-computable effects, an opacity mask, and grid meshes with plain and mirrored uvs.
#pragma once

#include <string>
#include <vector>

#include "host/texture/texture.h"

namespace clshade {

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

// `image` as a texture in memory (RGBA, row 0 at v = 0, a grey image's value in r, g and b,
// alpha 1), for binding generated maps without files (bind_scene_textures). With
// `eight_bit`, values are clamped to [0, 1] and rounded to 1/255, as loaded from an 8-bit PNG.
TextureImage to_texture(const FloatImage& image, bool eight_bit = false);

} // namespace clshade
