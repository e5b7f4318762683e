/* Per-vertex (Gouraud) lighting, and the per-pixel interpolation of its colours.
 *
 * shade_vertices evaluates the same model as shade_pixels (kernels/shading_model.h) at
 * every vertex of every object: the object-space position and normal are carried into
 * the shading space by the object's matrices (the model-view matrix and its normal
 * matrix transpose(inverse(mat3(modelView))), as GLSL's gl_NormalMatrix; the model matrix
 * and its normal matrix in world shading space), then lit by every light.
 *
 * The colour it writes is the *lit part* Ka*sum(La) + sum(att*(diffuse + specular)),
 * without the emissive Ke: Ke is constant over a triangle (one material per triangle),
 * so the interpolation adds it per pixel, and in texture modulate mode the interpolated
 * lit part is what gets multiplied by the texture (colour = Ke + lit * tex), as the
 * classic per-vertex GLSL shader does with its varying.
 *
 * Shape, as shade_pixels: one work-item lights a chunk of CLS_CHUNK consecutive vertices
 * of one object with explicit vector lanes read from structure-of-arrays planes; PoCL does
 * not vectorise the one-vertex-per-work-item form. The host lists the chunks (each inside
 * one object, so a chunk has one matrix and one material), pads the input planes so that
 * the last chunk's loads stay inside them, and the global size to the local size.
 *
 * interpolate_colours is the per-pixel half: each covered pixel blends its triangle's
 * three vertex colours with the G-buffer's perspective-correct barycentrics (the host
 * does the same on its own; host/shade/vertex_shader.cpp says which one runs and why).
 *
 * Build options: those of host/model/kernel_variant.cpp variant_options (CLS_DOUBLE, CLS_FAST,
 * CLS_POWER_NAIVE, CLS_NO_SPECULAR, CLS_NO_ATTENUATION, CLS_NO_RANGE; the others do not
 * concern this file), and CLS_OUTPUT_FLOAT for interpolate_colours.
 */
#include "diagnostics.h"
#ifdef CLS_DOUBLE
#pragma OPENCL EXTENSION cl_khr_fp64 : enable
#define CLS_REAL double8
#define CLS_MASK long8
#define CLS_SCALAR double
#define CLS_LANES 8
#define CLS_LOAD(p, i) convert_double8(vload8(0, (p) + (i)))
#define CLS_STORE_FLOAT(v, p) vstore8(convert_float8(v), 0, (p))
#define CLS_TO_FLOATV(v) convert_float8(v)
#define CLS_FLOATV float8
#else
#define CLS_REAL float16
#define CLS_MASK int16
#define CLS_SCALAR float
#define CLS_LANES 16
#define CLS_LOAD(p, i) vload16(0, (p) + (i))
#define CLS_STORE_FLOAT(v, p) vstore16((v), 0, (p))
#define CLS_TO_FLOATV(v) (v)
#define CLS_FLOATV float16
#endif

#include "shading_model.h"

#define CLS_CHUNK CLS_CHUNK_PIXELS
/* ClsVertexObject: kernels/layout.h */

