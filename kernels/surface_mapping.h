/* Surface mapping per pixel: normal, bump, parallax, parallax occlusion and relief mapping,
 * as kernels/surface_mapping.md (README, "Surface mapping") fixes them.
 *
 * The record ClsMaterialMapping crosses the host/device boundary (one per material,
 * host/texture/texture.cpp fills it). The lane code below is the shading kernel's
 * (kernels/shade_pixels.cl, CLS_REAL a float16 or double8 vector); the host's double
 * reference evaluates the same formulas one pixel at a time in its own code
 * (host/reference/mapping_reference.cpp), so that the two are independent renderings of
 * the specification.
 *
 * Per pixel: N = normalize(n), T = normalize(t - N (N.t)), B = sign(tw) cross(N, T),
 * V = normalize(eye - p), V_ts = (V.T, V.B, V.N). Each technique gives a shifted texture
 * coordinate uv' (parallax, occlusion, relief) and/or a perturbed normal N' (normal, bump,
 * and the height techniques when the material also has a normal map, sampled at uv').
 * Where the frame is degenerate (n or the projected t of zero length, or not finite) the
 * pixel keeps its normal and uv; where the perturbed normal has zero length, it keeps N.
 *
 * Build options (one per technique a scene's materials use, host/model/kernel_variant.h):
 *   CLS_MAP_NORMAL     some material samples a normal map (mapping "normal", or a height
 *                      technique together with a normal_map)
 *   CLS_MAP_BUMP, CLS_MAP_PARALLAX, CLS_MAP_OCCLUSION, CLS_MAP_RELIEF: the techniques
 * Without any of them the kernel has no mapping code at all.
 */
#ifndef CLSHADE_SURFACE_MAPPING_H
#define CLSHADE_SURFACE_MAPPING_H

#ifndef __OPENCL_VERSION__
#include "kernels/texture_sampling.h"
#endif

/* ClsMaterialMapping.technique. */
#define CLS_MAPPING_NONE 0u
#define CLS_MAPPING_NORMAL 1u
#define CLS_MAPPING_BUMP 2u
#define CLS_MAPPING_PARALLAX 3u
#define CLS_MAPPING_OCCLUSION 4u
#define CLS_MAPPING_RELIEF 5u

/* ClsMaterialMapping.flags. */
#define CLS_MAPPING_FLIP_Y 1u /* normal_map_y "-y": n_ts.y = -n_ts.y */

/* The largest layers and refinement a material may ask for (the loops' bounds). */
#define CLS_MAPPING_MAX_LAYERS 256
#define CLS_MAPPING_MAX_REFINEMENT 16

/* One material's surface mapping. A binding without CLS_TEX_PRESENT: no such map. */
typedef struct ClsMaterialMapping {
    ClsTextureBinding normal; /* normal_map */
    ClsTextureBinding height; /* height_map */
    uint technique;           /* CLS_MAPPING_* */
    uint flags;               /* CLS_MAPPING_FLIP_Y */
    uint layers;              /* 1..256 */
    uint refinement;          /* 0..16 */
    float bump_multiplier;
    float height_scale;
    uint pad[2];
} ClsMaterialMapping;

#ifdef __OPENCL_VERSION__
/* ---- CLS_LANES lanes (OpenCL): the shading kernel. ---- */

#if CLS_LANES == 16
#define CLS_MAP_VECTOR(array) vload16(0, (array))
#else
#define CLS_MAP_VECTOR(array) vload8(0, (array))
#endif

/* Every lane's mapping: parameters as vectors, bindings per lane (gathered). */
typedef struct {
    CLS_REAL technique; /* CLS_MAPPING_*, NONE where the lane is not covered */
    CLS_REAL flip_y, has_normal_map;
    CLS_REAL layers, refinement, bump_multiplier, height_scale;
    CLS_REAL height_width, height_height; /* texels of the height map */
    ClsTextureBinding normal[CLS_LANES], height[CLS_LANES];
} ClsLaneMapping;

