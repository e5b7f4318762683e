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
 *   CLS_NO_SPECULAR, CLS_NO_ATTENUATION, CLS_NO_RANGE, CLS_NO_EMISSIVE: skipped terms
 *   CLS_SINGLE_MATERIAL   every covered pixel uses material 0
 *   CLS_LIGHT_LISTS       per-tile light lists (tiled light culling)
 *   CLS_OUTPUT_FLOAT      four float planes instead of packed RGBA8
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
#define CLS_STORE_FLOAT(v, p) vstore8(convert_float8(v), 0, (p))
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

#define CLS_CHUNK 16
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
#else
#define CLS_TO_BYTE(x) convert_uint16_sat_rte(clamp((x), zero, one) * scale)
#endif
    return CLS_TO_BYTE(c.r) | (CLS_TO_BYTE(c.g) << 8) | (CLS_TO_BYTE(c.b) << 16) |
           (CLS_TO_BYTE(c.a) << 24);
#undef CLS_TO_BYTE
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
                           __global float* out_r, __global float* out_g, __global float* out_b,
                           __global float* out_a
#else
                           __global uint* out_rgba8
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
#else
            __global const ClsLight* light = &lights[i];
#endif
            cls_add_light(&lit, &s, &m, light);
        }
        ClsColour tex = {(CLS_REAL)(1), (CLS_REAL)(1), (CLS_REAL)(1), (CLS_REAL)(1)};
#ifdef CLS_NO_EMISSIVE
        m.ke.r = m.ke.g = m.ke.b = m.ke.a = (CLS_REAL)(0);
#endif
        ClsColour c = cls_combine(&m, frame->ambient_sum, lit, tex);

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
