/* Texture sampling, written once in the common subset of OpenCL C and C++.
 *
 * The rules are those of texture2D() on an OpenGL texture without mipmaps:
 *   - UV (0, 0) is the bottom-left corner of the image and (1, 1) the top-right; texel
 *     (i, j) covers [i, i+1] x [j, j+1] in texel units (u * width, v * height), so its
 *     centre is at half-integers. Row j = 0 is the bottom row of the image file.
 *   - GL_LINEAR: the four texels around (u * width - 1/2, v * height - 1/2), weighted
 *     bilinearly by the fractional parts; GL_NEAREST: the texel containing
 *     (u * width, v * height).
 *   - The wrap mode applies to each texel index: GL_REPEAT takes it modulo the size,
 *     GL_CLAMP_TO_EDGE clamps it to [0, size - 1].
 *   - Texels are RGBA: 8-bit images as value / 255 (no gamma), stored packed RGBA8 when
 *     every image of the scene is 8-bit (CLS_TEX_RGBA8), else as floats.
 *
 * Accuracy: u * width is not exact in float for sizes that are not powers of two; the
 * rounding error of the product is recovered with one fma, so the bilinear weights are
 * within a few float ulps of the exact ones (the double path computes them exactly) as
 * long as |u * width| < 2^22. Coordinates that are not finite sample at 0; coordinates
 * are clamped to +-CLS_TEX_COORD_LIMIT; whatever the input, every index stays within
 * the image (the sampler never reads outside its texels).
 *
 * Three users share it: the shading kernel (kernels/shade_pixels.cl, with CLS_REAL a
 * float16 or double8 vector: the coordinate arithmetic and the blend run on vectors,
 * only the texel fetch is a gather, lane by lane), the double-precision host reference
 * and the rasterizer's mask test (host/texture/sampling.cpp, CLS_REAL = double, one lane).
 * Plain buffers, not OpenCL images: on PoCL a read_imagef per lane took about twice the
 * kernel time of this gather and its weights differ from the reference by 1.6e-5.
 *
 * An OpenCL translation unit includes kernels/shading_model.h first, and for the lane
 * functions at the bottom defines CLS_LANES (lanes per vector) and CLS_UINTV (the
 * matching uint vector type), as kernels/shade_pixels.cl does.
 */
#ifndef CLSHADE_TEXTURE_SAMPLING_H
#define CLSHADE_TEXTURE_SAMPLING_H

#ifndef __OPENCL_VERSION__
#include "kernels/shading_model.h"
using std::floor;
using std::fma;
#endif

/* Flags of a texture binding. */
#define CLS_TEX_PRESENT 1u /* the binding names an image; without it the colour is white */
#define CLS_TEX_CLAMP 2u   /* GL_CLAMP_TO_EDGE; GL_REPEAT without it */
#define CLS_TEX_NEAREST 4u /* GL_NEAREST; GL_LINEAR without it */

/* Flags of a material's texture use (ClsMaterialTextures.mode). */
#define CLS_TEX_REPLACE 1u /* colour = texture colour, unlit; modulate without it */
#define CLS_TEX_ADD 2u     /* base + second; base * second without it */

/* Largest |u| and |v| the sampler takes; larger values are clamped to it. */
#define CLS_TEX_COORD_LIMIT 65536.0f

/* One image as a material samples it: where its texels are in the texel buffer and the
 * sampler state the material asks for. offset counts texels from the buffer's start. */
typedef struct ClsTextureBinding {
    uint offset;
    uint width;
    uint height;
    uint flags; /* CLS_TEX_PRESENT | CLS_TEX_CLAMP | CLS_TEX_NEAREST */
} ClsTextureBinding;

/* The textures of one material, indexed like ClsMaterial. The mask is not here: the
 * rasterizer resolves it, and the kernels shade only what it kept. */
typedef struct ClsMaterialTextures {
    ClsTextureBinding base;   /* base_map */
    ClsTextureBinding second; /* second_map (multitexturing) */
    uint mode;                /* CLS_TEX_REPLACE | CLS_TEX_ADD */
    uint pad[3];
} ClsMaterialTextures;

/* The sampler state of every lane. */
typedef struct {
    CLS_REAL width, height; /* in texels */
    CLS_MASK clamp;         /* GL_CLAMP_TO_EDGE where set, GL_REPEAT elsewhere */
    CLS_MASK nearest;       /* GL_NEAREST where set, GL_LINEAR elsewhere */
} ClsSampler;

