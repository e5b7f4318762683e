/* Per-pixel (deferred) shading of a G-buffer.
 *
 * Shape: one work-item shades one chunk of CLS_CHUNK consecutive pixels of a row with
 * explicit vector arithmetic. PoCL does not vectorise the one-pixel-per-work-item form of
 * this model (calls to pow and normalize, float4 values, the light loop), and that form
 * is 30x to 60x slower on the CPU; the chunked form runs near the memory bandwidth.
 * The host passes a list of the chunks that hold at least one covered pixel, so pixels
 * nothing covers cost nothing; it fills the rest of the output with the background.
 *
 * Build options (set by the host from the scene, see host/shading.cpp):
 *   CLS_DOUBLE            lanes in double (device-side reference), else float
 *   CLS_FAST              cheaper formulations (precision "fast")
 *   CLS_POWER_NAIVE       textbook pow(max(R.V, 0), n), for the accuracy benchmark
 *   CLS_SATURATE          terms can reach the float range: clamp them (shading_model.h)
 *   CLS_NO_SPECULAR, CLS_NO_ATTENUATION, CLS_NO_RANGE, CLS_NO_EMISSIVE: skipped terms
 *   CLS_SINGLE_MATERIAL   every covered pixel uses material 0
 *   CLS_LIGHT_LISTS       per-tile light lists (tiled light culling)
 *   CLS_OUTPUT_FLOAT      four float planes instead of packed RGBA8
 *   CLS_TEXTURES          materials sample textures (base_map, kernels/texture_sampling.h);
 *                         CLS_TEX_SECOND: some material has a second_map
 *   CLS_OUTPUT_DOUBLE     with CLS_DOUBLE and CLS_OUTPUT_FLOAT: the planes hold doubles
 *                         (the double mode's check against the host reference)
 */
#ifdef CLS_DOUBLE
#pragma OPENCL EXTENSION cl_khr_fp64 : enable
#define CLS_REAL double8
#define CLS_MASK long8
#define CLS_SCALAR double
#define CLS_LANES 8
#define CLS_LOAD(p, i) convert_double8(vload8(0, (p) + (i)))
#define CLS_LOAD_U(p, i) vload8(0, (p) + (i))
#define CLS_UINTV uint8
#define CLS_MASK_OF_INT(x) convert_long8(x)
#define CLS_INT_OF_MASK(x) convert_int8(x)
#ifdef CLS_OUTPUT_DOUBLE
#define CLS_OUT_T double
#define CLS_STORE_FLOAT(v, p) vstore8((v), 0, (p))
#else
#define CLS_STORE_FLOAT(v, p) vstore8(convert_float8(v), 0, (p))
#endif
#define CLS_STORE_UINT(v, p) vstore8((v), 0, (p))
#else
#define CLS_REAL float16
#define CLS_MASK int16
#define CLS_SCALAR float
#define CLS_LANES 16
#define CLS_LOAD(p, i) vload16(0, (p) + (i))
#define CLS_LOAD_U(p, i) vload16(0, (p) + (i))
#define CLS_UINTV uint16
#define CLS_MASK_OF_INT(x) (x)
#define CLS_INT_OF_MASK(x) (x)
#define CLS_STORE_FLOAT(v, p) vstore16((v), 0, (p))
#define CLS_STORE_UINT(v, p) vstore16((v), 0, (p))
#endif

#include "shading_model.h"
#ifdef CLS_TEXTURES
#include "texture_sampling.h"
#endif

#ifndef CLS_OUT_T
#define CLS_OUT_T float
#endif

#ifndef CLS_CHUNK
#define CLS_CHUNK 16 /* pixels per work-item: a multiple of CLS_LANES (host: set_chunk_pixels) */
#endif
#define CLS_TILE 16

/* The material of every lane: broadcast when the lanes share one (the common case, and
 * the only one with CLS_SINGLE_MATERIAL), gathered lane by lane otherwise. */
