/* Per-pixel (deferred) shading of a G-buffer.
 *
 * Shape: one work-item shades one chunk of CLS_CHUNK consecutive pixels of a row with
 * explicit vector arithmetic. PoCL does not vectorise the one-pixel-per-work-item form of
 * this model (calls to pow and normalize, float4 values, the light loop), and that form
 * is 30x to 60x slower on the CPU; the chunked form runs near the memory bandwidth.
 * The host passes a list of the chunks that hold at least one covered pixel (from the
 * G-buffer's coverage index, host/raster/coverage.h), so pixels nothing covers cost nothing; it
 * fills the rest of the output with the background.
 * Covered pixels with a non-finite input get the background too; the kernel counts them
 * (invalid_count). Float lanes take a common path, chosen once per chunk, where every
 * vector length is in range (shading_model.h, cls_plain): no scaling, no masks, and
 * invalid or uncovered lanes given a harmless surface so that they do not leave it.
 * Where the per-pixel work is cheap, instructions count, and on x86 the vector square
 * roots and divisions most (fast mode replaces them by estimates, shading_model.h): keep
 * every change measured (clshade-bench, kernel rows against the copy kernel).
 *
 * Build options (set by the host from the scene, see host/shade/pixel_shader.cpp):
 *   CLS_DOUBLE            lanes in double (device-side reference), else float
 *   CLS_FAST              cheaper formulations (precision "fast": rsqrt, shorter
 *                         polynomials, shading_model.h)
 *   CLS_POWER_NAIVE       textbook pow(max(R.V, 0), n), for the accuracy benchmark
 *   CLS_SATURATE          terms can reach the float range: clamp them (shading_model.h)
 *   CLS_NO_SPECULAR, CLS_NO_ATTENUATION, CLS_NO_RANGE, CLS_NO_EMISSIVE: skipped terms
 *   CLS_NO_LIGHT_ALPHA    no light adds to alpha (every Kd.a Ld.a and Ks.a Ls.a is 0, as
 *                         in the default materials): alpha is Ke.a + Ka.a sum(La.a)
 *   CLS_SINGLE_MATERIAL   every covered pixel uses material 0
 *   CLS_PREMULTIPLIED     the host folded the material's Kd, Ks, Ka into the lights and
 *                         the ambient sum (shading_model.h); CLS_SCALE_255: and the factor
 *                         255 of the RGBA8 conversion, into those and Ke
 *   CLS_EYE_ORIGIN        the eye is at the origin of the shading space (view space)
 *   CLS_NONZERO_SHININESS no material has shininess 0 (no 0^0 = 1 case)
 *   CLS_NONNEGATIVE       no coefficient, light colour or attenuation factor is negative
 *                         and there are no textures: colours are >= 0 (the RGBA8 packing
 *                         skips its lower clamp)
 *   CLS_LIGHT_LISTS       per-tile light lists (tiled light culling)
 *   CLS_OUTPUT_FLOAT      four float planes instead of packed RGBA8
 *   CLS_TEXTURES          materials sample textures (base_map, kernels/texture_sampling.h);
 *                         CLS_TEX_SECOND: some material has a second_map
 *   CLS_OUTPUT_DOUBLE     with CLS_DOUBLE and CLS_OUTPUT_FLOAT: the planes hold doubles
 *                         (the double mode's check against the host reference)
 *   CLS_NO_PREFETCH       no software prefetch of the chunks ahead (Clang on x86-64 only)
 *   CLS_MAP_NORMAL, CLS_MAP_BUMP, CLS_MAP_PARALLAX, CLS_MAP_OCCLUSION, CLS_MAP_RELIEF:
 *                         surface mapping (kernels/surface_mapping.h); the kernel then
 *                         takes the texture arguments and the tangent planes
 */
#include "diagnostics.h"
#if defined(CLS_MAP_NORMAL) || defined(CLS_MAP_BUMP) || defined(CLS_MAP_PARALLAX) || defined(CLS_MAP_OCCLUSION) ||      \
    defined(CLS_MAP_RELIEF)
#define CLS_MAP_ANY /* some material maps its surface */
#endif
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
#define CLS_MASK_INT int8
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
#define CLS_MASK_INT int16
#define CLS_STORE_FLOAT(v, p) vstore16((v), 0, (p))
#define CLS_STORE_UINT(v, p) vstore16((v), 0, (p))
#endif

#if !defined(CLS_OUTPUT_FLOAT) && !defined(CLS_TEXTURES)
#define CLS_COMBINE_UNCLAMPED /* the RGBA8 clamp covers the float one (shading_model.h) */
#endif
#include "shading_model.h"
#if defined(CLS_TEXTURES) || defined(CLS_MAP_ANY)
#include "texture_sampling.h"
#endif
#ifdef CLS_MAP_ANY
#include "surface_mapping.h"
#endif