/* The texels a sample reads: columns x0, x1 and rows y0, y1 (whole numbers within the
 * image), and the weights of x1 and y1. GL_NEAREST has x1 = x0, y1 = y0, weights 0. */
typedef struct {
    CLS_REAL x0, x1, y0, y1;
    CLS_REAL fx, fy;
} ClsTexelQuad;

/* One axis of cls_texel_quad: coordinate s in [0, 1] per image side, `size` texels. */
CLS_INLINE void cls_texel_axis(CLS_REAL s, CLS_REAL size, CLS_MASK clamp, CLS_MASK nearest,
                               CLS_REAL* i0, CLS_REAL* i1, CLS_REAL* weight)
{
    const CLS_REAL zero = CLS_BROADCAST(0), one = CLS_BROADCAST(1);
    s = cls_select(zero, s, cls_isfinite(s));
    s = fmin(fmax(s, CLS_BROADCAST(-CLS_TEX_COORD_LIMIT)), CLS_BROADCAST(CLS_TEX_COORD_LIMIT));
    /* x + e = s * size exactly: e is the rounding error of the product. */
    CLS_REAL x = s * size;
    CLS_REAL e = fma(s, size, -x);
    /* GL_LINEAR: texel centres at half-integers; GL_NEAREST: the texel containing x. */
    CLS_REAL t = x - cls_select(CLS_BROADCAST(0.5), zero, nearest);
    CLS_REAL i = floor(t);
    CLS_REAL f = (t - i) + e;
    /* Adding e may carry f out of [0, 1): move i with it (f keeps its sign exactly). */
    CLS_MASK below = f < zero;
    CLS_MASK above = f >= one;
    i = i - cls_select(zero, one, below) + cls_select(zero, one, above);
    f = f + cls_select(zero, one, below) - cls_select(zero, one, above);
    f = fmin(fmax(f, zero), one);

    const CLS_REAL last = size - one;
    /* GL_REPEAT: i modulo size; the division may round, so fix up one period either way. */
    CLS_REAL r0 = i - size * floor(i / size);
    r0 = r0 - cls_select(zero, size, r0 >= size) + cls_select(zero, size, r0 < zero);
    CLS_REAL r1 = r0 + one;
    r1 = cls_select(r1, zero, r1 >= size);
    /* GL_CLAMP_TO_EDGE. */
    CLS_REAL c0 = fmin(fmax(i, zero), last);
    CLS_REAL c1 = fmin(fmax(i + one, zero), last);

    CLS_REAL a = cls_select(r0, c0, clamp);
    CLS_REAL b = cls_select(r1, c1, clamp);
    b = cls_select(b, a, nearest);
    /* Never outside the image, whatever the input (no-ops for coordinates in range). */
    *i0 = fmin(fmax(a, zero), last);
    *i1 = fmin(fmax(b, zero), last);
    *weight = cls_select(f, zero, nearest);
}

CLS_INLINE ClsTexelQuad cls_texel_quad(CLS_REAL u, CLS_REAL v, const ClsSampler* s)
{
    ClsTexelQuad q;
    cls_texel_axis(u, s->width, s->clamp, s->nearest, &q.x0, &q.x1, &q.fx);
    cls_texel_axis(v, s->height, s->clamp, s->nearest, &q.y0, &q.y1, &q.fy);
    return q;
}

CLS_INLINE CLS_REAL cls_lerp(CLS_REAL a, CLS_REAL b, CLS_REAL t) { return a + t * (b - a); }

/* Bilinear blend of texels (x0,y0), (x1,y0), (x0,y1), (x1,y1); exact where they agree. */
CLS_INLINE ClsColour cls_bilinear(ClsColour t00, ClsColour t10, ClsColour t01, ClsColour t11,
                                  CLS_REAL fx, CLS_REAL fy)
{
    ClsColour c;
    c.r = cls_lerp(cls_lerp(t00.r, t10.r, fx), cls_lerp(t01.r, t11.r, fx), fy);
    c.g = cls_lerp(cls_lerp(t00.g, t10.g, fx), cls_lerp(t01.g, t11.g, fx), fy);
    c.b = cls_lerp(cls_lerp(t00.b, t10.b, fx), cls_lerp(t01.b, t11.b, fx), fy);
    c.a = cls_lerp(cls_lerp(t00.a, t10.a, fx), cls_lerp(t01.a, t11.a, fx), fy);
    return c;
}

