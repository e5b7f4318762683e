/* The lighting model, written once in the common subset of OpenCL C and C++.
 *
 * The OpenCL kernels include this file with CLS_REAL set to a vector type (float16 for
 * the float precision modes, double8 for the device-side double mode), so that one
 * work-item shades a chunk of pixels with explicit SIMD arithmetic. The host includes it
 * with CLS_REAL = double to build the double-precision reference. The model, the
 * degenerate-case rules and the stable specular power are therefore the same code on
 * both sides; only the elementary functions (sqrt, exp, log1p) come from each side's
 * own maths library.
 *
 * Before including, an OpenCL translation unit defines:
 *   CLS_REAL    vector of lanes (float16 or double8)
 *   CLS_MASK    the matching comparison result (int16 or long8)
 *   CLS_SCALAR  the scalar lane type (float or double)
 * and optionally CLS_FAST (cheaper, less accurate formulations), CLS_POWER_NAIVE
 * (pow(max(R.V, 0), n) as textbooks write it, kept for the accuracy benchmark),
 * CLS_NO_SPECULAR, CLS_NO_ATTENUATION, CLS_NO_RANGE (terms the scene does not need).
 *
 * The structs below cross the host/device boundary: plain floats, no vector types, so
 * that their layout is the same in both languages (the host static_asserts the sizes).
 */
#ifndef CLSHADE_SHADING_MODEL_H
#define CLSHADE_SHADING_MODEL_H

#ifdef __OPENCL_VERSION__
#define CLS_INLINE inline __attribute__((always_inline))
#define CLS_GLOBAL __global
#define cls_select(a, b, c) select((a), (b), (c))
#define cls_isfinite(x) isfinite(x)
#define CLS_BROADCAST(x) ((CLS_REAL)(x))
#else
#include <cfloat>
#include <cmath>
#include <cstdint>
#define CLS_INLINE inline
#define CLS_GLOBAL
#define CLS_REAL double
#define CLS_MASK bool
#define CLS_SCALAR double
#define CLS_BROADCAST(x) (static_cast<double>(x))
typedef uint32_t uint;
inline double cls_select(double a, double b, bool c) { return c ? b : a; }
inline bool cls_isfinite(double x) { return std::isfinite(x); }
using std::exp;
using std::fabs;
using std::fmax;
using std::fmin;
using std::log;
using std::log1p;
using std::sqrt;
#endif

/* Sentinel in the G-buffer's material plane: nothing covers this pixel. */
#define CLS_NO_MATERIAL 0xFFFFFFFFu

/* One light as the kernels see it, after the host has resolved the scene file:
 * position in view space (w = 1 point, w = 0 directional with xyz the unit direction
 * towards the light), colours, and attenuation (kc, kl, kq, range). A light without a
 * range has range = +infinity. Ambient is not here: it does not depend on the surface
 * position, so the host sums it over all lights once (ClsFrame.ambient_sum). */
typedef struct ClsLight {
    float position[4];
    float diffuse[4];
    float specular[4];
    float attenuation[4];
} ClsLight;

/* One material: the classic coefficients, RGBA. */
typedef struct ClsMaterial {
    float ke[4];
    float ka[4];
    float kd[4];
    float ks[4];
    float shininess;
    float pad[3];
} ClsMaterial;

/* Values of one frame that every pixel shares. */
typedef struct ClsFrame {
    float ambient_sum[4]; /* sum of every light's ambient colour */
    float background[4];  /* colour of pixels nothing covers (and of invalid pixels) */
    float eye[4];         /* the eye in the shading space: 0 in view space */
    uint width;           /* image width in pixels */
    uint height;          /* image height in pixels */
    uint stride;          /* pixels per row in every plane: width rounded up to the chunk */
    uint tiles_x;         /* light-list tiles per row (tiled light culling) */
    uint light_count;     /* lights in the scene */
    uint material_count;
    uint pad[2];
} ClsFrame;

typedef struct {
    CLS_REAL x, y, z;
} ClsVec3;

typedef struct {
    CLS_REAL r, g, b, a;
} ClsColour;

/* The surface at a pixel (or a vertex), prepared once for all lights. */
typedef struct {
    ClsVec3 p;    /* view-space position */
    ClsVec3 n;    /* unit normal, zero when the normal is degenerate */
    ClsVec3 v;    /* unit vector towards the eye, zero at the eye */
    CLS_MASK ok;  /* n and v are both defined: diffuse and specular may be non-zero */
} ClsSurface;

