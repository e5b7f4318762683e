// Which variant of the shading kernel a scene needs: the terms it can skip.
#pragma once

#include <string>

#include "host/model/shading_inputs.h"
#include "kernels/layout.h"

namespace clshade {

// A build of the shading kernels: which terms they skip and which shortcuts they take.
// Each flag is one build option (kernels/shade_pixels.cl documents them).
struct KernelVariant {
    bool double_lanes = false;      // CLS_DOUBLE: precision "double"
    bool fast = false;              // CLS_FAST -cl-mad-enable: precision "fast"
    bool power_naive = false;       // CLS_POWER_NAIVE: power "naive"
    bool saturate = false;          // CLS_SATURATE: a term can reach the float range
    bool no_emissive = false;       // CLS_NO_EMISSIVE: every Ke is 0
    bool no_specular = false;       // CLS_NO_SPECULAR: every Ks or every Ls is 0
    bool no_attenuation = false;    // CLS_NO_ATTENUATION: every point light has (1, 0, 0)
    bool no_range = false;          // CLS_NO_RANGE: no finite effective range
    bool no_light_alpha = false;    // CLS_NO_LIGHT_ALPHA: every Kd.a Ld.a and Ks.a Ls.a is 0
    bool single_material = false;   // CLS_SINGLE_MATERIAL
    bool eye_origin = false;        // CLS_EYE_ORIGIN: the eye at the origin (view space)
    bool nonzero_shininess = false; // CLS_NONZERO_SHININESS: no 0^0 case
    bool nonnegative = false;       // CLS_NONNEGATIVE: no colour can be negative
    bool light_lists = false;       // CLS_LIGHT_LISTS: per-tile light lists
    bool float_output = false;      // CLS_OUTPUT_FLOAT: four float planes, else RGBA8
    bool output_double = false;     // CLS_OUTPUT_DOUBLE: double planes (device-side reference)
    bool textures = false;          // CLS_TEXTURES: materials sample base maps
    bool tex_rgba8 = false;         // CLS_TEX_RGBA8: the texels are packed RGBA8
    bool tex_second = false;        // CLS_TEX_SECOND: some material has a second_map
    bool map_normal = false;        // CLS_MAP_NORMAL: a mapped material samples a normal map
    bool map_bump = false;          // CLS_MAP_BUMP: some material has mapping "bump"
    bool map_parallax = false;      // CLS_MAP_PARALLAX: ... "parallax"
    bool map_occlusion = false;     // CLS_MAP_OCCLUSION: ... "occlusion"
    bool map_relief = false;        // CLS_MAP_RELIEF: ... "relief"
    int chunk_pixels = CLS_CHUNK_PIXELS; // CLS_CHUNK when another
    bool premultiplied = false;     // CLS_PREMULTIPLIED: Kd, Ks, Ka folded into the lights
    bool scale_255 = false;         // CLS_SCALE_255: and the RGBA8 scale too

    // Clears the skipped-term flags: the full kernel, for comparisons with the variants.
    void keep_every_term();
    // Whether Kd, Ks and Ka may be folded into the lights (one material, float lanes that
    // cannot overflow).
    bool can_premultiply() const;
    // Whether the kernel maps surfaces (any CLS_MAP_* flag).
    bool maps_surfaces() const { return map_normal || map_bump || map_parallax || map_occlusion || map_relief; }
};

// The variant these inputs need, for an output in float or RGBA8, with or without light
// lists. premultiplied and scale_255 are the shader's choice (they change its inputs).
KernelVariant choose_variant(const ShadingInputs& inputs, bool float_output, bool light_lists);

// The texture flags alone: CLS_TEXTURES where the kernels sample (some material has a
// base_map; a mask alone is the rasterizer's), CLS_TEX_RGBA8 for a packed texel buffer,
// CLS_TEX_SECOND when a material has a second_map; and the CLS_MAP_* flag of each mapping
// technique the materials use (none without mapping: the kernel has no mapping code).
void set_texture_flags(KernelVariant& variant, const SceneTextures* textures);

// The OpenCL build options of a variant, e.g. "-cl-std=CL1.2 -DCLS_NO_SPECULAR ...".
std::string build_options(const KernelVariant& variant);

// build_options(choose_variant(...)).
std::string variant_options(const ShadingInputs& inputs, bool float_output, bool light_lists);

} // namespace clshade