__kernel void shade_vertices(__global const ClsFrame* frame, __global const ClsMaterial* materials,
                             __global const ClsLight* lights,
                             __global const ClsVertexObject* objects,
                             __global const uint* chunk_first, __global const uint* chunk_object,
                             uint chunk_count, __global const float* px, __global const float* py,
                             __global const float* pz, __global const float* nx,
                             __global const float* ny, __global const float* nz,
                             __global float* out_r, __global float* out_g, __global float* out_b,
                             __global float* out_a)
{
    uint chunk = get_global_id(0);
    if (chunk >= chunk_count)
        return; /* padding work-item: PoCL has no non-uniform work-groups */
    uint start = chunk_first[chunk];
    __global const ClsVertexObject* o = &objects[chunk_object[chunk]];
    const uint end = o->first_vertex + o->vertex_count;
    __global const float* t = o->to_space;
    __global const float* q = o->normal_matrix;

    /* The object's material, the same in every lane. */
    __global const ClsMaterial* mat = &materials[o->material];
    ClsSurfaceMaterial m;
    m.ke.r = m.ke.g = m.ke.b = m.ke.a = (CLS_REAL)(0); /* added per pixel */
    m.ka.r = (CLS_REAL)(mat->ka[0]); m.ka.g = (CLS_REAL)(mat->ka[1]);
    m.ka.b = (CLS_REAL)(mat->ka[2]); m.ka.a = (CLS_REAL)(mat->ka[3]);
    m.kd.r = (CLS_REAL)(mat->kd[0]); m.kd.g = (CLS_REAL)(mat->kd[1]);
    m.kd.b = (CLS_REAL)(mat->kd[2]); m.kd.a = (CLS_REAL)(mat->kd[3]);
    m.ks.r = (CLS_REAL)(mat->ks[0]); m.ks.g = (CLS_REAL)(mat->ks[1]);
    m.ks.b = (CLS_REAL)(mat->ks[2]); m.ks.a = (CLS_REAL)(mat->ks[3]);
    m.shininess = (CLS_REAL)(mat->shininess);

    for (uint part = 0; part < CLS_CHUNK; part += CLS_LANES) {
        uint base = start + part;
        if (base >= end)
            break;
        ClsVec3 a = {CLS_LOAD(px, base), CLS_LOAD(py, base), CLS_LOAD(pz, base)};
        ClsVec3 b = {CLS_LOAD(nx, base), CLS_LOAD(ny, base), CLS_LOAD(nz, base)};
        ClsVec3 p = {(CLS_SCALAR)t[0] * a.x + (CLS_SCALAR)t[1] * a.y + (CLS_SCALAR)t[2] * a.z +
                         (CLS_SCALAR)t[3],
                     (CLS_SCALAR)t[4] * a.x + (CLS_SCALAR)t[5] * a.y + (CLS_SCALAR)t[6] * a.z +
                         (CLS_SCALAR)t[7],
                     (CLS_SCALAR)t[8] * a.x + (CLS_SCALAR)t[9] * a.y + (CLS_SCALAR)t[10] * a.z +
                         (CLS_SCALAR)t[11]};
        ClsVec3 n = {(CLS_SCALAR)q[0] * b.x + (CLS_SCALAR)q[1] * b.y + (CLS_SCALAR)q[2] * b.z,
                     (CLS_SCALAR)q[4] * b.x + (CLS_SCALAR)q[5] * b.y + (CLS_SCALAR)q[6] * b.z,
                     (CLS_SCALAR)q[8] * b.x + (CLS_SCALAR)q[9] * b.y + (CLS_SCALAR)q[10] * b.z};

        ClsSurface s = cls_surface(p, n, frame->eye);
        ClsColour lit = {(CLS_REAL)(0), (CLS_REAL)(0), (CLS_REAL)(0), (CLS_REAL)(0)};
        for (uint i = 0; i < frame->light_count; ++i)
            cls_add_light(&lit, &s, &m, &lights[i]);
        ClsColour one = {(CLS_REAL)(1), (CLS_REAL)(1), (CLS_REAL)(1), (CLS_REAL)(1)};
        ClsColour c = cls_combine(&m, frame->ambient_sum, lit, one); /* Ke = 0 here */

        uint valid = min(end - base, (uint)CLS_LANES);
        if (valid == CLS_LANES) {
            CLS_STORE_FLOAT(c.r, out_r + base);
            CLS_STORE_FLOAT(c.g, out_g + base);
            CLS_STORE_FLOAT(c.b, out_b + base);
            CLS_STORE_FLOAT(c.a, out_a + base);
        } else {
            /* The object's last, partial chunk: the lanes past its end belong to the next
             * object's first chunk, which another work-item writes. */
            CLS_FLOATV r = CLS_TO_FLOATV(c.r), g = CLS_TO_FLOATV(c.g), bl = CLS_TO_FLOATV(c.b),
                       al = CLS_TO_FLOATV(c.a);
            for (uint lane = 0; lane < valid; ++lane) {
                out_r[base + lane] = ((float*)&r)[lane];
                out_g[base + lane] = ((float*)&g)[lane];
                out_b[base + lane] = ((float*)&bl)[lane];
                out_a[base + lane] = ((float*)&al)[lane];
            }
        }
    }
}

/* One work-item per covered pixel of the chunks the host lists (PoCL vectorises this
 * simple gather-and-blend form across work-items). colour = Ke + interpolated lit part,
 * written as packed RGBA8 (round(clamp(c, 0, 1) * 255)) or four float planes. */
__kernel void interpolate_colours(__global const uint* triangle, __global const float* b1,
                                  __global const float* b2, __global const uint* material,
                                  __global const uint* indices, __global const float* vr,
                                  __global const float* vg, __global const float* vb,
                                  __global const float* va, __global const ClsMaterial* materials,
                                  __global const uint* chunks, uint pixel_count,
#ifdef CLS_OUTPUT_FLOAT
                                  __global float* out_r, __global float* out_g,
                                  __global float* out_b, __global float* out_a
#else
                                  __global uint* out_rgba8
#endif
)
{
    uint gid = get_global_id(0);
    if (gid >= pixel_count)
        return;
    uint i = chunks[gid / CLS_CHUNK] + gid % CLS_CHUNK;
    uint tri = triangle[i];
    if (tri == CLS_NO_MATERIAL)
        return; /* the host filled uncovered pixels with the background */
    float w1 = b1[i], w2 = b2[i], w0 = 1.0f - w1 - w2;
    uint i0 = indices[3 * tri], i1 = indices[3 * tri + 1], i2 = indices[3 * tri + 2];
    __global const float* ke = materials[material[i]].ke;
    float r = ke[0] + (w0 * vr[i0] + w1 * vr[i1] + w2 * vr[i2]);
    float g = ke[1] + (w0 * vg[i0] + w1 * vg[i1] + w2 * vg[i2]);
    float b = ke[2] + (w0 * vb[i0] + w1 * vb[i1] + w2 * vb[i2]);
    float a = ke[3] + (w0 * va[i0] + w1 * va[i1] + w2 * va[i2]);
#ifdef CLS_OUTPUT_FLOAT
    out_r[i] = r;
    out_g[i] = g;
    out_b[i] = b;
    out_a[i] = a;
#else
#define CLS_TO_BYTE(x) convert_uint_sat_rte(clamp((x), 0.0f, 1.0f) * 255.0f)
    out_rgba8[i] = CLS_TO_BYTE(r) | (CLS_TO_BYTE(g) << 8) | (CLS_TO_BYTE(b) << 16) |
                   (CLS_TO_BYTE(a) << 24);
#undef CLS_TO_BYTE
#endif
}