/* The material at a pixel, one value per lane. */
typedef struct {
    ClsColour ke, ka, kd, ks;
    CLS_REAL shininess;
} ClsSurfaceMaterial;

CLS_INLINE CLS_REAL cls_dot(ClsVec3 a, ClsVec3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }

/* Normalises v without overflow or underflow, for any finite v.
 * The vector is first scaled by its largest component (clamped below at the smallest
 * normal number, so that denormal vectors scale up exactly by a power of two), so the
 * squared length lies in [2^-46, 3] and never over- or underflows. *length receives
 * |v|; *ok is false where v is zero or not finite, and the result there is zero: that is
 * the documented rule for degenerate normals, a light on the surface and a point at the
 * eye (no diffuse, no specular from that direction). */
CLS_INLINE ClsVec3 cls_normalize(ClsVec3 v, CLS_REAL* length, CLS_MASK* ok)
{
#ifdef __OPENCL_VERSION__
    const CLS_SCALAR smallest = (CLS_SCALAR)(sizeof(CLS_SCALAR) == 4 ? FLT_MIN : DBL_MIN);
    const CLS_SCALAR largest = (CLS_SCALAR)(sizeof(CLS_SCALAR) == 4 ? FLT_MAX : DBL_MAX);
#else
    const double smallest = DBL_MIN;
    const double largest = DBL_MAX;
#endif
    CLS_REAL m = fmax(fabs(v.x), fmax(fabs(v.y), fabs(v.z)));
    CLS_MASK good = (m > (CLS_SCALAR)0) & (m <= largest);
    CLS_REAL s = fmax(m, CLS_BROADCAST(smallest));
    CLS_REAL inv_s = (CLS_SCALAR)1 / s;
    ClsVec3 u = {v.x * inv_s, v.y * inv_s, v.z * inv_s};
    CLS_REAL len2 = cls_dot(u, u);
#ifdef CLS_FAST
    CLS_REAL inv_len = rsqrt(len2);
    CLS_REAL len = len2 * inv_len;
#else
    CLS_REAL len = sqrt(len2);
    CLS_REAL inv_len = (CLS_SCALAR)1 / len;
#endif
    CLS_REAL zero = CLS_BROADCAST(0);
    *length = cls_select(zero, s * len, good);
    *ok = good;
    ClsVec3 r = {cls_select(zero, u.x * inv_len, good), cls_select(zero, u.y * inv_len, good),
                 cls_select(zero, u.z * inv_len, good)};
    return r;
}

/* Prepares the surface terms shared by all lights; `eye` is the eye position in the
 * shading space (the origin in view space). Pixels whose inputs are not finite are the
 * caller's business (the host counts them and writes the background). */
CLS_INLINE ClsSurface cls_surface(ClsVec3 p, ClsVec3 n, CLS_GLOBAL const float* eye)
{
    ClsSurface s;
    CLS_REAL len_n, len_v;
    CLS_MASK ok_n, ok_v;
    ClsVec3 to_eye = {(CLS_SCALAR)eye[0] - p.x, (CLS_SCALAR)eye[1] - p.y, (CLS_SCALAR)eye[2] - p.z};
    s.p = p;
    s.n = cls_normalize(n, &len_n, &ok_n);
    s.v = cls_normalize(to_eye, &len_v, &ok_v);
    s.ok = ok_n & ok_v;
    return s;
}

/* max(R.V, 0)^shininess with R = reflect(-L, N), for unit N, L, V.
 *
 * Stable form (default): the deficit delta = 1 - R.V is computed as |R - V|^2 / 2, whose
 * rounding error is proportional to |R - V| instead of being a fixed ulp of 1, and the
 * power as exp(n * log1p(-delta)). The absolute error then grows like sqrt(n) rather
 * than n. R.V <= 0 (delta >= 1) gives 0; shininess 0 gives exactly 1 everywhere (the
 * documented value of 0^0 here), also where R.V <= 0. */
CLS_INLINE CLS_REAL cls_specular_power(ClsVec3 r, ClsVec3 v, CLS_REAL shininess)
{
    CLS_REAL zero = CLS_BROADCAST(0);
    CLS_REAL one = CLS_BROADCAST(1);
#ifdef CLS_POWER_NAIVE
    CLS_REAL rv = fmax(cls_dot(r, v), zero);
    CLS_REAL power = pow(rv, shininess);
#else
    ClsVec3 d = {r.x - v.x, r.y - v.y, r.z - v.z};
    CLS_REAL delta = (CLS_SCALAR)0.5 * cls_dot(d, d);
    CLS_MASK lit = delta < one;
    CLS_REAL safe_delta = fmin(delta, CLS_BROADCAST(0.5));
    /* log1p on [-0.5, 0] where the power matters; below R.V = 0.5 the plain log is exact
     * enough since 1 - delta carries no cancellation there. */
    CLS_REAL log_x = cls_select(log((CLS_SCALAR)1 - fmin(delta, one)), log1p(-safe_delta),
                                delta <= (CLS_SCALAR)0.5);
    CLS_REAL power = cls_select(zero, exp(shininess * log_x), lit);
#endif
    return cls_select(power, one, shininess == (CLS_SCALAR)0);
}