CLS_INLINE void cls_gather_mapping(__global const ClsMaterialMapping* mappings, CLS_UINTV ids, CLS_MASK covered,
                                   ClsLaneMapping* l)
{
    CLS_SCALAR v[9][CLS_LANES];
    for (int k = 0; k < CLS_LANES; ++k) {
        __global const ClsMaterialMapping* m = &mappings[((uint*)&ids)[k]];
        l->normal[k] = m->normal;
        l->height[k] = m->height;
        v[0][k] = (CLS_SCALAR)m->technique;
        v[1][k] = (m->flags & CLS_MAPPING_FLIP_Y) ? 1 : 0;
        v[2][k] = (m->normal.flags & CLS_TEX_PRESENT) ? 1 : 0;
        v[3][k] = (CLS_SCALAR)m->layers;
        v[4][k] = (CLS_SCALAR)m->refinement;
        v[5][k] = (CLS_SCALAR)m->bump_multiplier;
        v[6][k] = (CLS_SCALAR)m->height_scale;
        v[7][k] = (CLS_SCALAR)max(m->height.width, 1u);
        v[8][k] = (CLS_SCALAR)max(m->height.height, 1u);
    }
    l->technique = select((CLS_REAL)(0), CLS_MAP_VECTOR(v[0]), covered);
    l->flip_y = CLS_MAP_VECTOR(v[1]);
    l->has_normal_map = CLS_MAP_VECTOR(v[2]);
    l->layers = CLS_MAP_VECTOR(v[3]);
    l->refinement = CLS_MAP_VECTOR(v[4]);
    l->bump_multiplier = CLS_MAP_VECTOR(v[5]);
    l->height_scale = CLS_MAP_VECTOR(v[6]);
    l->height_width = CLS_MAP_VECTOR(v[7]);
    l->height_height = CLS_MAP_VECTOR(v[8]);
}

CLS_INLINE ClsVec3 cls_map_scale(ClsVec3 v, CLS_REAL s)
{
    ClsVec3 r = {v.x * s, v.y * s, v.z * s};
    return r;
}

/* v / |v| (NaN lanes where |v| is 0: the callers test the length first). */
CLS_INLINE ClsVec3 cls_map_normalize(ClsVec3 v, CLS_REAL* len2)
{
    *len2 = cls_dot(v, v);
    return cls_map_scale(v, (CLS_REAL)(1) / sqrt(*len2));
}

/* a.x T + a.y B + a.z N */
CLS_INLINE ClsVec3 cls_map_to_view(CLS_REAL x, CLS_REAL y, CLS_REAL z, ClsVec3 t, ClsVec3 b, ClsVec3 n)
{
    ClsVec3 r = {x * t.x + y * b.x + z * n.x, x * t.y + y * b.y + z * n.y, x * t.z + y * b.z + z * n.z};
    return r;
}

/* The height h(uv) of every lane's height map (red channel). */
CLS_INLINE CLS_REAL cls_map_height(__global const CLS_TEXEL_T* texels, const ClsLaneMapping* l, CLS_REAL u,
                                   CLS_REAL v)
{
    return cls_sample_mixed(texels, l->height, u, v).r;
}

#ifdef CLS_MAP_OCCLUSION
/* Steep parallax with the occlusion interpolation: uv' where the ray P crosses the depth
 * 1 - h, n layers (lanes `on` only; the others keep uv). */
