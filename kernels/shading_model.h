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
 * and optionally CLS_FAST (cheaper, less accurate formulations), CLS_SATURATE (terms can
 * reach the float range: clamp them, see CLS_SAT), CLS_NO_SPECULAR, CLS_NO_ATTENUATION,
 * CLS_NO_RANGE (terms the scene does not need), and, for the accuracy benchmarks only,
 * CLS_POWER_NAIVE, CLS_NORMALIZE_NAIVE, CLS_ATTENUATION_NAIVE (the textbook formulas the
 * stable ones replace) and CLS_BUILTIN_MATH, CLS_BUILTIN_POW (built-in exp/log/pow).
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

/* The float kernels' reinterpretations between float lanes and int lanes (CLS_MASK is the
 * int vector of the same width), for exact scalings by powers of two and the polynomial
 * maths below. */
#if defined(__OPENCL_VERSION__) && !defined(CLS_DOUBLE)
#define CLS_FLOAT_LANES
#if CLS_LANES == 16
#define CLS_AS_INT(x) as_int16(x)
#define CLS_AS_REAL(x) as_float16(x)
#elif CLS_LANES == 8
#define CLS_AS_INT(x) as_int8(x)
#define CLS_AS_REAL(x) as_float8(x)
#else
#error "the float kernels need CLS_LANES 8 or 16"
#endif
#endif

/* Normalises v without overflow or underflow, for any finite v.
 * Float lanes: v is first scaled exactly, by the power of two 2^-e that brings its largest
 * component into [1, 4) (computed on the exponent bits, so no division and no rounding;
 * denormal vectors scale up as well), so the squared length lies in [1, 48] and neither
 * over- nor underflows. Double lanes (the double kernel, the host reference) need no
 * scaling: their inputs are floats, whose squares cannot leave the double range.
 * *length receives |v|; *ok is false where v is zero or not finite, and the result there
 * is zero: that is the documented rule for degenerate normals, a light on the surface and
 * a point at the eye (no diffuse, no specular from that direction).
 * CLS_NORMALIZE_NAIVE: v * rsqrt(v.v) as textbooks write it (NaN for a zero vector,
 * overflow beyond 1.8e19), kept for the benchmarks. */
