// The precision modes and the stable specular power, pinned to their documented bounds
// (README, "Accuracy") on the analytic sphere and the stress suite's random pixels:
//   precise: max abs error <= 1e-5 on well-conditioned pixels (colours of order 1,
//            shininess <= 128), relative error <= 1e-4 (over reference values above
//            1e-3) up to shininess 1e4;
//   fast:    within one 8-bit level of precise on every pixel of the test scenes;
//   double:  within 1e-12 of the host reference (double output planes);
//   naive power: measurably worse than the stable one from shininess 128 on.
#include <algorithm>
#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>

#include "host/reference/reference.h"
#include "host/testing/stress.h"
#include "tests/test_support.h"

namespace clshade {
namespace {

constexpr int kWidth = 320, kHeight = 180; // every pixel covered (fovy 18 degrees)

// The sphere lit with its highlight's centre at (0.6 w, 0.4 h).
ShadingInputs highlight(const GBuffer& g, double shininess)
{
    return stress::make_highlight_inputs(g, g.width * 6 / 10, g.height * 4 / 10, shininess);
}

ErrorReport float_error(const GBuffer& g, const ShadingInputs& in)
{
    PixelShader shader(test::runtime());
    Image image;
    image.format = PixelFormat::Float;
    shader.shade(g, in, image);
    return compare_to_reference(image, reference_shade_pixels(g, in), g);
}

Image rgba8(const GBuffer& g, const ShadingInputs& in)
{
    PixelShader shader(test::runtime());
    Image image;
    image.format = PixelFormat::Rgba8;
    shader.shade(g, in, image);
    return image;
}

int max_level_difference(const Image& a, const Image& b)
{
    int worst = 0;
    for (size_t i = 0; i < a.rgba8.size(); ++i)
        for (int c = 0; c < 4; ++c)
            worst = std::max(worst, std::abs(static_cast<int>((a.rgba8[i] >> (8 * c)) & 0xFF) -
                                             static_cast<int>((b.rgba8[i] >> (8 * c)) & 0xFF)));
    return worst;
}

TEST(PrecisionModes, TheTestSphereCoversEveryPixel)
{
    const GBuffer g = stress::make_sphere_gbuffer(kWidth, kHeight);
    for (int y = 0; y < g.height; ++y)
        for (int x = 0; x < g.width; ++x)
            ASSERT_TRUE(g.covered(g.index(x, y))) << x << ", " << y;
}

TEST(PrecisionModes, PreciseIsWithin1e5OnWellConditionedPixels)
{
    // Unit and non-unit interpolated normals, shininess 1 to 128.
    for (double scale : {1.0, 0.6, 1.7}) {
        const GBuffer g = stress::make_sphere_gbuffer(kWidth, kHeight, 18, scale);
        for (double shininess : {1.0, 8.0, 32.0, 128.0}) {
            const ErrorReport e = float_error(g, highlight(g, shininess));
            EXPECT_EQ(e.samples, static_cast<size_t>(kWidth) * kHeight);
            EXPECT_EQ(e.non_finite, 0u);
            EXPECT_LE(e.max_abs, 1e-5) << "normal scale " << scale << ", shininess " << shininess << ", worst ("
                                       << e.worst_x << ", " << e.worst_y << ")";
        }
    }
    // The stress suite's random pixels: 3 lights, 8 materials, attenuation.
    const stress::StressCase c = stress::make_stress_case("well_conditioned", 7, 100000);
    const ErrorReport e = float_error(c.gbuffer, c.inputs);
    EXPECT_EQ(e.samples, 100000u);
    EXPECT_LE(e.max_abs, 1e-5);
    std::printf("[ precise ] well-conditioned: max abs %.3g, rmse %.3g over %zu pixels\n", e.max_abs, e.rmse,
                e.samples);
}

TEST(PrecisionModes, PreciseRelativeErrorIsWithin1e4UpToShininess1e4)
{
    const GBuffer g = stress::make_sphere_gbuffer(kWidth, kHeight);
    for (double shininess : {256.0, 1000.0, 2048.0, 5000.0, 10000.0}) {
        const ErrorReport e = float_error(g, highlight(g, shininess));
        EXPECT_EQ(e.non_finite, 0u);
        EXPECT_LE(e.max_rel, 1e-4) << "shininess " << shininess;
        EXPECT_LE(e.max_abs, 1e-4) << "shininess " << shininess;
        std::printf("[ precise ] sphere, shininess %g: max abs %.3g, max rel %.3g\n", shininess, e.max_abs,
                    e.max_rel);
    }
}

TEST(PrecisionModes, FastIsWithinOneLevelOfPreciseOnEveryPixel)
{
    // The test scenes: the sphere at every benchmark shininess and with non-unit normals,
    // and the stress suite's random pixels.
    std::vector<std::pair<GBuffer, ShadingInputs>> scenes;
    for (double scale : {1.0, 1.7}) {
        const GBuffer g = stress::make_sphere_gbuffer(kWidth, kHeight, 18, scale);
        for (double shininess : {8.0, 128.0, 2048.0, 10000.0})
            scenes.emplace_back(g, highlight(g, shininess));
    }
    stress::StressCase c = stress::make_stress_case("well_conditioned", 11, 100000);
    scenes.emplace_back(c.gbuffer, c.inputs);
    for (auto& [g, in] : scenes) {
        ShadingInputs fast = in;
        fast.precision = Precision::Fast;
        const int levels = max_level_difference(rgba8(g, in), rgba8(g, fast));
        EXPECT_LE(levels, 1) << "shininess " << in.materials[0].shininess;
    }
}

// Fast mode's reciprocal square roots and reciprocals: the AVX-512 estimates with a Newton
// step (compiled where PoCL runs on an AVX-512 CPU) and the portable fallback (rsqrt and
// the division, what other devices compile; CLS_NO_RECIP_ESTIMATES forces it) are each
// within 1e-5 of the double reference on the sphere up to shininess 1e4 and on the stress
// suite's random pixels, and within 1e-5 of each other.
TEST(PrecisionModes, FastEstimatesAndTheirFallbackAgreeWithTheReference)
{
    std::vector<std::pair<GBuffer, ShadingInputs>> scenes;
    const GBuffer g = stress::make_sphere_gbuffer(kWidth, kHeight, 18, 1.3);
    for (double shininess : {8.0, 128.0, 10000.0})
        scenes.emplace_back(g, highlight(g, shininess));
    const stress::StressCase c = stress::make_stress_case("well_conditioned", 5, 50000);
    scenes.emplace_back(c.gbuffer, c.inputs);
    for (auto& [gbuffer, in] : scenes) {
        ShadingInputs fast = in;
        fast.precision = Precision::Fast;
        const ReferenceImage ref = reference_shade_pixels(gbuffer, in);
        const ReferenceImage estimates =
            stress::shade_with_options(test::runtime(), gbuffer, fast, "", stress::KernelOutput::Float).colours;
        const ReferenceImage fallback = stress::shade_with_options(test::runtime(), gbuffer, fast,
                                                                   "-DCLS_NO_RECIP_ESTIMATES",
                                                                   stress::KernelOutput::Float)
                                            .colours;
        double to_ref[2] = {0, 0}, between = 0;
        size_t compared = 0;
        for (size_t i = 0; i < ref.valid.size(); ++i) {
            if (!ref.valid[i])
                continue;
            ++compared;
            const double* planes[3][4] = {{&ref.r[i], &ref.g[i], &ref.b[i], &ref.a[i]},
                                          {&estimates.r[i], &estimates.g[i], &estimates.b[i], &estimates.a[i]},
                                          {&fallback.r[i], &fallback.g[i], &fallback.b[i], &fallback.a[i]}};
            for (int ch = 0; ch < 4; ++ch) {
                to_ref[0] = std::max(to_ref[0], std::fabs(*planes[1][ch] - *planes[0][ch]));
                to_ref[1] = std::max(to_ref[1], std::fabs(*planes[2][ch] - *planes[0][ch]));
                between = std::max(between, std::fabs(*planes[1][ch] - *planes[2][ch]));
            }
        }
        const double shininess = in.materials[0].shininess;
        EXPECT_GT(compared, 10000u);
        EXPECT_LE(to_ref[0], 1e-5) << "estimates, shininess " << shininess;
        EXPECT_LE(to_ref[1], 1e-5) << "fallback, shininess " << shininess;
        EXPECT_LE(between, 1e-5) << "shininess " << shininess;
        std::printf("[ fast ] shininess %g: max abs %.3g (estimates), %.3g (fallback), %.3g between\n", shininess,
                    to_ref[0], to_ref[1], between);
    }
}

TEST(PrecisionModes, DoubleIsWithin1e12OfTheHostReference)
{
    if (!test::runtime().device().fp64)
        GTEST_SKIP() << "the device has no fp64";
    auto check = [](const GBuffer& g, const ShadingInputs& in, const char* what) {
        const ReferenceImage ref = reference_shade_pixels(g, in);
        const ReferenceImage k = stress::shade_device_double(test::runtime(), g, in);
        double worst = 0;
        size_t compared = 0;
        for (size_t i = 0; i < ref.valid.size(); ++i) {
            if (!ref.valid[i])
                continue;
            ASSERT_TRUE(k.valid[i]);
            ++compared;
            worst = std::max({worst, std::fabs(k.r[i] - ref.r[i]), std::fabs(k.g[i] - ref.g[i]),
                              std::fabs(k.b[i] - ref.b[i]), std::fabs(k.a[i] - ref.a[i])});
        }
        EXPECT_GT(compared, 0u);
        EXPECT_LE(worst, 1e-12) << what;
        std::printf("[ double ] %s: max abs %.3g against the host reference\n", what, worst);
    };
    const GBuffer g = stress::make_sphere_gbuffer(kWidth, kHeight);
    check(g, highlight(g, 128), "sphere, shininess 128");
    check(g, highlight(g, 10000), "sphere, shininess 1e4");
    const stress::StressCase c = stress::make_stress_case("well_conditioned", 13, 50000);
    check(c.gbuffer, c.inputs, "well-conditioned pixels");
}

TEST(StableFormulations, NaivePowerIsMeasurablyWorseFromShininess128)
{
    // The naive pow(R.V, n) amplifies the rounding of R.V by n; the stable form computes
    // the deficit 1 - R.V from |R - V|^2 / 2, whose error grows like sqrt(n). Measured on
    // this sphere: ratios of about 60 at 128, 240 at 2048, 900 at 1e4.
    const GBuffer g = stress::make_sphere_gbuffer(kWidth, kHeight);
    const std::pair<double, double> minimum_ratio[] = {{128, 10}, {2048, 50}, {10000, 100}};
    for (auto [shininess, ratio] : minimum_ratio) {
        ShadingInputs stable = highlight(g, shininess), naive = stable;
        naive.power = PowerFormula::Naive;
        const double e_stable = float_error(g, stable).max_abs, e_naive = float_error(g, naive).max_abs;
        std::printf("[ power ] shininess %g: stable %.3g, naive %.3g (ratio %.0f)\n", shininess, e_stable,
                    e_naive, e_naive / e_stable);
        EXPECT_GE(e_naive, ratio * e_stable) << "shininess " << shininess;
    }
}

TEST(StableFormulations, StableErrorGrowsLikeTheSquareRootOfTheShininess)
{
    // From 128 to 1e4 (78x) the stable form's error may grow by about sqrt(78) = 9; the
    // naive one's grows like n.
    const GBuffer g = stress::make_sphere_gbuffer(kWidth, kHeight);
    const double low = float_error(g, highlight(g, 128)).max_abs;
    const double high = float_error(g, highlight(g, 10000)).max_abs;
    EXPECT_LE(high, 3 * std::sqrt(10000.0 / 128) * low);
    EXPECT_LE(high, 1e-5);
}

TEST(StableFormulations, ShininessZeroGivesAPowerOfOneEverywhere)
{
    // 0^0 is 1 here by definition, also where R.V <= 0: the kernel and the reference give
    // Ka La + att (Kd Ld max(N.L, 0) + Ks Ls).
    const GBuffer g = stress::make_sphere_gbuffer(64, 36);
    ShadingInputs in = highlight(g, 0);
    const ReferenceImage ref = reference_shade_pixels(g, in);
    PixelShader shader(test::runtime());
    Image image;
    image.format = PixelFormat::Float;
    shader.shade(g, in, image);
    const ClsLight& l = in.lights[0];
    const ClsMaterial& m = in.materials[0];
    for (int y = 0; y < g.height; ++y)
        for (int x = 0; x < g.width; ++x) {
            const size_t i = g.index(x, y);
            const double p[3] = {g.px[i], g.py[i], g.pz[i]};
            double n[3] = {g.nx[i], g.ny[i], g.nz[i]}, to[3], ln = 0, lt = 0;
            for (int k = 0; k < 3; ++k) {
                to[k] = l.position[k] - p[k];
                ln += n[k] * n[k];
                lt += to[k] * to[k];
            }
            const double d = std::sqrt(lt);
            double n_dot_l = 0;
            for (int k = 0; k < 3; ++k)
                n_dot_l += n[k] / std::sqrt(ln) * to[k] / d;
            const double att = 1 / (l.attenuation[0] + d * (l.attenuation[1] + l.attenuation[2] * d));
            const double expected = double(m.ka[0]) * in.frame.ambient_sum[0] +
                                    att * (double(m.kd[0]) * l.diffuse[0] * std::max(n_dot_l, 0.0) +
                                           double(m.ks[0]) * l.specular[0]);
            EXPECT_NEAR(ref.r[i], expected, 1e-12);
            EXPECT_NEAR(image.r[i], expected, 1e-6);
        }
}

} // namespace
} // namespace clshade