CLS_INLINE ClsSurfaceMaterial load_material(__global const ClsMaterial* materials,
                                            CLS_UINTV ids, uint material_count)
{
    ClsSurfaceMaterial m;
#ifndef CLS_SINGLE_MATERIAL
    ids = min(ids, (CLS_UINTV)(material_count - 1));
    uint first = ids.s0;
    if (any(ids != (CLS_UINTV)first)) {
        CLS_SCALAR v[17][CLS_LANES];
        for (int lane = 0; lane < CLS_LANES; ++lane) {
            uint id = ((uint*)&ids)[lane];
            __global const float* f = (__global const float*)&materials[id];
            for (int k = 0; k < 17; ++k)
                v[k][lane] = f[k];
        }
#define CLS_LANE_VECTOR(k) (*(CLS_REAL*)v[k])
        m.ke.r = CLS_LANE_VECTOR(0); m.ke.g = CLS_LANE_VECTOR(1);
        m.ke.b = CLS_LANE_VECTOR(2); m.ke.a = CLS_LANE_VECTOR(3);
        m.ka.r = CLS_LANE_VECTOR(4); m.ka.g = CLS_LANE_VECTOR(5);
        m.ka.b = CLS_LANE_VECTOR(6); m.ka.a = CLS_LANE_VECTOR(7);
        m.kd.r = CLS_LANE_VECTOR(8); m.kd.g = CLS_LANE_VECTOR(9);
        m.kd.b = CLS_LANE_VECTOR(10); m.kd.a = CLS_LANE_VECTOR(11);
        m.ks.r = CLS_LANE_VECTOR(12); m.ks.g = CLS_LANE_VECTOR(13);
        m.ks.b = CLS_LANE_VECTOR(14); m.ks.a = CLS_LANE_VECTOR(15);
        m.shininess = CLS_LANE_VECTOR(16);
#undef CLS_LANE_VECTOR
        return m;
    }
#else
    uint first = 0;
#endif
    __global const ClsMaterial* one = &materials[first];
    m.ke.r = (CLS_REAL)(one->ke[0]); m.ke.g = (CLS_REAL)(one->ke[1]);
    m.ke.b = (CLS_REAL)(one->ke[2]); m.ke.a = (CLS_REAL)(one->ke[3]);
    m.ka.r = (CLS_REAL)(one->ka[0]); m.ka.g = (CLS_REAL)(one->ka[1]);
    m.ka.b = (CLS_REAL)(one->ka[2]); m.ka.a = (CLS_REAL)(one->ka[3]);
    m.kd.r = (CLS_REAL)(one->kd[0]); m.kd.g = (CLS_REAL)(one->kd[1]);
    m.kd.b = (CLS_REAL)(one->kd[2]); m.kd.a = (CLS_REAL)(one->kd[3]);
    m.ks.r = (CLS_REAL)(one->ks[0]); m.ks.g = (CLS_REAL)(one->ks[1]);
    m.ks.b = (CLS_REAL)(one->ks[2]); m.ks.a = (CLS_REAL)(one->ks[3]);
    m.shininess = (CLS_REAL)(one->shininess);
    return m;
}

#ifndef CLS_OUTPUT_FLOAT
/* round(clamp(c, 0, 1) * 255) per channel, packed as RGBA8 in one uint (R lowest byte). */
CLS_INLINE CLS_UINTV pack_rgba8(ClsColour c)
{
    CLS_REAL zero = (CLS_REAL)(0), one = (CLS_REAL)(1), scale = (CLS_REAL)(255);
#ifdef CLS_DOUBLE
#define CLS_TO_BYTE(x) convert_uint8_sat_rte(clamp((x), zero, one) * scale)
    return CLS_TO_BYTE(c.r) | (CLS_TO_BYTE(c.g) << 8) | (CLS_TO_BYTE(c.b) << 16) |
           (CLS_TO_BYTE(c.a) << 24);
#undef CLS_TO_BYTE
#else
    /* PoCL 3.1 does not vectorise convert_uint16_sat_rte (64 scalar conversions a chunk).
     * The same rounding from float operations: for v in [0, 255], v + 2^23 rounds v to the
     * nearest integer, ties to even (the float's unit in the last place is 1 there), and
     * leaves it in the low mantissa bits. v is its own statement, so no FMA contracts the
     * product into the sum. clamp sends NaN to 0, as the conversion does. */
    CLS_REAL r = clamp(c.r, zero, one) * scale, g = clamp(c.g, zero, one) * scale;
    CLS_REAL b = clamp(c.b, zero, one) * scale, a = clamp(c.a, zero, one) * scale;
    const CLS_REAL magic = (CLS_REAL)(8388608.0f);
    CLS_UINTV byte = (CLS_UINTV)(0xFFu);
    return (as_uint16(r + magic) & byte) | ((as_uint16(g + magic) & byte) << 8) |
           ((as_uint16(b + magic) & byte) << 16) | ((as_uint16(a + magic) & byte) << 24);
#endif
}
#endif