CLS_INLINE void cls_map_occlusion(__global const CLS_TEXEL_T* texels, const ClsLaneMapping* l, CLS_MASK on,
                                  CLS_REAL n, CLS_REAL pu, CLS_REAL pv, CLS_REAL* u, CLS_REAL* v)
{
    const CLS_REAL one = (CLS_REAL)(1), zero = (CLS_REAL)(0);
    const CLS_REAL du = pu / n, dv = pv / n, step = one / n;
    CLS_REAL uc = *u, vc = *v, up = *u, vp = *v, layer = zero, i = zero;
    CLS_REAL d = one - cls_map_height(texels, l, uc, vc), d_prev = d;
    CLS_MASK running = on;
    for (int k = 0; k < CLS_MAPPING_MAX_LAYERS; ++k) {
        running = running & (i < n) & (d > layer);
        if (!cls_any(running))
            break;
        up = select(up, uc, running), vp = select(vp, vc, running);
        uc = select(uc, uc - du, running), vc = select(vc, vc - dv, running);
        layer = select(layer, layer + step, running);
        i = select(i, i + one, running);
        d_prev = select(d_prev, d, running);
        d = select(d, one - cls_map_height(texels, l, uc, vc), running);
    }
    const CLS_REAL after = d - layer, before = d_prev - (layer - step);
    const CLS_REAL span = after - before;
    const CLS_REAL w = select(after / span, zero, span == zero);
    const CLS_MASK moved = on & (i > zero);
    *u = select(*u, up * w + uc * (one - w), moved);
    *v = select(*v, vp * w + vc * (one - w), moved);
}
#endif

#ifdef CLS_MAP_RELIEF
/* Relief mapping: the first of n layers below the height field, then `refinement`
 * bisections; uv' = uv - s P (lanes `on` only). */
CLS_INLINE void cls_map_relief(__global const CLS_TEXEL_T* texels, const ClsLaneMapping* l, CLS_MASK on, CLS_REAL n,
                               CLS_REAL pu, CLS_REAL pv, CLS_REAL* u, CLS_REAL* v)
{
    const CLS_REAL one = (CLS_REAL)(1);
    CLS_MASK found = (CLS_MASK)(0);
    CLS_REAL hit = n;
    for (int k = 1; k <= CLS_MAPPING_MAX_LAYERS; ++k) {
        const CLS_REAL kr = (CLS_REAL)((CLS_SCALAR)k);
        const CLS_MASK test = on & ~found & (kr <= n);
        if (!cls_any(test))
            break;
        const CLS_REAL s = kr / n;
        const CLS_REAL d = one - cls_map_height(texels, l, *u - s * pu, *v - s * pv);
        const CLS_MASK here = test & (d <= s);
        found = found | here;
        hit = select(hit, kr, here);
    }
    CLS_REAL lo = (hit - one) / n, hi = hit / n;
    for (int j = 0; j < CLS_MAPPING_MAX_REFINEMENT; ++j) {
        const CLS_MASK refine = on & found & ((CLS_REAL)((CLS_SCALAR)j) < l->refinement);
        if (!cls_any(refine))
            break;
        const CLS_REAL mid = (lo + hi) * (CLS_SCALAR)0.5;
        const CLS_MASK below = one - cls_map_height(texels, l, *u - mid * pu, *v - mid * pv) <= mid;
        hi = select(hi, mid, refine & below);
        lo = select(lo, mid, refine & ~below);
    }
    const CLS_REAL s = select(one, hi, found);
    *u = select(*u, *u - s * pu, on);
    *v = select(*v, *v - s * pv, on);
}
#endif

/* The per-pixel frame of every lane and the view direction in it; `ok` marks the lanes
 * where it is not degenerate. */
typedef struct {
    ClsVec3 N, T, B;
    CLS_REAL vx, vy, vz; /* V_ts */
    CLS_MASK ok;
} ClsMapFrame;

