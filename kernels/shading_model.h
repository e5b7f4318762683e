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
 * CLS_NO_RANGE, CLS_NO_LIGHT_ALPHA (terms the scene does not need), and, for the
 * accuracy benchmarks only, CLS_POWER_NAIVE, CLS_NORMALIZE_NAIVE, CLS_ATTENUATION_NAIVE (the textbook formulas the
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
/* max and min by compare and select: one instruction (x86 maxps), where fmax and fmin
 * with their NaN rules take four in PoCL's code. Equal to fmax and fmin unless an operand
 * is NaN (then b); used only where no lane whose result is kept can be NaN. */
#define cls_max(a, b) select((b), (a), (a) > (b))
#define cls_min(a, b) select((b), (a), (a) < (b))
/* any() and all() of a comparison mask (lanes 0 or -1). PoCL 3.1's any and all test the
 * lanes one by one (about 50 instructions for 16 lanes); Clang's vector reductions give
 * one mask test (kortest). Other compilers use the built-ins, and so do devices that
 * cannot run the reductions' LLVM intrinsics (CLS_NO_VECTOR_REDUCE, set by the host:
 * host/opencl/device_options.h). */
#if defined(__clang__) && defined(__has_builtin) && !defined(CLS_NO_VECTOR_REDUCE)
#if __has_builtin(__builtin_reduce_or)
#define cls_any(m) (__builtin_reduce_or(m) != 0)
#define cls_all(m) (__builtin_reduce_and(m) != 0)
#endif
#endif
#ifndef cls_any
#define cls_any(m) any(m)
#define cls_all(m) all(m)
#endif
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
inline double cls_max(double a, double b) { return std::fmax(a, b); }
inline double cls_min(double a, double b) { return std::fmin(a, b); }
using std::exp;
using std::fabs;
using std::fmax;
using std::fmin;
using std::log;
using std::log1p;
using std::sqrt;
#endif

#include "layout.h"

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
    ClsVec3 p;   /* view-space position */
    ClsVec3 n;   /* unit normal, zero when the normal is degenerate */
    ClsVec3 v;   /* unit vector towards the eye, zero at the eye */
    CLS_MASK ok; /* n and v are both defined: diffuse and specular may be non-zero */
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

/* The float kernels' common case, tested once for the whole vector (a branch uniform over
 * the work-item): where every lane's squared length lies in [2^-100, 2^100], a vector
 * normalises without the exact power-of-two scaling of cls_normalize, as
 * v / sqrt(v.v): neither the squares nor their sum can over- or underflow enough to
 * matter (a component whose square underflows is below 2^-50 of the length), so the
 * result is the scaled one up to rounding. Lanes outside the range (zero, denormal or
 * huge vectors, non-finite values) take cls_normalize. */
CLS_INLINE CLS_MASK cls_plain(CLS_REAL len2) { return (len2 >= 0x1p-100f) & (len2 <= 0x1p100f); }
#endif

/* Fast mode's reciprocal square root and reciprocal, for arguments in the plain range
 * (cls_plain; the reciprocal: a positive normal float whose reciprocal is one too). On
 * x86 with AVX-512 (PoCL on such a CPU) the 14-bit estimates vrsqrt14ps and vrcp14ps,
 * each refined by one Newton step (relative error about 2^-27 before rounding): PoCL 3.1
 * lowers rsqrt to a square root and a division, two of the slowest vector instructions,
 * where these take four cheap ones. Elsewhere (a GPU, another CPU) rsqrt and the
 * division, which such devices do in hardware (CLS_NO_RECIP_ESTIMATES selects that
 * fallback here too, for the tests). */
#if defined(CLS_FAST) && defined(CLS_FLOAT_LANES)
#if defined(__clang__) && defined(__AVX512F__) && CLS_LANES == 16 && !defined(CLS_NO_RECIP_ESTIMATES)
CLS_INLINE CLS_REAL cls_fast_rsqrt(CLS_REAL x)
{
    CLS_REAL y = __builtin_ia32_rsqrt14ps512_mask(x, (CLS_REAL)(0.0f), (ushort)0xFFFF);
    return y * (1.5f - (0.5f * x) * (y * y)); /* y (3 - x y^2) / 2 */
}
CLS_INLINE CLS_REAL cls_fast_recip(CLS_REAL x)
{
    CLS_REAL y = __builtin_ia32_rcp14ps512_mask(x, (CLS_REAL)(0.0f), (ushort)0xFFFF);
    return y * (2.0f - x * y);
}
#else
#define cls_fast_rsqrt(x) rsqrt(x)
#define cls_fast_recip(x) (1.0f / (x))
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
#ifdef CLS_NORMALIZE_NAIVE
    CLS_REAL len2 = cls_dot(v, v);
    CLS_REAL inv_len = rsqrt(len2);
    *length = sqrt(len2);
    *ok = len2 == len2; /* every lane, NaN aside */
    ClsVec3 naive = {v.x * inv_len, v.y * inv_len, v.z * inv_len};
    return naive;
#else
    CLS_REAL zero = CLS_BROADCAST(0);
    CLS_REAL m = fmax(fabs(v.x), fmax(fabs(v.y), fabs(v.z)));
#ifdef CLS_FLOAT_LANES
    CLS_MASK good = (m > 0.0f) & (m <= FLT_MAX);
    /* Biased exponent of max(m, FLT_MIN), at most 253, so that 2^-e and 2^e are normal.
     * min of two vectors: Oclgrind 21.10's min(int16, int) returns wrong lanes. */
    CLS_MASK e = min((CLS_AS_INT(fmax(m, FLT_MIN)) >> 23) & 0xff, (CLS_MASK)(253));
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
#ifdef CLS_FLOAT_LANES
/* cls_surface where cls_plain holds on every lane for n2 = n.n and v2 = e.e, where
 * e = v_sign (eye - p) (v_sign -1 lets a caller with the eye at the origin pass p itself):
 * one division serves both, 1/|n| = |v| q and 1/|v| = |n| q with q = 1/(|n| |v|). */
CLS_INLINE ClsSurface cls_surface_plain(ClsVec3 p, ClsVec3 n, ClsVec3 e, CLS_SCALAR v_sign, CLS_REAL n2, CLS_REAL v2)
{
    ClsSurface s;
#ifdef CLS_FAST
    CLS_REAL inv_n = cls_fast_rsqrt(n2), inv_v = cls_fast_rsqrt(v2);
#else
    CLS_REAL len_n = sqrt(n2), len_v = sqrt(v2);
    CLS_REAL q = 1.0f / (len_n * len_v);
    CLS_REAL inv_n = len_v * q, inv_v = len_n * q;
#endif
    inv_v = inv_v * v_sign;
    ClsVec3 un = {n.x * inv_n, n.y * inv_n, n.z * inv_n};
    ClsVec3 uv = {e.x * inv_v, e.y * inv_v, e.z * inv_v};
    s.p = p;
    s.n = un;
    s.v = uv;
    s.ok = (CLS_MASK)(-1);
    return s;
}
#endif

CLS_INLINE ClsSurface cls_surface(ClsVec3 p, ClsVec3 n, CLS_GLOBAL const float* eye)
{
    ClsSurface s;
    ClsVec3 to_eye = {(CLS_SCALAR)eye[0] - p.x, (CLS_SCALAR)eye[1] - p.y, (CLS_SCALAR)eye[2] - p.z};
#ifdef CLS_FLOAT_LANES
    CLS_REAL n2 = cls_dot(n, n), v2 = cls_dot(to_eye, to_eye);
    if (cls_all(cls_plain(n2) & cls_plain(v2)))
        return cls_surface_plain(p, n, to_eye, 1.0f, n2, v2);
#endif
    CLS_REAL len_n, len_v;
    CLS_MASK ok_n, ok_v;
    s.p = p;
    s.n = cls_normalize(n, &len_n, &ok_n);
    s.v = cls_normalize(to_eye, &len_v, &ok_v);
    s.ok = ok_n & ok_v;
    return s;
}

/* ---- Elementary functions of the float kernels ---------------------------------------
 * The float kernels compute the specular power as 2^(n log2 x) with these functions, made
 * of +, *, selects and bit operations only (floor, convert_int16 and convert_float16 are
 * avoided: PoCL does not vectorise them). One log serves both forms the stable power
 * needs (log1p near R.V = 1, log below). Precise: S. L. Moshier's Cephes logf polynomial
 * (about 1 ulp) and a degree-6 minimax 2^r (relative error 4e-9 before rounding), with
 * denormal arguments and results handled. CLS_FAST: degree-5 and degree-4 minimax
 * polynomials (relative errors 7e-6 and 5e-6) and results below 2^-126 raised to 2^-126
 * (an absolute error of at most 1.2e-38 times the colour coefficients). On PoCL 3.1
 * (SLEEF) the built-in float16 exp, log and log1p run as fast as the former base-e
 * versions of these (measured, README "Accuracy"), the built-in pow 2x slower. The double
 * kernel and the host reference use the built-in (std::) functions. CLS_BUILTIN_MATH or
 * CLS_BUILTIN_POW selects the built-ins in the float kernel too (benchmarks). */
#if defined(__OPENCL_VERSION__) && !defined(CLS_DOUBLE) && !defined(CLS_BUILTIN_MATH) && !defined(CLS_BUILTIN_POW)
#define CLS_POLY_MATH
#endif

#ifdef CLS_POLY_MATH
/* log2(x) for a normal x >= FLT_MIN (the result is that of x 2^-e_shift, for the
 * denormal scaling of cls_log2_poly), or, where near1 is set, log2(1 + t) for t in
 * [-0.29, 0] given exactly (then x must be 1 + t rounded): the form log1p needs, whose
 * relative accuracy holds as t -> 0. x = m 2^e with m in [sqrt(1/2), sqrt(2)) and
 * f = m - 1 (exact); near1 lanes have e = 0 (x >= 0.71), so only f is replaced. A lane
 * with x <= 0 gets a finite value of no meaning (the stable power masks those lanes). */
CLS_INLINE CLS_REAL cls_log2_poly_normal(CLS_REAL x, CLS_MASK e_shift, CLS_REAL t, CLS_MASK near1)
{
    CLS_MASK bits = CLS_AS_INT(x);
    CLS_MASK e = (bits >> 23) - 126 - e_shift; /* x = m 2^e, m in [1/2, 1) */
    CLS_REAL m = CLS_AS_REAL((bits & 0x007fffff) | 0x3f000000);
    CLS_MASK low = m < 0.707106781186547524f;
    CLS_REAL f = select(m - 1.0f, m + m - 1.0f, low);
    e = select(e, e - 1, low);
    f = select(f, t, near1);
    /* e as a float without convert_float16 (which PoCL does not vectorise): the bits of
     * 1.5 * 2^23 + e, minus 1.5 * 2^23, exact for |e| < 2^22. */
    CLS_REAL ef = CLS_AS_REAL(e + 0x4B400000) - 12582912.0f;
#ifdef CLS_FAST
    /* log2(1 + f) = f Q(f), Q of degree 5 minimax in relative error on [-0.293, 0.414]. */
    CLS_REAL q = -2.061572769e-1f;
    q = q * f + 3.181969908e-1f;
    q = q * f - 3.664964910e-1f;
    q = q * f + 4.798120287e-1f;
    q = q * f - 7.212062569e-1f;
    q = q * f + 1.442701617e+0f;
    return f * q + ef;
#else
    /* Cephes logf: ln(1 + f) = f - f^2/2 + f^3 P(f) = f + f^2 (f P(f) - 1/2), then
     * log2 = ln(1 + f) log2(e) + e in one rounding (e is an integer: no split constant). */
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
    y = y * f - 0.5f;
    return (f + z * y) * 1.44269504088896341f + ef;
#endif
}

/* log2(x) for any finite x > 0, denormals included. */
CLS_INLINE CLS_REAL cls_log2_poly(CLS_REAL x)
{
    CLS_MASK tiny = x < FLT_MIN; /* denormal: scale by 2^24 first */
    x = select(x, x * 16777216.0f, tiny);
    return cls_log2_poly_normal(x, tiny & 24, (CLS_REAL)(0.0f), (CLS_MASK)(0));
}

/* 2^t for t <= 0 (the power's range; t below -150 gives 0, precise, or 2^-126, fast).
 * t = k + r with k = round(t) and |r| <= 1/2 exact, 2^r by a minimax polynomial, 2^k by
 * exponent bits: in two steps (precise), so that neither step leaves the float range and
 * denormal results come out right, or in one (fast). */
CLS_INLINE CLS_REAL cls_exp2_poly(CLS_REAL t)
{
#ifdef CLS_FAST
    t = cls_max(t, (CLS_REAL)(-126.0f));
#else
    t = cls_max(t, (CLS_REAL)(-150.0f));
#endif
    /* k = round(t) by adding and subtracting 1.5 * 2^23 (floor and convert_int16 are not
     * vectorised by PoCL); the bits of the sum minus those of 1.5 * 2^23 give k as an int. */
    CLS_REAL shifted = t + 12582912.0f;
    CLS_REAL k = shifted - 12582912.0f;
    CLS_REAL r = t - k;
    CLS_MASK ki = CLS_AS_INT(shifted) - 0x4B400000;
#ifdef CLS_FAST
    CLS_REAL p = 9.676037098e-3f; /* degree 4, relative error 5.4e-6 */
    p = p * r + 5.600578835e-2f;
    p = p * r + 2.402216778e-1f;
    p = p * r + 6.931053341e-1f;
    p = p * r + 1.0f;
    return p * CLS_AS_REAL((ki + 127) << 23);
#else
    CLS_REAL p = 1.546973198e-4f; /* degree 6, relative error 3.9e-9 */
    p = p * r + 1.341000097e-3f;
    p = p * r + 9.618030783e-3f;
    p = p * r + 5.550297314e-2f;
    p = p * r + 2.402265108e-1f;
    p = p * r + 6.931472254e-1f;
    p = p * r + 1.0f;
    CLS_MASK k1 = ki >> 1, k2 = ki - k1; /* -75 .. 0 each */
    return p * CLS_AS_REAL((k1 + 127) << 23) * CLS_AS_REAL((k2 + 127) << 23);
#endif
}
#endif

/* max(R.V, 0)^shininess with R = reflect(-L, N), for unit N, L, V, from d = R - V and V.
 *
 * Stable form (default): the deficit delta = 1 - R.V is computed as |R - V|^2 / 2, whose
 * rounding error is proportional to |R - V| instead of being a fixed ulp of 1, and the
 * power as exp(n * log1p(-delta)). The error of the power then grows like sqrt(n) rather
 * than n: at shininess 1e4 the naive pow(R.V, n) is wrong by 1.5e-3, this by 2e-6 (README,
 * "Accuracy"). Where R.V < 0.71 (delta > 0.29) the plain ln(1 - delta) is used, whose
 * argument carries no cancellation there. R.V <= 0 (delta >= 1) gives 0; shininess 0 gives
 * exactly 1 everywhere (the documented value of 0^0 here), also where R.V <= 0.
 * CLS_POWER_NAIVE: the textbook pow(max(R.V, 0), n) (as 2^(n log2 x) with the same
 * elementary functions, so that only the formulation differs; CLS_BUILTIN_POW: with the
 * built-in pow), for the benchmarks. */
CLS_INLINE CLS_REAL cls_specular_power(ClsVec3 d, ClsVec3 v, CLS_REAL shininess)
{
    CLS_REAL zero = CLS_BROADCAST(0);
    CLS_REAL one = CLS_BROADCAST(1);
    (void)v;   /* the naive form's */
    (void)one; /* all but the naive form's with CLS_NONZERO_SHININESS */
#ifdef CLS_POWER_NAIVE
    ClsVec3 r = {d.x + v.x, d.y + v.y, d.z + v.z};
    CLS_REAL rv = cls_dot(r, v);
    CLS_MASK lit = rv > (CLS_SCALAR)0;
#if defined(CLS_POLY_MATH)
    CLS_REAL power = cls_exp2_poly(shininess * cls_log2_poly(fmax(rv, FLT_MIN)));
#elif defined(CLS_BUILTIN_POW)
    /* PoCL's pow, for the benchmarks (float lanes only: PoCL 3.1's pow on double8 returns
     * Inf in a lane when another lane is 0, e.g. pow(0.0118, 8)). */
    CLS_REAL power = pow(fmax(rv, zero), shininess);
#else
    CLS_REAL power = exp(shininess * log(rv)); /* where rv > 0: the others are masked */
#endif
#else
    CLS_REAL delta = (CLS_SCALAR)0.5 * cls_dot(d, d);
    CLS_MASK lit = delta < one;
#ifdef CLS_POLY_MATH
    /* x = 1 - delta is exact where delta > 0.29, and at least 2^-24 where delta < 1 (the
     * lanes kept): a normal float, so no denormal scaling. */
    CLS_REAL x = 1.0f - delta;
    CLS_REAL log2_x = cls_log2_poly_normal(x, (CLS_MASK)(0), -delta, delta <= 0.29f);
    CLS_REAL power = cls_exp2_poly(shininess * log2_x);
#else
    CLS_REAL x = (CLS_SCALAR)1 - fmin(delta, one); /* exact where delta > 0.29 */
    CLS_REAL log_x = cls_select(log(x), log1p(-fmin(delta, CLS_BROADCAST(0.5))), delta <= (CLS_SCALAR)0.5);
    CLS_REAL power = exp(shininess * log_x);
#endif
#endif
    power = cls_select(zero, power, lit);
#ifdef CLS_NONZERO_SHININESS
    return power; /* the host knows no material has shininess 0 */
#else
    return cls_select(power, one, shininess == (CLS_SCALAR)0);
#endif
}

#ifdef CLS_FLOAT_LANES
/* The lanes where cls_specular_power can be non-zero (R.V > 0, or shininess 0), from the
 * same expressions (the compiler shares them): where no lane is lit, the float
 * kernels skip the power and its sums, a branch uniform over the work-item (lanes that
 * are lit but not ok are not worth a second mask test: their terms are masked out). */
CLS_INLINE CLS_MASK cls_specular_lit(ClsVec3 d, ClsVec3 v, CLS_REAL shininess)
{
#ifdef CLS_POWER_NAIVE
    ClsVec3 r = {d.x + v.x, d.y + v.y, d.z + v.z};
    CLS_MASK lit = cls_dot(r, v) > 0.0f;
#else
    CLS_MASK lit = 0.5f * cls_dot(d, d) < 1.0f;
#endif
#ifdef CLS_NONZERO_SHININESS
    return lit;
#else
    return lit | (shininess == 0.0f);
#endif
}
#endif

/* Saturation at the float range (README, "Accuracy"): a colour whose exact value lies
 * beyond the largest float comes out as +-FLT_MAX, never as Inf or NaN (an Inf times a
 * zero coefficient would be NaN). Each product and sum that can leave the range is
 * clamped by CLS_SAT. The host builds the kernels with CLS_SATURATE only where the scene's
 * coefficients let a term reach the float range (host/model/kernel_variant.cpp variant_options);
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
#define CLS_ACCUMULATE(sum, k, c, term) ((sum) = CLS_SAT((sum) + CLS_SAT((k)*CLS_SAT((CLS_SCALAR)(c) * (term)))))

/* CLS_PREMULTIPLIED (a float kernel with one material and no saturation, set by the
 * host): the host has multiplied each light's colours by the material's Kd and Ks and the
 * ambient sum by its Ka, so that a term costs one multiply-add, and the kernel starts the
 * lit sum at the ambient term; the products are finite (no CLS_SATURATE) and differ from
 * k * (c * term) by a rounding. */
#ifdef CLS_PREMULTIPLIED
#define CLS_ACCUMULATE_LIGHT(sum, k, c, term) ((sum) = (sum) + (CLS_SCALAR)(c) * (term))
#else
#define CLS_ACCUMULATE_LIGHT(sum, k, c, term) CLS_ACCUMULATE(sum, k, c, term)
#endif

/* 1 / (kc + kl d + kq d^2) for a distance d >= 0, in Horner form kc + d (kl + kq d): d^2
 * is never formed, which overflows the float range from d = 1.8e19 and loses precision
 * in the denormals below d = 1e-19, where d (kq d) keeps both (and d itself comes from
 * the scaled cls_normalize, not from the square root of an unscaled v.v). Distances
 * beyond FLT_MAX (the float kernels' length of a vector between two points 3e38 apart)
 * count as FLT_MAX, so that kq = 0 times the distance is 0, not NaN. A zero denominator
 * (kc = 0 at d = 0, or an underflow) gives +Inf, saturated to FLT_MAX (CLS_SAT).
 * CLS_ATTENUATION_NAIVE: 1 / (kc + kl d + kq d2) with the squared distance d2 = d * d
 * formed first, as shaders that reuse v.v write it, kept for the benchmarks. */
CLS_INLINE CLS_REAL cls_attenuation(CLS_REAL d, CLS_SCALAR kc, CLS_SCALAR kl, CLS_SCALAR kq, int plain)
{
    if (!plain) /* a plain distance (cls_plain) is far below FLT_MAX */
        d = cls_min(d, CLS_BROADCAST(FLT_MAX));
#ifdef CLS_ATTENUATION_NAIVE
    CLS_REAL d2 = d * d;
    return CLS_SAT((CLS_SCALAR)1 / (kc + kl * d + kq * d2));
#elif defined(CLS_FAST) && defined(CLS_FLOAT_LANES) && !defined(CLS_SATURATE)
    /* Without CLS_SATURATE the host has bounded 1/kc by FLT_MAX / 16 (host/shade/pixel_shader.cpp,
     * may_overflow), so the denominator is a normal float; clamped to FLT_MAX where it
     * overflows, so that its reciprocal is 0 (or a denormal) rather than NaN. */
    if (plain)
        return cls_fast_recip(cls_min(kc + d * (kl + kq * d), CLS_BROADCAST(FLT_MAX)));
    return (CLS_SCALAR)1 / (kc + d * (kl + kq * d));
#else
    return CLS_SAT((CLS_SCALAR)1 / (kc + d * (kl + kq * d)));
#endif
}

/* Adds one light's attenuated diffuse and specular terms to *lit, given the direction
 * towards it as t and 1/|t| (the unit L = t inv_t; a unit t with inv_t = 1 for the
 * careful and the directional ways), its attenuation att and the lanes ok where the terms
 * are defined. */
CLS_INLINE void cls_light_terms(ClsColour* lit, const ClsSurface* s, const ClsSurfaceMaterial* m,
                                CLS_GLOBAL const ClsLight* light, ClsVec3 t, CLS_REAL inv_t, CLS_REAL att, CLS_MASK ok)
{
    CLS_REAL zero = CLS_BROADCAST(0);
    CLS_REAL n_dot_l = cls_dot(s->n, t) * inv_t;
    CLS_REAL diffuse = cls_select(zero, CLS_SAT(att * cls_max(n_dot_l, zero)), ok);
    CLS_ACCUMULATE_LIGHT(lit->r, m->kd.r, light->diffuse[0], diffuse);
    CLS_ACCUMULATE_LIGHT(lit->g, m->kd.g, light->diffuse[1], diffuse);
    CLS_ACCUMULATE_LIGHT(lit->b, m->kd.b, light->diffuse[2], diffuse);
#ifndef CLS_NO_LIGHT_ALPHA /* the host knows every Kd.a Ld.a and Ks.a Ls.a is 0 */
    CLS_ACCUMULATE_LIGHT(lit->a, m->kd.a, light->diffuse[3], diffuse);
#endif
#ifndef CLS_NO_SPECULAR
    CLS_REAL two_nl = n_dot_l + n_dot_l;
    /* d = R - V = 2 (N.L) N - (L + V), L + V = t inv_t + V in one multiply-add. */
    ClsVec3 d = {two_nl * s->n.x - (t.x * inv_t + s->v.x), two_nl * s->n.y - (t.y * inv_t + s->v.y),
                 two_nl * s->n.z - (t.z * inv_t + s->v.z)};
#ifdef CLS_FLOAT_LANES
    if (!cls_any(cls_specular_lit(d, s->v, m->shininess)))
        return; /* no lane has a highlight: the terms below would add exact zeros */
#endif
    CLS_REAL specular = cls_select(zero, CLS_SAT(att * cls_specular_power(d, s->v, m->shininess)), ok);
    CLS_ACCUMULATE_LIGHT(lit->r, m->ks.r, light->specular[0], specular);
    CLS_ACCUMULATE_LIGHT(lit->g, m->ks.g, light->specular[1], specular);
    CLS_ACCUMULATE_LIGHT(lit->b, m->ks.b, light->specular[2], specular);
#ifndef CLS_NO_LIGHT_ALPHA
    CLS_ACCUMULATE_LIGHT(lit->a, m->ks.a, light->specular[3], specular);
#endif
#endif
}

/* cls_light_terms for a point light at distance d (attenuation and range); plain: d comes
 * from a plain squared length (cls_plain). */
CLS_INLINE void cls_point_light_terms(ClsColour* lit, const ClsSurface* s, const ClsSurfaceMaterial* m,
                                      CLS_GLOBAL const ClsLight* light, ClsVec3 t, CLS_REAL inv_t, CLS_REAL d,
                                      CLS_MASK ok, int plain)
{
#ifdef CLS_NO_ATTENUATION
    CLS_REAL att = CLS_BROADCAST(1);
#else
    CLS_REAL att = cls_attenuation(d, (CLS_SCALAR)light->attenuation[0], (CLS_SCALAR)light->attenuation[1],
                                   (CLS_SCALAR)light->attenuation[2], plain);
#endif
#ifndef CLS_NO_RANGE
    ok = ok & (d <= (CLS_SCALAR)light->attenuation[3]);
#endif
    cls_light_terms(lit, s, m, light, t, inv_t, att, ok);
}

/* Adds one light's attenuated diffuse and specular terms to *lit (the ambient terms are
 * summed by the caller). light points to the light's record. Each way to the direction
 * ends in its own call of the terms, so that in the float kernels' common case (every
 * length plain, see cls_plain) the masks are known to be all true and cost nothing. */
CLS_INLINE void cls_add_light(ClsColour* lit, const ClsSurface* s, const ClsSurfaceMaterial* m,
                              CLS_GLOBAL const ClsLight* light)
{
    if (light->position[3] == 0.0f) {
        /* Directional: the host has already normalised the direction. */
        ClsVec3 l = {CLS_BROADCAST(light->position[0]), CLS_BROADCAST(light->position[1]),
                     CLS_BROADCAST(light->position[2])};
        cls_light_terms(lit, s, m, light, l, CLS_BROADCAST(1), CLS_BROADCAST(1), s->ok);
        return;
    }
    ClsVec3 to_light = {(CLS_SCALAR)light->position[0] - s->p.x, (CLS_SCALAR)light->position[1] - s->p.y,
                        (CLS_SCALAR)light->position[2] - s->p.z};
    CLS_REAL d;
#ifdef CLS_FLOAT_LANES
    CLS_REAL d2 = cls_dot(to_light, to_light);
    if (cls_all(cls_plain(d2))) { /* the common case, see cls_plain */
#ifdef CLS_FAST
        CLS_REAL inv_d = cls_fast_rsqrt(d2);
        d = d2 * inv_d;
#else
        d = sqrt(d2);
        CLS_REAL inv_d = 1.0f / d;
#endif
        cls_point_light_terms(lit, s, m, light, to_light, inv_d, d, s->ok, 1);
        return;
    }
#endif
    CLS_MASK ok_l;
    ClsVec3 l = cls_normalize(to_light, &d, &ok_l);
    cls_point_light_terms(lit, s, m, light, l, CLS_BROADCAST(1), d, s->ok & ok_l, 0);
}

/* colour = Ke + (Ka * sum(La) + lit) * tex, the final combination (CLS_PREMULTIPLIED: lit
 * already holds Ka * sum(La)). tex is the texture colour in modulate mode and 1 without a
 * texture. The texture and emissive steps always
 * saturate (a texel's range is not known to the host when it picks the variant; two
 * clamps a pixel cost next to nothing). */
CLS_INLINE ClsColour cls_combine(const ClsSurfaceMaterial* m, CLS_GLOBAL const float* ambient_sum, ClsColour lit,
                                 ClsColour tex)
{
    ClsColour c;
#ifdef CLS_COMBINE_UNCLAMPED
    /* A kernel that writes RGBA8 without textures: its [0, 1] clamp gives every byte the
     * two clamps would (the lit sum is already saturated where it can overflow, tex is 1). */
#define CLS_COMBINE_CLAMP(x) (x)
#else
#define CLS_COMBINE_CLAMP(x) CLS_CLAMP_FLOAT(x)
#endif
#ifdef CLS_NO_EMISSIVE
#define CLS_COMBINE_KE(ch) /* Ke = 0 */
#else
#define CLS_COMBINE_KE(ch) m->ke.ch +
#endif
#ifdef CLS_PREMULTIPLIED
#define CLS_COMBINE(ch, i) CLS_COMBINE_CLAMP(CLS_COMBINE_KE(ch) CLS_COMBINE_CLAMP(lit.ch* tex.ch))
#else
#define CLS_COMBINE(ch, i)                                                                                             \
    CLS_COMBINE_CLAMP(CLS_COMBINE_KE(ch)                                                                               \
                          CLS_COMBINE_CLAMP(CLS_SAT(CLS_SAT(m->ka.ch*(CLS_SCALAR)ambient_sum[i]) + lit.ch) * tex.ch))
#endif
    c.r = CLS_COMBINE(r, 0);
    c.g = CLS_COMBINE(g, 1);
    c.b = CLS_COMBINE(b, 2);
    c.a = CLS_COMBINE(a, 3);
#undef CLS_COMBINE
#undef CLS_COMBINE_KE
#undef CLS_COMBINE_CLAMP
    return c;
}

#endif /* CLSHADE_SHADING_MODEL_H */