__kernel void shade_pixels(__global const ClsFrame* frame, __global const ClsMaterial* materials,
                           __global const ClsLight* lights, __global const float* px,
                           __global const float* py, __global const float* pz,
                           __global const float* nx, __global const float* ny,
                           __global const float* nz, __global const uint* material,
                           __global const uint* chunks, uint chunk_count,
                           __global const uint* tile_light_offsets,
                           __global const uint* tile_light_indices,
#ifdef CLS_OUTPUT_FLOAT
                           __global CLS_OUT_T* out_r, __global CLS_OUT_T* out_g,
                           __global CLS_OUT_T* out_b, __global CLS_OUT_T* out_a
#else
                           __global uint* out_rgba8
#endif
#ifdef CLS_TEXTURES
                           , __global const float* tex_u, __global const float* tex_v,
                           __global const ClsMaterialTextures* material_textures,
                           __global const CLS_TEXEL_T* texels
#endif
)
{
    uint chunk = get_global_id(0);
    if (chunk >= chunk_count)
        return; /* padding work-item: PoCL has no non-uniform work-groups */
    uint start = chunks[chunk];

#ifdef CLS_LIGHT_LISTS
    uint row = start / frame->stride;
    uint tile = (row / CLS_TILE) * frame->tiles_x + (start - row * frame->stride) / CLS_TILE;
    uint first_light = tile_light_offsets[tile];
    uint end_light = tile_light_offsets[tile + 1];
#else
    uint first_light = 0;
    uint end_light = frame->light_count;
#endif

    for (uint part = 0; part < CLS_CHUNK; part += CLS_LANES) {
        uint base = start + part;
        ClsVec3 p = {CLS_LOAD(px, base), CLS_LOAD(py, base), CLS_LOAD(pz, base)};
        ClsVec3 n = {CLS_LOAD(nx, base), CLS_LOAD(ny, base), CLS_LOAD(nz, base)};
        CLS_UINTV ids = CLS_LOAD_U(material, base);
        CLS_MASK shade = CLS_MASK_OF_INT(ids != (CLS_UINTV)CLS_NO_MATERIAL) &
                         cls_isfinite(p.x) & cls_isfinite(p.y) & cls_isfinite(p.z) &
                         cls_isfinite(n.x) & cls_isfinite(n.y) & cls_isfinite(n.z);

        ClsSurfaceMaterial m = load_material(materials, ids, frame->material_count);
        ClsSurface s = cls_surface(p, n, frame->eye);
        ClsColour lit = {(CLS_REAL)(0), (CLS_REAL)(0), (CLS_REAL)(0), (CLS_REAL)(0)};
        for (uint i = first_light; i < end_light; ++i) {
#ifdef CLS_LIGHT_LISTS
            __global const ClsLight* light = &lights[tile_light_indices[i]];
            /* A listed point light that reaches none of the chunk's lanes adds nothing: skip
             * it (a branch uniform over the work-item). The squared test is widened by
             * 1e-4 so that it never drops a lane the model's own range test keeps. */
            if (light->position[3] != 0.0f) {
                CLS_REAL dx = (CLS_SCALAR)light->position[0] - p.x;
                CLS_REAL dy = (CLS_SCALAR)light->position[1] - p.y;
                CLS_REAL dz = (CLS_SCALAR)light->position[2] - p.z;
                CLS_SCALAR r = light->attenuation[3];
                if (!any(dx * dx + dy * dy + dz * dz <= (CLS_REAL)(r * r * (CLS_SCALAR)1.0001)))
                    continue;
            }
#else
            __global const ClsLight* light = &lights[i];
#endif
            cls_add_light(&lit, &s, &m, light);
        }
#ifdef CLS_TEXTURES
        /* The texture colour per lane (kernels/texture_sampling.h). */
        CLS_MASK replace;
#ifdef CLS_SINGLE_MATERIAL
        CLS_UINTV tex_ids = (CLS_UINTV)(0);
#else
        CLS_UINTV tex_ids = min(ids, (CLS_UINTV)(frame->material_count - 1));
#endif
        ClsColour tex = cls_texture_lanes(texels, material_textures, tex_ids, CLS_LOAD(tex_u, base),
                                          CLS_LOAD(tex_v, base), &replace);
#else
        ClsColour tex = {(CLS_REAL)(1), (CLS_REAL)(1), (CLS_REAL)(1), (CLS_REAL)(1)};
#endif
#ifdef CLS_NO_EMISSIVE
        m.ke.r = m.ke.g = m.ke.b = m.ke.a = (CLS_REAL)(0);
#endif
        ClsColour c = cls_combine(&m, frame->ambient_sum, lit, tex);
#ifdef CLS_TEXTURES
        /* texture_mode "replace": the texture colour, unlit. */
        c.r = select(c.r, tex.r, replace);
        c.g = select(c.g, tex.g, replace);
        c.b = select(c.b, tex.b, replace);
        c.a = select(c.a, tex.a, replace);
#endif

        ClsColour bg = {(CLS_REAL)(frame->background[0]), (CLS_REAL)(frame->background[1]),
                        (CLS_REAL)(frame->background[2]), (CLS_REAL)(frame->background[3])};
#ifdef CLS_OUTPUT_FLOAT
        CLS_STORE_FLOAT(select(bg.r, c.r, shade), out_r + base);
        CLS_STORE_FLOAT(select(bg.g, c.g, shade), out_g + base);
        CLS_STORE_FLOAT(select(bg.b, c.b, shade), out_b + base);
        CLS_STORE_FLOAT(select(bg.a, c.a, shade), out_a + base);
#else
        CLS_UINTV packed = select(pack_rgba8(bg), pack_rgba8(c), CLS_INT_OF_MASK(shade));
        CLS_STORE_UINT(packed, out_rgba8 + base);
#endif
    }
}