#ifndef CLS_OUT_T
#define CLS_OUT_T float
#endif

#ifndef CLS_CHUNK
#define CLS_CHUNK CLS_CHUNK_PIXELS /* pixels per work-item: a multiple of CLS_LANES (host: set_chunk_pixels) */
#endif

/* The material of every lane: broadcast when the lanes share one (the common case, and
 * the only one with CLS_SINGLE_MATERIAL), gathered lane by lane otherwise. */
CLS_INLINE ClsSurfaceMaterial load_material(__global const ClsMaterial* materials, CLS_UINTV ids, uint material_count)
{
    ClsSurfaceMaterial m;
#ifndef CLS_SINGLE_MATERIAL
    ids = min(ids, (CLS_UINTV)(material_count - 1));
    uint first = ids.s0;
    if (cls_any(ids != (CLS_UINTV)first)) {
        CLS_SCALAR v[17][CLS_LANES];
        for (int lane = 0; lane < CLS_LANES; ++lane) {
            /* By field: reading the record's 17 floats through a pointer to ke[0] would
             * index ke past its 4 elements. */
            __global const ClsMaterial* own = &materials[((uint*)&ids)[lane]];
            for (int k = 0; k < 4; ++k) {
                v[k][lane] = (CLS_SCALAR)own->ke[k];
                v[4 + k][lane] = (CLS_SCALAR)own->ka[k];
                v[8 + k][lane] = (CLS_SCALAR)own->kd[k];
                v[12 + k][lane] = (CLS_SCALAR)own->ks[k];
            }
            v[16][lane] = (CLS_SCALAR)own->shininess;
        }
#define CLS_LANE_VECTOR(k) (*(CLS_REAL*)v[k])
        m.ke.r = CLS_LANE_VECTOR(0);
        m.ke.g = CLS_LANE_VECTOR(1);
        m.ke.b = CLS_LANE_VECTOR(2);
        m.ke.a = CLS_LANE_VECTOR(3);
        m.ka.r = CLS_LANE_VECTOR(4);
        m.ka.g = CLS_LANE_VECTOR(5);
        m.ka.b = CLS_LANE_VECTOR(6);
        m.ka.a = CLS_LANE_VECTOR(7);
        m.kd.r = CLS_LANE_VECTOR(8);
        m.kd.g = CLS_LANE_VECTOR(9);
        m.kd.b = CLS_LANE_VECTOR(10);
        m.kd.a = CLS_LANE_VECTOR(11);
        m.ks.r = CLS_LANE_VECTOR(12);
        m.ks.g = CLS_LANE_VECTOR(13);
        m.ks.b = CLS_LANE_VECTOR(14);
        m.ks.a = CLS_LANE_VECTOR(15);
        m.shininess = CLS_LANE_VECTOR(16);
#undef CLS_LANE_VECTOR
        return m;
    }
#else
    uint first = 0;
#endif
    __global const ClsMaterial* one = &materials[first];
    m.ke.r = (CLS_REAL)(one->ke[0]);
    m.ke.g = (CLS_REAL)(one->ke[1]);
    m.ke.b = (CLS_REAL)(one->ke[2]);
    m.ke.a = (CLS_REAL)(one->ke[3]);
    m.ka.r = (CLS_REAL)(one->ka[0]);
    m.ka.g = (CLS_REAL)(one->ka[1]);
    m.ka.b = (CLS_REAL)(one->ka[2]);
    m.ka.a = (CLS_REAL)(one->ka[3]);
    m.kd.r = (CLS_REAL)(one->kd[0]);
    m.kd.g = (CLS_REAL)(one->kd[1]);
    m.kd.b = (CLS_REAL)(one->kd[2]);
    m.kd.a = (CLS_REAL)(one->kd[3]);
    m.ks.r = (CLS_REAL)(one->ks[0]);
    m.ks.g = (CLS_REAL)(one->ks[1]);
    m.ks.b = (CLS_REAL)(one->ks[2]);
    m.ks.a = (CLS_REAL)(one->ks[3]);
    m.shininess = (CLS_REAL)(one->shininess);
    return m;
}

#ifndef CLS_OUTPUT_FLOAT
#ifndef CLS_DOUBLE
/* round(clamp(v, 0, 255)) per channel of a colour already scaled by 255, packed as RGBA8
 * in one uint (R lowest byte). PoCL 3.1 does not vectorise convert_uint16_sat_rte (64
 * scalar conversions a chunk); the same rounding from float operations: for v in
 * [0, 255], v + 2^23 rounds v to the nearest integer, ties to even (the float's unit in
 * the last place is 1 there), and leaves it in the low mantissa bits. The clamps compare
 * and select: NaN compares false and becomes 0, as in the conversion. */