/* Adds one light's attenuated diffuse and specular terms to *lit (the ambient terms are
 * summed by the caller). light points to the light's record. */
CLS_INLINE void cls_add_light(ClsColour* lit, const ClsSurface* s, const ClsSurfaceMaterial* m,
                              CLS_GLOBAL const ClsLight* light)
{
    ClsVec3 l;
    CLS_REAL att = CLS_BROADCAST(1);
    CLS_MASK ok = s->ok;
    if (light->position[3] == 0.0f) {
        /* Directional: the host has already normalised the direction. */
        l.x = CLS_BROADCAST(light->position[0]);
        l.y = CLS_BROADCAST(light->position[1]);
        l.z = CLS_BROADCAST(light->position[2]);
    } else {
        ClsVec3 to_light = {(CLS_SCALAR)light->position[0] - s->p.x,
                            (CLS_SCALAR)light->position[1] - s->p.y,
                            (CLS_SCALAR)light->position[2] - s->p.z};
        CLS_REAL d;
        CLS_MASK ok_l;
        l = cls_normalize(to_light, &d, &ok_l);
        ok = ok & ok_l;
#ifndef CLS_NO_ATTENUATION
        /* Horner form: no overflow of d*d before the sum, no 0 * inf. */
        CLS_SCALAR kc = light->attenuation[0], kl = light->attenuation[1],
                   kq = light->attenuation[2];
        att = (CLS_SCALAR)1 / (kc + d * (kl + kq * d));
#endif
#ifndef CLS_NO_RANGE
        ok = ok & (d <= (CLS_SCALAR)light->attenuation[3]);
#endif
    }
    CLS_REAL zero = CLS_BROADCAST(0);
    CLS_REAL n_dot_l = cls_dot(s->n, l);
    CLS_REAL diffuse = cls_select(zero, att * fmax(n_dot_l, zero), ok);
    lit->r += m->kd.r * ((CLS_SCALAR)light->diffuse[0] * diffuse);
    lit->g += m->kd.g * ((CLS_SCALAR)light->diffuse[1] * diffuse);
    lit->b += m->kd.b * ((CLS_SCALAR)light->diffuse[2] * diffuse);
    lit->a += m->kd.a * ((CLS_SCALAR)light->diffuse[3] * diffuse);
#ifndef CLS_NO_SPECULAR
    CLS_REAL two_nl = n_dot_l + n_dot_l;
    ClsVec3 r = {two_nl * s->n.x - l.x, two_nl * s->n.y - l.y, two_nl * s->n.z - l.z};
    CLS_REAL specular = cls_select(zero, att * cls_specular_power(r, s->v, m->shininess), ok);
    lit->r += m->ks.r * ((CLS_SCALAR)light->specular[0] * specular);
    lit->g += m->ks.g * ((CLS_SCALAR)light->specular[1] * specular);
    lit->b += m->ks.b * ((CLS_SCALAR)light->specular[2] * specular);
    lit->a += m->ks.a * ((CLS_SCALAR)light->specular[3] * specular);
#endif
}

/* colour = Ke + (Ka * sum(La) + lit) * tex, the final combination. tex is the texture
 * colour in modulate mode and 1 without a texture. */
CLS_INLINE ClsColour cls_combine(const ClsSurfaceMaterial* m, CLS_GLOBAL const float* ambient_sum,
                                 ClsColour lit, ClsColour tex)
{
    ClsColour c;
    c.r = m->ke.r + (m->ka.r * (CLS_SCALAR)ambient_sum[0] + lit.r) * tex.r;
    c.g = m->ke.g + (m->ka.g * (CLS_SCALAR)ambient_sum[1] + lit.g) * tex.g;
    c.b = m->ke.b + (m->ka.b * (CLS_SCALAR)ambient_sum[2] + lit.b) * tex.b;
    c.a = m->ke.a + (m->ka.a * (CLS_SCALAR)ambient_sum[3] + lit.a) * tex.a;
    return c;
}

#endif /* CLSHADE_SHADING_MODEL_H */