/* Multitexturing: base * second, or base + second where `add` (all four channels, not
 * clamped, as GLSL's t1 * t2 and t1 + t2). */
CLS_INLINE ClsColour cls_combine_textures(ClsColour a, ClsColour b, CLS_MASK add)
{
    ClsColour c;
    c.r = cls_select(a.r * b.r, a.r + b.r, add);
    c.g = cls_select(a.g * b.g, a.g + b.g, add);
    c.b = cls_select(a.b * b.b, a.b + b.b, add);
    c.a = cls_select(a.a * b.a, a.a + b.a, add);
    return c;
}

/* Texel storage. Packed RGBA8 (one uint per texel, R in the lowest byte) when every image
 * of the scene is 8-bit, as an OpenGL RGBA8 texture stores it: the blend then runs on the
 * byte values and divides by 255 once. Otherwise four floats per texel. */
#define CLS_TEX_BYTE_SCALE 255

#ifndef __OPENCL_VERSION__
/* ---- One lane (C++, double): the host reference and the rasterizer's mask test. ---- */

/* The texel buffer: exactly one of the two is set. */
typedef struct {
    const float* rgba32f;  /* 4 floats per texel */
    const uint32_t* rgba8; /* 1 packed uint per texel */
} ClsTexelStore;

inline ClsColour cls_texel(const ClsTexelStore* t, const ClsTextureBinding* b, double x, double y)
{
    const size_t i = static_cast<size_t>(b->offset) + static_cast<size_t>(y) * b->width +
                     static_cast<size_t>(x);
    if (t->rgba8) {
        const uint32_t p = t->rgba8[i];
        ClsColour c = {double(p & 0xFFu), double((p >> 8) & 0xFFu), double((p >> 16) & 0xFFu),
                       double(p >> 24)};
        return c;
    }
    const float* f = t->rgba32f + 4 * i;
    ClsColour c = {f[0], f[1], f[2], f[3]};
    return c;
}

/* texture2D(image, (u, v)) for one binding; white without CLS_TEX_PRESENT. */
inline ClsColour cls_sample_texture(const ClsTexelStore* t, const ClsTextureBinding* b, double u,
                                    double v)
{
    if ((b->flags & CLS_TEX_PRESENT) == 0) {
        ClsColour white = {1, 1, 1, 1};
        return white;
    }
    ClsSampler s = {static_cast<double>(b->width), static_cast<double>(b->height),
                    (b->flags & CLS_TEX_CLAMP) != 0, (b->flags & CLS_TEX_NEAREST) != 0};
    ClsTexelQuad q = cls_texel_quad(u, v, &s);
    ClsColour c = cls_bilinear(cls_texel(t, b, q.x0, q.y0), cls_texel(t, b, q.x1, q.y0),
                               cls_texel(t, b, q.x0, q.y1), cls_texel(t, b, q.x1, q.y1), q.fx, q.fy);
    if (t->rgba8) {
        c.r /= CLS_TEX_BYTE_SCALE, c.g /= CLS_TEX_BYTE_SCALE;
        c.b /= CLS_TEX_BYTE_SCALE, c.a /= CLS_TEX_BYTE_SCALE;
    }
    return c;
}

/* The texture colour of a material at (u, v): base combined with second. */
inline ClsColour cls_material_texture(const ClsTexelStore* t, const ClsMaterialTextures* m,
                                      double u, double v)
{
    ClsColour c = cls_sample_texture(t, &m->base, u, v);
    if (m->second.flags & CLS_TEX_PRESENT)
        c = cls_combine_textures(c, cls_sample_texture(t, &m->second, u, v),
                                 (m->mode & CLS_TEX_ADD) != 0);
    return c;
}

#else
/* ---- CLS_LANES lanes (OpenCL): the shading kernels. ----
 *
 * The coordinates, the texel indices and the blend are vector code; only the texel
 * fetch is a gather, lane by lane. When every lane has the same material (one material
 * in the scene, or a chunk inside one object) the sampler state is broadcast from that
 * material; otherwise it is gathered lane by lane too. */

#ifdef CLS_TEX_RGBA8
#define CLS_TEXEL_T uint
#else
#define CLS_TEXEL_T float
#endif

#define CLS_LANE(vector, lane) (((CLS_SCALAR*)&(vector))[lane])
#define CLS_LANE_U(vector, lane) (((uint*)&(vector))[lane])
/* Vectors from private arrays of CLS_LANES values (vloadn: no alignment needed), and the
 * conversions between the lane types. */