CLS_INLINE ClsMapFrame cls_map_frame(CLS_GLOBAL const float* eye, ClsVec3 p, ClsVec3 n, ClsVec3 t, CLS_REAL tw)
{
    const CLS_REAL zero = (CLS_REAL)(0), one = (CLS_REAL)(1);
    ClsMapFrame f;
    CLS_REAL n2, t2, v2;
    f.N = cls_map_normalize(n, &n2);
    const CLS_REAL nt = cls_dot(f.N, t);
    f.T = cls_map_normalize((ClsVec3){t.x - f.N.x * nt, t.y - f.N.y * nt, t.z - f.N.z * nt}, &t2);
    const CLS_REAL w = select(one, -one, tw < zero);
    const ClsVec3 N = f.N, T = f.T;
    f.B = (ClsVec3){w * (N.y * T.z - N.z * T.y), w * (N.z * T.x - N.x * T.z), w * (N.x * T.y - N.y * T.x)};
    const ClsVec3 V = cls_map_normalize(
        (ClsVec3){(CLS_SCALAR)eye[0] - p.x, (CLS_SCALAR)eye[1] - p.y, (CLS_SCALAR)eye[2] - p.z}, &v2);
    f.vx = cls_dot(V, f.T), f.vy = cls_dot(V, f.B), f.vz = cls_dot(V, f.N);
    f.ok = (n2 > zero) & (t2 > zero) & (v2 > zero) & cls_isfinite(n2) & cls_isfinite(t2) & cls_isfinite(v2);
    return f;
}

/* uv' of the height techniques (lanes `mapped` with parallax, occlusion or relief; the
 * others keep uv). */
CLS_INLINE void cls_map_shift(__global const CLS_TEXEL_T* texels, const ClsLaneMapping* l, const ClsMapFrame* f,
                              CLS_MASK mapped, CLS_REAL* u, CLS_REAL* v)
{
#if defined(CLS_MAP_OCCLUSION) || defined(CLS_MAP_RELIEF)
    /* The ray through the height field and the layers of the search. */
    const CLS_REAL one = (CLS_REAL)(1);
    const CLS_REAL scale = l->height_scale / fmax(f->vz, (CLS_REAL)((CLS_SCALAR)1e-3));
    const CLS_REAL pu = f->vx * scale, pv = f->vy * scale;
    const CLS_REAL quarter = ceil(l->layers * (CLS_SCALAR)0.25);
    const CLS_REAL layers = fmax(one, round(l->layers + (quarter - l->layers) * fabs(f->vz)));
#endif
#ifdef CLS_MAP_PARALLAX
    {
        const CLS_MASK on = mapped & (l->technique == (CLS_REAL)(CLS_MAPPING_PARALLAX));
        if (cls_any(on)) {
            const CLS_REAL k = l->height_scale * (cls_map_height(texels, l, *u, *v) - (CLS_SCALAR)0.5);
            *u = select(*u, *u + k * f->vx, on);
            *v = select(*v, *v + k * f->vy, on);
        }
    }
#endif
#ifdef CLS_MAP_OCCLUSION
    {
        const CLS_MASK on = mapped & (l->technique == (CLS_REAL)(CLS_MAPPING_OCCLUSION));
        if (cls_any(on))
            cls_map_occlusion(texels, l, on, layers, pu, pv, u, v);
    }
#endif
#ifdef CLS_MAP_RELIEF
    {
        const CLS_MASK on = mapped & (l->technique == (CLS_REAL)(CLS_MAPPING_RELIEF));
        if (cls_any(on))
            cls_map_relief(texels, l, on, layers, pu, pv, u, v);
    }
#endif
}

/* *n = normalize(x T + y B + z N) on the lanes `on`, N where that has zero length. */
CLS_INLINE void cls_map_set_normal(const ClsMapFrame* f, CLS_MASK on, CLS_REAL x, CLS_REAL y, CLS_REAL z, ClsVec3* n)
{
    const CLS_REAL zero = (CLS_REAL)(0);
    CLS_REAL len2;
    const ClsVec3 m = cls_map_normalize(cls_map_to_view(x, y, z, f->T, f->B, f->N), &len2);
    const CLS_MASK ok = (len2 > zero) & cls_isfinite(len2);
    n->x = select(n->x, select(f->N.x, m.x, ok), on);
    n->y = select(n->y, select(f->N.y, m.y, ok), on);
    n->z = select(n->z, select(f->N.z, m.z, ok), on);
}