CLS_INLINE ClsVec3 cls_normalize(ClsVec3 v, CLS_REAL* length, CLS_MASK* ok)
{
    CLS_REAL zero = CLS_BROADCAST(0);
#ifdef CLS_NORMALIZE_NAIVE
    CLS_REAL len2 = cls_dot(v, v);
    CLS_REAL inv_len = rsqrt(len2);
    *length = sqrt(len2);
    *ok = len2 == len2; /* every lane, NaN aside */
    ClsVec3 naive = {v.x * inv_len, v.y * inv_len, v.z * inv_len};
    return naive;
#else
    CLS_REAL m = fmax(fabs(v.x), fmax(fabs(v.y), fabs(v.z)));
#ifdef CLS_FLOAT_LANES
    CLS_MASK good = (m > 0.0f) & (m <= FLT_MAX);
    /* Biased exponent of max(m, FLT_MIN), at most 253, so that 2^-e and 2^e are normal. */
    CLS_MASK e = min((CLS_AS_INT(fmax(m, FLT_MIN)) >> 23) & 0xff, 253);
    CLS_REAL inv_s = CLS_AS_REAL((254 - e) << 23);
    CLS_REAL s = CLS_AS_REAL(e << 23);
    ClsVec3 u = {v.x * inv_s, v.y * inv_s, v.z * inv_s};
#else
#ifdef __OPENCL_VERSION__
    CLS_MASK good = (m > 0.0) & (m <= DBL_MAX);
#else
    CLS_MASK good = m > 0.0 && m <= DBL_MAX;
#endif
    CLS_REAL s = CLS_BROADCAST(1);
    ClsVec3 u = v;
#endif
    CLS_REAL len2 = cls_dot(u, u);
#ifdef CLS_FAST
    CLS_REAL inv_len = rsqrt(len2);
    CLS_REAL len = len2 * inv_len;
#else
    CLS_REAL len = sqrt(len2);
    CLS_REAL inv_len = (CLS_SCALAR)1 / len;
#endif
    *length = cls_select(zero, s * len, good);
    *ok = good;
    ClsVec3 r = {cls_select(zero, u.x * inv_len, good), cls_select(zero, u.y * inv_len, good),
                 cls_select(zero, u.z * inv_len, good)};
    return r;
#endif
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

/* ---- Elementary functions of the float kernels ---------------------------------------
 * The float kernels compute the specular power with these Cephes-style versions of exp
 * and log (S. L. Moshier's expf and logf), made of +, *, selects and bit operations only
 * (floor, convert_int16 and convert_float16 are avoided: PoCL does not vectorise them),
 * accurate to about 2 ulp on every OpenCL device, where the built-ins may be 3 to 4 ulp.
 * One log serves both forms the stable power needs (log1p near R.V = 1, log below), and
 * denormal arguments and results are handled. On PoCL 3.1 (SLEEF) the built-in float16
 * exp, log and log1p run as fast (measured, README "Accuracy"), the built-in pow 2x
 * slower. The double kernel and the host reference use the built-in (std::) functions.
 * CLS_BUILTIN_MATH or CLS_BUILTIN_POW selects the built-ins in the float kernel too
 * (benchmarks). */
#if defined(__OPENCL_VERSION__) && !defined(CLS_DOUBLE) && !defined(CLS_BUILTIN_MATH) && \
    !defined(CLS_BUILTIN_POW)
#define CLS_POLY_MATH
#endif

#ifdef CLS_POLY_MATH
/* ln(x), where x > 0 is finite (denormals included), or, where near1 is set, ln(1 + t)
 * with t in [-0.29, 0.41] given exactly (then x is ignored): the form log1p needs, whose
 * relative accuracy holds as t -> 0. Cephes logf: x = m 2^e with m in [sqrt(1/2),
 * sqrt(2)), ln(x) = f - f^2/2 + f^3 P(f) + e ln 2 with f = m - 1 (exact). */
CLS_INLINE CLS_REAL cls_log_poly(CLS_REAL x, CLS_REAL t, CLS_MASK near1)
{
    CLS_MASK tiny = x < FLT_MIN; /* denormal: scale by 2^24 first */
    x = select(x, x * 16777216.0f, tiny);
    CLS_MASK bits = CLS_AS_INT(x);
    CLS_MASK e = ((bits >> 23) & 0xff) - 126 - (tiny & 24); /* x = m 2^e, m in [1/2, 1) */
    CLS_REAL m = CLS_AS_REAL((bits & 0x007fffff) | 0x3f000000);
    CLS_MASK low = m < 0.707106781186547524f;
    CLS_REAL f = select(m - 1.0f, m + m - 1.0f, low);
    e = e + low; /* a true comparison is -1 */
    f = select(f, t, near1);
    /* e as a float without convert_float16 (which PoCL does not vectorise): the bits of
     * 1.5 * 2^23 + e, minus 1.5 * 2^23, exact for |e| < 2^22. */
    CLS_REAL ef = select(CLS_AS_REAL(e + 0x4B400000) - 12582912.0f, (CLS_REAL)0.0f, near1);
    CLS_REAL z = f * f;
    CLS_REAL y = 7.0376836292e-2f;
    y = y * f - 1.1514610310e-1f;
    y = y * f + 1.1676998740e-1f;
    y = y * f - 1.2420140846e-1f;
    y = y * f + 1.4249322787e-1f;
    y = y * f - 1.6668057665e-1f;
    y = y * f + 2.0000714765e-1f;
    y = y * f - 2.4999993993e-1f;
    y = y * f + 3.3333331174e-1f;
    y = y * f * z;
    y = y + ef * -2.12194440e-4f; /* ln 2 = 0.693359375 - 2.12194440e-4, the first part exact */
    y = y - 0.5f * z;
    return (f + y) + ef * 0.693359375f;
}

/* e^y for y <= 88.7 (y below -104 gives 0), denormal results included. Cephes expf:
 * y = k ln 2 + r with |r| <= ln(2)/2 (ln 2 in two parts, so k ln 2 is exact), e^r by a
 * degree-7 polynomial, and 2^k applied in two steps so that neither step overflows. */
CLS_INLINE CLS_REAL cls_exp_poly(CLS_REAL y)
{
    y = fmin(fmax(y, -104.0f), 88.7f);
    /* k = round(y / ln 2) by adding and subtracting 1.5 * 2^23 (floor and convert_int16
     * are not vectorised by PoCL); its bits minus those of 1.5 * 2^23 give k as an int. */
    CLS_REAL shifted = y * 1.44269504088896341f + 12582912.0f;
    CLS_REAL k = shifted - 12582912.0f;
    CLS_REAL r = y - k * 0.693359375f;
    r = r + k * 2.12194440e-4f;
    CLS_REAL z = r * r;
    CLS_REAL p = 1.9875691500e-4f;
    p = p * r + 1.3981999507e-3f;
    p = p * r + 8.3334519073e-3f;
    p = p * r + 4.1665795894e-2f;
    p = p * r + 1.6666665459e-1f;
    p = p * r + 5.0000001201e-1f;
    p = p * z + r + 1.0f;
    CLS_MASK ki = CLS_AS_INT(shifted) - 0x4B400000; /* -150 .. 128 */
    CLS_MASK k1 = ki >> 1, k2 = ki - k1;
    return p * CLS_AS_REAL((k1 + 127) << 23) * CLS_AS_REAL((k2 + 127) << 23);
}
#endif

/* max(R.V, 0)^shininess with R = reflect(-L, N), for unit N, L, V.
 *
 * Stable form (default): the deficit delta = 1 - R.V is computed as |R - V|^2 / 2, whose
 * rounding error is proportional to |R - V| instead of being a fixed ulp of 1, and the
 * power as exp(n * log1p(-delta)). The error of the power then grows like sqrt(n) rather
 * than n: at shininess 1e4 the naive pow(R.V, n) is wrong by 1.5e-3, this by 2e-6 (README,
 * "Accuracy"). Where R.V < 0.71 (delta > 0.29) the plain ln(1 - delta) is used, whose
 * argument carries no cancellation there. R.V <= 0 (delta >= 1) gives 0; shininess 0 gives
 * exactly 1 everywhere (the documented value of 0^0 here), also where R.V <= 0.
 * CLS_POWER_NAIVE: the textbook pow(max(R.V, 0), n) (as exp(n ln x) with the same
 * elementary functions, so that only the formulation differs; CLS_BUILTIN_POW: with the
 * built-in pow), for the benchmarks. */
CLS_INLINE CLS_REAL cls_specular_power(ClsVec3 r, ClsVec3 v, CLS_REAL shininess)
{
    CLS_REAL zero = CLS_BROADCAST(0);
    CLS_REAL one = CLS_BROADCAST(1);
#ifdef CLS_POWER_NAIVE
    CLS_REAL rv = cls_dot(r, v);
    CLS_MASK lit = rv > (CLS_SCALAR)0;
#if defined(CLS_POLY_MATH)
    CLS_REAL power = cls_exp_poly(shininess * cls_log_poly(fmax(rv, FLT_MIN), zero, (CLS_MASK)0));
#elif defined(CLS_BUILTIN_POW)
    /* PoCL's pow, for the benchmarks (float lanes only: PoCL 3.1's pow on double8 returns
     * Inf in a lane when another lane is 0, e.g. pow(0.0118, 8)). */
    CLS_REAL power = pow(fmax(rv, zero), shininess);
#else
    CLS_REAL power = exp(shininess * log(rv)); /* where rv > 0: the others are masked */
#endif
#else
    ClsVec3 d = {r.x - v.x, r.y - v.y, r.z - v.z};
    CLS_REAL delta = (CLS_SCALAR)0.5 * cls_dot(d, d);
    CLS_MASK lit = delta < one;
    CLS_REAL x = (CLS_SCALAR)1 - fmin(delta, one); /* exact where delta > 0.29 */
#ifdef CLS_POLY_MATH
    CLS_REAL log_x = cls_log_poly(fmax(x, FLT_MIN), -delta, delta <= 0.29f);
    CLS_REAL power = cls_exp_poly(shininess * log_x);
#else
    CLS_REAL log_x = cls_select(log(x), log1p(-fmin(delta, CLS_BROADCAST(0.5))), delta <= (CLS_SCALAR)0.5);
    CLS_REAL power = exp(shininess * log_x);
#endif
#endif
    power = cls_select(zero, power, lit);
    return cls_select(power, one, shininess == (CLS_SCALAR)0);
}

/* Saturation at the float range (README, "Accuracy"): a colour whose exact value lies
 * beyond the largest float comes out as +-FLT_MAX, never as Inf or NaN (an Inf times a
 * zero coefficient would be NaN). Each product and sum that can leave the range is
 * clamped by CLS_SAT. The host builds the kernels with CLS_SATURATE only where the scene's
 * coefficients let a term reach the float range (host/shading.cpp variant_options);
 * elsewhere nothing can overflow and CLS_SAT is the identity. The host reference always
 * saturates, at the same FLT_MAX, so that it stays the kernels' model. */
CLS_INLINE CLS_REAL cls_clamp_float(CLS_REAL x)
{
    /* Compares and selects rather than fmin/fmax, which would turn a NaN into a number: a
     * NaN can only come from a non-finite input (those pixels are the background) or from
     * a bug, and a bug must stay visible. */
    x = cls_select(x, CLS_BROADCAST(FLT_MAX), x > (CLS_SCALAR)FLT_MAX);
    return cls_select(x, CLS_BROADCAST(-FLT_MAX), x < (CLS_SCALAR)-FLT_MAX);
}
#define CLS_CLAMP_FLOAT(x) cls_clamp_float(x)
#if defined(CLS_SATURATE) || !defined(__OPENCL_VERSION__)
#define CLS_SAT(x) cls_clamp_float(x)
#else
#define CLS_SAT(x) (x)
#endif

/* *sum += k * (c * term), saturated: a colour coefficient k times a light colour c times
 * the attenuated diffuse or specular factor. */
#define CLS_ACCUMULATE(sum, k, c, term) \
    ((sum) = CLS_SAT((sum) + CLS_SAT((k) * CLS_SAT((CLS_SCALAR)(c) * (term)))))

/* 1 / (kc + kl d + kq d^2) for a distance d >= 0, in Horner form kc + d (kl + kq d): d^2
 * is never formed, which overflows the float range from d = 1.8e19 and loses precision
 * in the denormals below d = 1e-19, where d (kq d) keeps both (and d itself comes from
 * the scaled cls_normalize, not from the square root of an unscaled v.v). Distances
 * beyond FLT_MAX (the float kernels' length of a vector between two points 3e38 apart)
 * count as FLT_MAX, so that kq = 0 times the distance is 0, not NaN. A zero denominator
 * (kc = 0 at d = 0, or an underflow) gives +Inf, saturated to FLT_MAX (CLS_SAT).
 * CLS_ATTENUATION_NAIVE: 1 / (kc + kl d + kq d2) with the squared distance d2 = d * d
 * formed first, as shaders that reuse v.v write it, kept for the benchmarks. */
CLS_INLINE CLS_REAL cls_attenuation(CLS_REAL d, CLS_SCALAR kc, CLS_SCALAR kl, CLS_SCALAR kq)
{
    d = fmin(d, (CLS_SCALAR)FLT_MAX);
#ifdef CLS_ATTENUATION_NAIVE
    CLS_REAL d2 = d * d;
    return CLS_SAT((CLS_SCALAR)1 / (kc + kl * d + kq * d2));
#else
    return CLS_SAT((CLS_SCALAR)1 / (kc + d * (kl + kq * d)));
#endif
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
        att = cls_attenuation(d, light->attenuation[0], light->attenuation[1],
                              light->attenuation[2]);
#endif
#ifndef CLS_NO_RANGE
        ok = ok & (d <= (CLS_SCALAR)light->attenuation[3]);
#endif
    }
    CLS_REAL zero = CLS_BROADCAST(0);
    CLS_REAL n_dot_l = cls_dot(s->n, l);
    CLS_REAL diffuse = cls_select(zero, CLS_SAT(att * fmax(n_dot_l, zero)), ok);
    CLS_ACCUMULATE(lit->r, m->kd.r, light->diffuse[0], diffuse);
    CLS_ACCUMULATE(lit->g, m->kd.g, light->diffuse[1], diffuse);
    CLS_ACCUMULATE(lit->b, m->kd.b, light->diffuse[2], diffuse);
    CLS_ACCUMULATE(lit->a, m->kd.a, light->diffuse[3], diffuse);
#ifndef CLS_NO_SPECULAR
    CLS_REAL two_nl = n_dot_l + n_dot_l;
    ClsVec3 r = {two_nl * s->n.x - l.x, two_nl * s->n.y - l.y, two_nl * s->n.z - l.z};
    CLS_REAL specular = cls_select(zero, CLS_SAT(att * cls_specular_power(r, s->v, m->shininess)), ok);
    CLS_ACCUMULATE(lit->r, m->ks.r, light->specular[0], specular);
    CLS_ACCUMULATE(lit->g, m->ks.g, light->specular[1], specular);
    CLS_ACCUMULATE(lit->b, m->ks.b, light->specular[2], specular);
    CLS_ACCUMULATE(lit->a, m->ks.a, light->specular[3], specular);
#endif
}

/* colour = Ke + (Ka * sum(La) + lit) * tex, the final combination. tex is the texture
 * colour in modulate mode and 1 without a texture. The texture and emissive steps always
 * saturate (a texel's range is not known to the host when it picks the variant; two
 * clamps a pixel cost next to nothing). */
CLS_INLINE ClsColour cls_combine(const ClsSurfaceMaterial* m, CLS_GLOBAL const float* ambient_sum,
                                 ClsColour lit, ClsColour tex)
{
    ClsColour c;
#define CLS_COMBINE(ch, i)                                                                       \
    CLS_CLAMP_FLOAT(m->ke.ch +                                                                   \
                    CLS_CLAMP_FLOAT(CLS_SAT(CLS_SAT(m->ka.ch * (CLS_SCALAR)ambient_sum[i]) + lit.ch) * tex.ch))
    c.r = CLS_COMBINE(r, 0);
    c.g = CLS_COMBINE(g, 1);
    c.b = CLS_COMBINE(b, 2);
    c.a = CLS_COMBINE(a, 3);
#undef CLS_COMBINE
    return c;
}

#endif /* CLSHADE_SHADING_MODEL_H */