#if CLS_LANES == 16
#define CLS_LANE_VECTOR(array) vload16(0, (array))
#define CLS_TEX_UINT(x) convert_uint16(x)
#define CLS_TEX_REAL(x) convert_float16(x)
#else
#define CLS_LANE_VECTOR(array) vload8(0, (array))
#define CLS_TEX_UINT(x) convert_uint8(x)
#define CLS_TEX_REAL(x) convert_double8(x)
#endif

/* The four texels of a sample, gathered by texel index. */
CLS_INLINE void cls_gather_texels(__global const CLS_TEXEL_T* texels, const CLS_UINTV* index,
                                  ClsColour* texel)
{
#ifdef CLS_TEX_RGBA8
    for (int n = 0; n < 4; ++n) {
        uint packed[CLS_LANES];
        for (int k = 0; k < CLS_LANES; ++k)
            packed[k] = texels[CLS_LANE_U(index[n], k)];
        CLS_UINTV p = CLS_LANE_VECTOR(packed);
        texel[n].r = CLS_TEX_REAL(p & 0xFFu);
        texel[n].g = CLS_TEX_REAL((p >> 8) & 0xFFu);
        texel[n].b = CLS_TEX_REAL((p >> 16) & 0xFFu);
        texel[n].a = CLS_TEX_REAL(p >> 24);
    }
#else
    for (int n = 0; n < 4; ++n) {
        CLS_SCALAR t[4][CLS_LANES]; /* [channel][lane] */
        for (int k = 0; k < CLS_LANES; ++k) {
            float4 f = vload4(CLS_LANE_U(index[n], k), texels);
            t[0][k] = f.x, t[1][k] = f.y, t[2][k] = f.z, t[3][k] = f.w;
        }
        texel[n].r = CLS_LANE_VECTOR(t[0]);
        texel[n].g = CLS_LANE_VECTOR(t[1]);
        texel[n].b = CLS_LANE_VECTOR(t[2]);
        texel[n].a = CLS_LANE_VECTOR(t[3]);
    }
#endif
}

/* texture2D for every lane: lane k samples the image of `width` texels a row that starts
 * at texel `offset` of lane k, with the sampler state of lane k. */
CLS_INLINE ClsColour cls_sample_lanes(__global const CLS_TEXEL_T* texels, const ClsSampler* s,
                                      CLS_UINTV offset, CLS_REAL u, CLS_REAL v)
{
    ClsTexelQuad q = cls_texel_quad(u, v, s);
    const CLS_UINTV width = CLS_TEX_UINT(s->width);
    const CLS_UINTV row0 = offset + CLS_TEX_UINT(q.y0) * width;
    const CLS_UINTV row1 = offset + CLS_TEX_UINT(q.y1) * width;
    const CLS_UINTV x0 = CLS_TEX_UINT(q.x0), x1 = CLS_TEX_UINT(q.x1);
    const CLS_UINTV index[4] = {row0 + x0, row0 + x1, row1 + x0, row1 + x1};
    ClsColour texel[4];
    cls_gather_texels(texels, index, texel);
    ClsColour c = cls_bilinear(texel[0], texel[1], texel[2], texel[3], q.fx, q.fy);
#ifdef CLS_TEX_RGBA8
    c.r /= (CLS_SCALAR)CLS_TEX_BYTE_SCALE, c.g /= (CLS_SCALAR)CLS_TEX_BYTE_SCALE;
    c.b /= (CLS_SCALAR)CLS_TEX_BYTE_SCALE, c.a /= (CLS_SCALAR)CLS_TEX_BYTE_SCALE;
#endif
    return c;
}

/* One binding for every lane. */
CLS_INLINE ClsColour cls_sample_uniform(__global const CLS_TEXEL_T* texels, ClsTextureBinding b,
                                        CLS_REAL u, CLS_REAL v)
{
    if ((b.flags & CLS_TEX_PRESENT) == 0) {
        /* Assigned, not a constant initialiser: Clang would make that a program-scope
         * constant, which Oclgrind 21.10 crashes on with --uninitialized. */
        ClsColour white;
        white.r = white.g = white.b = white.a = (CLS_REAL)(1);
        return white;
    }
    ClsSampler s;
    s.width = (CLS_REAL)((CLS_SCALAR)b.width);
    s.height = (CLS_REAL)((CLS_SCALAR)b.height);
    s.clamp = (CLS_MASK)((b.flags & CLS_TEX_CLAMP) ? -1 : 0);
    s.nearest = (CLS_MASK)((b.flags & CLS_TEX_NEAREST) ? -1 : 0);
    return cls_sample_lanes(texels, &s, (CLS_UINTV)(b.offset), u, v);
}