/* N' of every mapped lane at uv' (u, v): from the normal map (mapping "normal", or a
 * height technique with a normal map), from the height's gradient (bump), else N. */
CLS_INLINE void cls_map_perturb(__global const CLS_TEXEL_T* texels, const ClsLaneMapping* l, const ClsMapFrame* f,
                                CLS_MASK mapped, CLS_REAL u, CLS_REAL v, ClsVec3* n)
{
    CLS_MASK perturbed = (CLS_MASK)(0);
#ifdef CLS_MAP_NORMAL
    {
        const CLS_REAL zero = (CLS_REAL)(0), one = (CLS_REAL)(1);
        const CLS_MASK on = mapped & ((l->technique == (CLS_REAL)(CLS_MAPPING_NORMAL)) |
                                      ((l->technique >= (CLS_REAL)(CLS_MAPPING_PARALLAX)) & (l->has_normal_map > zero)));
        if (cls_any(on)) {
            const ClsColour c = cls_sample_mixed(texels, l->normal, u, v);
            const CLS_REAL sx = c.r * (CLS_SCALAR)2 - one, sz = c.b * (CLS_SCALAR)2 - one;
            const CLS_REAL sy = select(c.g * (CLS_SCALAR)2 - one, one - c.g * (CLS_SCALAR)2, l->flip_y > zero);
            cls_map_set_normal(f, on, sx, sy, sz, n);
            perturbed = perturbed | on;
        }
    }
#endif
#ifdef CLS_MAP_BUMP
    {
        /* Blinn: central differences one texel apart. */
        const CLS_REAL one = (CLS_REAL)(1);
        const CLS_MASK on = mapped & (l->technique == (CLS_REAL)(CLS_MAPPING_BUMP));
        if (cls_any(on)) {
            const CLS_REAL du = one / l->height_width, dv = one / l->height_height;
            const CLS_REAL hu =
                (cls_map_height(texels, l, u + du, v) - cls_map_height(texels, l, u - du, v)) / (du * (CLS_SCALAR)2);
            const CLS_REAL hv =
                (cls_map_height(texels, l, u, v + dv) - cls_map_height(texels, l, u, v - dv)) / (dv * (CLS_SCALAR)2);
            cls_map_set_normal(f, on, -l->bump_multiplier * hu, -l->bump_multiplier * hv, one, n);
            perturbed = perturbed | on;
        }
    }
#endif
    /* Height techniques without a normal map: the unperturbed normal N. */
    const CLS_MASK plain = mapped & ~perturbed;
    n->x = select(n->x, f->N.x, plain), n->y = select(n->y, f->N.y, plain), n->z = select(n->z, f->N.z, plain);
}

/* Maps every lane's surface: *n becomes N' (unchanged for unmapped lanes), *u and *v
 * become uv'. p: position, t and tw: the interpolated tangent and handedness, eye: the
 * eye's position in the shading space. */
CLS_INLINE void cls_map_surface(__global const ClsMaterialMapping* mappings, __global const CLS_TEXEL_T* texels,
                                CLS_GLOBAL const float* eye, CLS_UINTV ids, CLS_MASK covered, ClsVec3 p, ClsVec3 t,
                                CLS_REAL tw, ClsVec3* n, CLS_REAL* u, CLS_REAL* v)
{
    ClsLaneMapping l;
    cls_gather_mapping(mappings, ids, covered, &l);
    CLS_MASK mapped = l.technique != (CLS_REAL)(0);
    if (!cls_any(mapped))
        return;
    const ClsMapFrame f = cls_map_frame(eye, p, *n, t, tw);
    mapped = mapped & f.ok;
    cls_map_shift(texels, &l, &f, mapped, u, v);
    cls_map_perturb(texels, &l, &f, mapped, *u, *v, n);
}

#undef CLS_MAP_VECTOR
#endif /* __OPENCL_VERSION__ */

#endif /* CLSHADE_SURFACE_MAPPING_H */