CLS_INLINE CLS_UINTV pack_rgba8_scaled(ClsColour v, int nonnegative)
{
    CLS_REAL zero = (CLS_REAL)(0), top = (CLS_REAL)(255);
    if (!nonnegative) { /* nonnegative: the caller knows no channel is below 0 (or NaN) */
        v.r = cls_max(v.r, zero);
        v.g = cls_max(v.g, zero);
        v.b = cls_max(v.b, zero);
        v.a = cls_max(v.a, zero);
    }
    CLS_REAL r = cls_min(v.r, top), g = cls_min(v.g, top), b = cls_min(v.b, top), a = cls_min(v.a, top);
    const CLS_REAL magic = (CLS_REAL)(8388608.0f);
    CLS_UINTV byte = (CLS_UINTV)(0xFFu);
    return (as_uint16(r + magic) & byte) | ((as_uint16(g + magic) & byte) << 8) |
           ((as_uint16(b + magic) & byte) << 16) | ((as_uint16(a + magic) & byte) << 24);
}
#endif

/* round(clamp(c, 0, 1) * 255) per channel, packed as RGBA8. */
CLS_INLINE CLS_UINTV pack_rgba8(ClsColour c)
{
    CLS_REAL scale = (CLS_REAL)(255);
#ifdef CLS_DOUBLE
    CLS_REAL zero = (CLS_REAL)(0), one = (CLS_REAL)(1);
#define CLS_TO_BYTE(x) convert_uint8_sat_rte(clamp((x), zero, one) * scale)
    return CLS_TO_BYTE(c.r) | (CLS_TO_BYTE(c.g) << 8) | (CLS_TO_BYTE(c.b) << 16) | (CLS_TO_BYTE(c.a) << 24);
#undef CLS_TO_BYTE
#else
    /* clamp(x, 0, 1) * 255 = clamp(x * 255, 0, 255): rounding is monotonic and 1 * 255 is
     * exact. */
    ClsColour v = {c.r * scale, c.g * scale, c.b * scale, c.a * scale};
    return pack_rgba8_scaled(v, 0);
#endif
}
#endif

/* Adds the lights [first_light, end_light) (of the tile's list with CLS_LIGHT_LISTS) to
 * *lit. Inlined once for each surface path, so that the common one knows its masks. */
CLS_INLINE void add_lights(ClsColour* lit, const ClsSurface* s, const ClsSurfaceMaterial* m,
                           __global const ClsLight* lights, __global const uint* tile_light_indices, uint first_light,
                           uint end_light)
{
    for (uint i = first_light; i < end_light; ++i) {
#ifdef CLS_LIGHT_LISTS
        __global const ClsLight* light = &lights[tile_light_indices[i]];
        /* A listed point light that reaches none of the chunk's lanes adds nothing: skip it
         * (a branch uniform over the work-item). The squared test is widened by 1e-4 so
         * that it never drops a lane the model's own range test keeps. */
        if (light->position[3] != 0.0f) {
            CLS_REAL dx = (CLS_SCALAR)light->position[0] - s->p.x;
            CLS_REAL dy = (CLS_SCALAR)light->position[1] - s->p.y;
            CLS_REAL dz = (CLS_SCALAR)light->position[2] - s->p.z;
            CLS_SCALAR r = light->attenuation[3];
            if (!cls_any(dx * dx + dy * dy + dz * dz <= (CLS_REAL)(r * r * (CLS_SCALAR)1.0001)))
                continue;
        }
#else
        __global const ClsLight* light = &lights[i];
#endif
        cls_add_light(lit, s, m, light);
    }
}

#include "chunk_prefetch.h"