/* bindings[k] for lane k. */
CLS_INLINE ClsColour cls_sample_mixed(__global const CLS_TEXEL_T* texels,
                                      const ClsTextureBinding* bindings, CLS_REAL u, CLS_REAL v)
{
    uint offset[CLS_LANES], width[CLS_LANES], height[CLS_LANES], flags[CLS_LANES];
    for (int k = 0; k < CLS_LANES; ++k) {
        /* An absent binding reads texel 0 of a 1x1 image (its colour becomes white). */
        offset[k] = bindings[k].offset;
        width[k] = max(bindings[k].width, 1u);
        height[k] = max(bindings[k].height, 1u);
        flags[k] = bindings[k].flags;
    }
    const CLS_UINTV f = CLS_LANE_VECTOR(flags);
    const CLS_REAL zero = (CLS_REAL)(0), one = (CLS_REAL)(1);
    ClsSampler s;
    s.width = CLS_TEX_REAL(CLS_LANE_VECTOR(width));
    s.height = CLS_TEX_REAL(CLS_LANE_VECTOR(height));
    s.clamp = CLS_TEX_REAL(f & CLS_TEX_CLAMP) > zero;
    s.nearest = CLS_TEX_REAL(f & CLS_TEX_NEAREST) > zero;
    ClsColour c = cls_sample_lanes(texels, &s, CLS_LANE_VECTOR(offset), u, v);
    CLS_MASK present = CLS_TEX_REAL(f & CLS_TEX_PRESENT) > zero;
    c.r = select(one, c.r, present);
    c.g = select(one, c.g, present);
    c.b = select(one, c.b, present);
    c.a = select(one, c.a, present);
    return c;
}

/* The texture colour of every lane's material (ids: material per lane, each below the
 * material count): base combined with second (the second only with CLS_TEX_SECOND).
 * *replace receives the lanes whose material is in replace mode. Callable from any
 * kernel that includes this header (the per-vertex path multiplies its interpolated
 * colour by it). */
CLS_INLINE ClsColour cls_texture_lanes(__global const CLS_TEXEL_T* texels,
                                       __global const ClsMaterialTextures* materials,
                                       CLS_UINTV ids, CLS_REAL u, CLS_REAL v, CLS_MASK* replace)
{
    const uint first = CLS_LANE_U(ids, 0);
    if (all(ids == (CLS_UINTV)(first))) {
        const ClsMaterialTextures m = materials[first];
        *replace = (CLS_MASK)((m.mode & CLS_TEX_REPLACE) ? -1 : 0);
        ClsColour c = cls_sample_uniform(texels, m.base, u, v);
#ifdef CLS_TEX_SECOND
        if (m.second.flags & CLS_TEX_PRESENT)
            c = cls_combine_textures(c, cls_sample_uniform(texels, m.second, u, v),
                                     (CLS_MASK)((m.mode & CLS_TEX_ADD) ? -1 : 0));
#endif
        return c;
    }
    ClsTextureBinding base[CLS_LANES];
    uint mode[CLS_LANES];
#ifdef CLS_TEX_SECOND
    ClsTextureBinding second[CLS_LANES];
#endif
    for (int k = 0; k < CLS_LANES; ++k) {
        __global const ClsMaterialTextures* m = &materials[CLS_LANE_U(ids, k)];
        base[k] = m->base;
        mode[k] = m->mode;
#ifdef CLS_TEX_SECOND
        second[k] = m->second;
#endif
    }
    const CLS_UINTV modes = CLS_LANE_VECTOR(mode);
    const CLS_REAL zero = (CLS_REAL)(0);
    *replace = CLS_TEX_REAL(modes & CLS_TEX_REPLACE) > zero;
    ClsColour c = cls_sample_mixed(texels, base, u, v);
#ifdef CLS_TEX_SECOND
    /* A lane without a second_map multiplies by white: unchanged. */
    c = cls_combine_textures(c, cls_sample_mixed(texels, second, u, v),
                             CLS_TEX_REAL(modes & CLS_TEX_ADD) > zero);
#endif
    return c;
}

#undef CLS_LANE
#undef CLS_LANE_U
#undef CLS_LANE_VECTOR
#endif /* __OPENCL_VERSION__ */

#endif /* CLSHADE_TEXTURE_SAMPLING_H */
