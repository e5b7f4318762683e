// The host side of texture sampling: kernels/texture_sampling.h evaluated in double, for
// the reference and the per-vertex path, and the rasterizer's mask test.
#pragma once

#include <cstdint>

#include "host/raster/rasterizer.h"
#include "host/texture/texture.h"

namespace clshade {

// texture2D(binding, (u, v)) in double, the code the kernels run (white without an image).
void sample_texture(const SceneTextures& textures, const ClsTextureBinding& binding, double u,
                    double v, double rgba[4]);

// The texture colour of a material at (u, v): base_map combined with second_map; white
// when the material has no base_map. For the per-vertex path, which lights per vertex and
// multiplies by this per pixel (kernels: cls_texture_lanes in kernels/texture_sampling.h).
void material_texture_colour(const SceneTextures& textures, uint32_t material, double u, double v,
                             double rgba[4]);

// Whether the material replaces the lit colour by its texture colour (texture_mode "replace").
bool replaces_colour(const SceneTextures& textures, uint32_t material);

// GLSL's `if (texture2D(mask_map, uv).r < mask_threshold) shade; else discard;`: true when
// the material's mask discards the fragment at (u, v); false for materials without a mask.
// A material with mask_invert (MTL map_d, opacity) discards where mask.r < mask_threshold.
bool mask_discards(const SceneTextures& textures, uint32_t material, double u, double v);

// The rasterizer's hook for the masks (see host/rasterizer.h). It refers to `textures`,
// which must outlive it. Null pointer or no masks: a FragmentMask that never discards.
FragmentMask make_fragment_mask(const SceneTextures* textures);

} // namespace clshade