__kernel void shade_pixels(__global const ClsFrame* frame, __global const ClsMaterial* materials,
                           __global const ClsLight* lights, __global const float* px, __global const float* py,
                           __global const float* pz, __global const float* nx, __global const float* ny,
                           __global const float* nz, __global const uint* material, __global const uint* chunks,
                           uint chunk_count, __global const uint* tile_light_offsets,
                           __global const uint* tile_light_indices, volatile __global uint* invalid_count,
#ifdef CLS_OUTPUT_FLOAT
                           __global CLS_OUT_T* out_r, __global CLS_OUT_T* out_g, __global CLS_OUT_T* out_b,
                           __global CLS_OUT_T* out_a
#else
                           __global uint* out_rgba8
#endif
#if defined(CLS_TEXTURES) || defined(CLS_MAP_ANY)
                           ,
                           __global const float* tex_u, __global const float* tex_v,
                           __global const ClsMaterialTextures* material_textures, __global const CLS_TEXEL_T* texels
#endif
#ifdef CLS_MAP_ANY
                           ,
                           __global const float* tan_x, __global const float* tan_y, __global const float* tan_z,
                           __global const float* tan_w, __global const ClsMaterialMapping* material_mappings
#endif
)
{
    uint chunk = get_global_id(0);
    if (chunk >= chunk_count)
        return; /* padding work-item: PoCL has no non-uniform work-groups */
    uint start = chunks[chunk];
    cls_prefetch_chunk(px, py, pz, nx, ny, nz, material, chunks, chunk, chunk_count);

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
        CLS_MASK covered = CLS_MASK_OF_INT(ids != (CLS_UINTV)CLS_NO_MATERIAL);
        ClsSurfaceMaterial m = load_material(materials, ids, frame->material_count);
#ifdef CLS_MAP_ANY
        /* Surface mapping (kernels/surface_mapping.h): the perturbed normal, and the
         * shifted texture coordinates every map of the pixel samples. */
        CLS_REAL map_u = CLS_LOAD(tex_u, base), map_v = CLS_LOAD(tex_v, base);
        {
#ifdef CLS_SINGLE_MATERIAL
            CLS_UINTV map_ids = (CLS_UINTV)(0);
#else
            CLS_UINTV map_ids = min(ids, (CLS_UINTV)(frame->material_count - 1));
#endif
            ClsVec3 t = {CLS_LOAD(tan_x, base), CLS_LOAD(tan_y, base), CLS_LOAD(tan_z, base)};
            cls_map_surface(material_mappings, texels, frame->eye, map_ids, covered, p, t, CLS_LOAD(tan_w, base), &n,
                            &map_u, &map_v);
        }
#endif
#ifdef CLS_PREMULTIPLIED
        /* The ambient term Ka * sum(La), folded into the sum's start (shading_model.h). */
        ClsColour lit = {(CLS_REAL)(frame->ambient_sum[0]), (CLS_REAL)(frame->ambient_sum[1]),
                         (CLS_REAL)(frame->ambient_sum[2]), (CLS_REAL)(frame->ambient_sum[3])};
#else
        ClsColour lit = {(CLS_REAL)(0), (CLS_REAL)(0), (CLS_REAL)(0), (CLS_REAL)(0)};
#endif
        CLS_MASK shade = covered;
        int every_lane = cls_all(covered); /* whether shade is all true: a scalar, tested once */
        ClsSurface s;
#ifdef CLS_FLOAT_LANES
        /* Lanes not shaded hold whatever the G-buffer's clear left there: give them a
         * harmless surface (a unit normal, one unit in front of the eye), so that they do
         * not send the chunk down the careful path. Their colour is the background. */
#define CLS_SANITIZE(keep)                                                                                             \
    do {                                                                                                               \
        p.x = select((CLS_REAL)(frame->eye[0]), p.x, (keep));                                                          \
        p.y = select((CLS_REAL)(frame->eye[1]), p.y, (keep));                                                          \
        p.z = select((CLS_REAL)(frame->eye[2] - 1.0f), p.z, (keep));                                                   \
        n.x = select((CLS_REAL)(0.0f), n.x, (keep));                                                                   \
        n.y = select((CLS_REAL)(0.0f), n.y, (keep));                                                                   \
        n.z = select((CLS_REAL)(1.0f), n.z, (keep));                                                                   \
    } while (0)
        if (!every_lane)
            CLS_SANITIZE(covered);
#ifdef CLS_EYE_ORIGIN
        const CLS_SCALAR v_sign = -1.0f; /* the eye at the origin (view space): V = -p / |p| */
#define CLS_TO_EYE                                                                                                     \
    {                                                                                                                  \
        p.x, p.y, p.z                                                                                                  \
    }
#else
        const CLS_SCALAR v_sign = 1.0f;
#define CLS_TO_EYE {frame->eye[0] - p.x, frame->eye[1] - p.y, frame->eye[2] - p.z}
#endif
        ClsVec3 to_eye = CLS_TO_EYE;
        CLS_REAL n2 = cls_dot(n, n), v2 = cls_dot(to_eye, to_eye);
        /* The common case, one test for the chunk (shading_model.h, cls_plain): squared
         * lengths of N and of V in range on every lane. That also makes every input finite,
         * so the finiteness test is only needed where it fails. */
        int plain = cls_all(cls_plain(n2) & cls_plain(v2));
#else
        int plain = 0;
#endif
        if (!plain) {
            CLS_MASK finite = cls_isfinite(p.x) & cls_isfinite(p.y) & cls_isfinite(p.z) & cls_isfinite(n.x) &
                              cls_isfinite(n.y) & cls_isfinite(n.z);
            CLS_MASK invalid = covered & ~finite;
            if (cls_any(invalid)) {
                /* Covered pixels with a non-finite input get the background, as uncovered
                 * ones (and, float lanes, the same harmless surface: the chunk's other
                 * pixels come out as if they were uncovered); the host reports how many
                 * (one atomic per such chunk). */
                CLS_MASK_INT bad = CLS_INT_OF_MASK(invalid);
                uint count = 0;
                for (int lane = 0; lane < CLS_LANES; ++lane)
                    count += ((int*)&bad)[lane] != 0;
                atomic_add(invalid_count, count);
                shade = covered & finite;
                every_lane = 0;
#ifdef CLS_FLOAT_LANES
                CLS_SANITIZE(shade);
                ClsVec3 e = CLS_TO_EYE;
                to_eye = e;
                n2 = cls_dot(n, n);
                v2 = cls_dot(to_eye, to_eye);
                plain = cls_all(cls_plain(n2) & cls_plain(v2));
#endif
            }
        }
#ifdef CLS_FLOAT_LANES
#undef CLS_SANITIZE
#undef CLS_TO_EYE
        if (plain) {
            s = cls_surface_plain(p, n, to_eye, v_sign, n2, v2);
            add_lights(&lit, &s, &m, lights, tile_light_indices, first_light, end_light);
        } else
#endif
        {
            s = cls_surface(p, n, frame->eye);
            add_lights(&lit, &s, &m, lights, tile_light_indices, first_light, end_light);
        }
#ifdef CLS_TEXTURES
        /* The texture colour per lane (kernels/texture_sampling.h). */
        CLS_MASK replace;
#ifdef CLS_SINGLE_MATERIAL
        CLS_UINTV tex_ids = (CLS_UINTV)(0);
#else
        CLS_UINTV tex_ids = min(ids, (CLS_UINTV)(frame->material_count - 1));
#endif
#ifdef CLS_MAP_ANY
        ClsColour tex = cls_texture_lanes(texels, material_textures, tex_ids, map_u, map_v, &replace);
#else
        ClsColour tex = cls_texture_lanes(texels, material_textures, tex_ids, CLS_LOAD(tex_u, base),
                                          CLS_LOAD(tex_v, base), &replace);
#endif
#else
        ClsColour tex = {(CLS_REAL)(1), (CLS_REAL)(1), (CLS_REAL)(1), (CLS_REAL)(1)};
#endif
        ClsColour c = cls_combine(&m, frame->ambient_sum, lit, tex);
#ifdef CLS_TEXTURES
        /* texture_mode "replace": the texture colour, unlit. */
        c.r = select(c.r, tex.r, replace);
        c.g = select(c.g, tex.g, replace);
        c.b = select(c.b, tex.b, replace);
        c.a = select(c.a, tex.a, replace);
#endif

        /* The background where a lane is uncovered or invalid (a branch uniform over the
         * work-item: most chunks shade every lane). */
        ClsColour bg = {(CLS_REAL)(frame->background[0]), (CLS_REAL)(frame->background[1]),
                        (CLS_REAL)(frame->background[2]), (CLS_REAL)(frame->background[3])};
#ifdef CLS_OUTPUT_FLOAT
        if (!every_lane) {
            c.r = select(bg.r, c.r, shade);
            c.g = select(bg.g, c.g, shade);
            c.b = select(bg.b, c.b, shade);
            c.a = select(bg.a, c.a, shade);
        }
        CLS_STORE_FLOAT(c.r, out_r + base);
        CLS_STORE_FLOAT(c.g, out_g + base);
        CLS_STORE_FLOAT(c.b, out_b + base);
        CLS_STORE_FLOAT(c.a, out_a + base);
#else
#if defined(CLS_SCALE_255) && defined(CLS_NONNEGATIVE)
        CLS_UINTV packed = pack_rgba8_scaled(c, 1); /* the host scaled the colours by 255 */
#elif defined(CLS_SCALE_255)
        CLS_UINTV packed = pack_rgba8_scaled(c, 0);
#else
        CLS_UINTV packed = pack_rgba8(c);
#endif
        if (!every_lane)
            packed = select(pack_rgba8(bg), packed, CLS_INT_OF_MASK(shade));
        CLS_STORE_UINT(packed, out_rgba8 + base);
#endif
    }
}
