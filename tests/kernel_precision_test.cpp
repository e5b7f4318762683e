// The precision modes and the stable specular power, pinned to their documented bounds
// (docs/accuracy.md) on the analytic sphere and the stress suite's random pixels:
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
#include "tests/independent_shading.h"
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

// Whether the device compiles fast mode's AVX-512 estimates (kernels/shading_model.h,
// cls_fast_rsqrt: Clang with __AVX512F__ and 16 float lanes), asked of the device's own
// compiler with a one-line probe kernel.
bool device_compiles_estimates()
{
    const std::string source = "__kernel void probe(__global int* out) {\n"
                               "#if defined(__clang__) && defined(__AVX512F__)\n"
                               "  out[0] = 1;\n"
                               "#else\n"
                               "  out[0] = 0;\n"
                               "#endif\n"
                               "}\n";
    OpenClRuntime& rt = test::runtime();
    cl::Program program(rt.context(), source);
    program.build({rt.device().device}, "-cl-std=CL1.2");
    cl::Kernel kernel(program, "probe");
    int result = -1;
    cl::Buffer out(rt.context(), CL_MEM_WRITE_ONLY, sizeof result);
    kernel.setArg(0, out);
    rt.queue().enqueueNDRangeKernel(kernel, cl::NullRange, cl::NDRange(1));
    rt.queue().enqueueReadBuffer(out, CL_TRUE, 0, sizeof result, &result);
    return result == 1;
}

// The model evaluated by tests/independent_shading.h (README's formula, not
// kernels/shading_model.h) on the same float inputs: the lights' ambient colours are
// already summed (ClsFrame.ambient_sum), so it goes on the first light.
ReferenceImage independent_shade(const GBuffer& g, const ShadingInputs& in)
{
    std::vector<oracle::Light> lights;
    for (const ClsLight& l : in.lights) {
        oracle::Light o;
        o.position = glm::dvec4(l.position[0], l.position[1], l.position[2], l.position[3]);
        o.ambient = glm::dvec4(0);
        o.diffuse = glm::dvec4(l.diffuse[0], l.diffuse[1], l.diffuse[2], l.diffuse[3]);
        o.specular = glm::dvec4(l.specular[0], l.specular[1], l.specular[2], l.specular[3]);
        o.attenuation = glm::dvec3(l.attenuation[0], l.attenuation[1], l.attenuation[2]);
        o.range = l.attenuation[3];
        lights.push_back(o);
    }
    if (lights.empty())
        lights.emplace_back();
    const float* a = in.frame.ambient_sum;
    lights[0].ambient = glm::dvec4(a[0], a[1], a[2], a[3]);
    std::vector<oracle::Material> materials;
    for (const ClsMaterial& m : in.materials) {
        oracle::Material o;
        o.ke = glm::dvec4(m.ke[0], m.ke[1], m.ke[2], m.ke[3]);
        o.ka = glm::dvec4(m.ka[0], m.ka[1], m.ka[2], m.ka[3]);
        o.kd = glm::dvec4(m.kd[0], m.kd[1], m.kd[2], m.kd[3]);
        o.ks = glm::dvec4(m.ks[0], m.ks[1], m.ks[2], m.ks[3]);
        o.shininess = m.shininess;
        materials.push_back(o);
    }
    const glm::dvec3 eye(in.frame.eye[0], in.frame.eye[1], in.frame.eye[2]);
    ReferenceImage out;
    out.r.assign(g.plane_size(), 0), out.g = out.b = out.a = out.r;
    out.valid.assign(g.plane_size(), 0);
    for (size_t i = 0; i < g.plane_size(); ++i) {
        if (!g.covered(i))
            continue;
        const glm::dvec4 c = oracle::shade(lights, materials.at(g.material[i]), glm::dvec3(g.px[i], g.py[i], g.pz[i]),
                                           glm::dvec3(g.nx[i], g.ny[i], g.nz[i]), eye);
        out.r[i] = c.x, out.g[i] = c.y, out.b[i] = c.z, out.a[i] = c.w;
        out.valid[i] = std::isfinite(c.x) && std::isfinite(c.y) && std::isfinite(c.z) && std::isfinite(c.w);
    }
    return out;
}

// Fast mode's reciprocal square roots and reciprocals: the AVX-512 estimates with a Newton
// step (compiled where PoCL runs on an AVX-512 CPU) and the portable fallback (rsqrt and
// the division, what other devices compile; CLS_NO_RECIP_ESTIMATES forces it). Both builds
// are within 1e-5 of the host reference AND of the independent model
// (tests/independent_shading.h) on the sphere up to shininess 1e4 and on the stress
// suite's random pixels. Where the device compiles the estimates the two builds must
// differ (else the estimates are not what runs); where it does not, they are one program
// and must agree bit for bit, and the fallback's check against the independent model is
// what the test measures there.
TEST(PrecisionModes, FastEstimatesAndTheirFallbackAgreeWithTheReference)
{
    const bool estimates = device_compiles_estimates();
    RecordProperty("estimates_compiled", estimates ? "yes" : "no (the two builds are the fallback)");
    std::printf("[ fast ] the device %s the AVX-512 estimates\n", estimates ? "compiles" : "does not compile");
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
        const ReferenceImage independent = independent_shade(gbuffer, in);
        const ReferenceImage estimated =
            stress::shade_with_options(test::runtime(), gbuffer, fast, "", stress::KernelOutput::Float).colours;
        const ReferenceImage fallback = stress::shade_with_options(test::runtime(), gbuffer, fast,
                                                                   "-DCLS_NO_RECIP_ESTIMATES",
                                                                   stress::KernelOutput::Float)
                                            .colours;
        double to_ref[2] = {0, 0}, to_independent[2] = {0, 0}, between = 0, ref_to_independent = 0;
        size_t compared = 0;
        for (size_t i = 0; i < ref.valid.size(); ++i) {
            if (!ref.valid[i])
                continue;
            ++compared;
            EXPECT_TRUE(independent.valid[i]);
            const double* planes[4][4] = {{&ref.r[i], &ref.g[i], &ref.b[i], &ref.a[i]},
                                          {&estimated.r[i], &estimated.g[i], &estimated.b[i], &estimated.a[i]},
                                          {&fallback.r[i], &fallback.g[i], &fallback.b[i], &fallback.a[i]},
                                          {&independent.r[i], &independent.g[i], &independent.b[i], &independent.a[i]}};
            for (int ch = 0; ch < 4; ++ch) {
                for (int k = 0; k < 2; ++k) {
                    to_ref[k] = std::max(to_ref[k], std::fabs(*planes[1 + k][ch] - *planes[0][ch]));
                    to_independent[k] = std::max(to_independent[k], std::fabs(*planes[1 + k][ch] - *planes[3][ch]));
                }
                between = std::max(between, std::fabs(*planes[1][ch] - *planes[2][ch]));
                ref_to_independent = std::max(ref_to_independent, std::fabs(*planes[0][ch] - *planes[3][ch]));
            }
        }
        const double shininess = in.materials[0].shininess;
        EXPECT_GT(compared, 10000u);
        EXPECT_LE(to_ref[0], 1e-5) << "estimates, shininess " << shininess;
        EXPECT_LE(to_ref[1], 1e-5) << "fallback, shininess " << shininess;
        EXPECT_LE(to_independent[0], 1e-5) << "estimates against the independent model, shininess " << shininess;
        EXPECT_LE(to_independent[1], 1e-5) << "fallback against the independent model, shininess " << shininess;
        EXPECT_LE(ref_to_independent, 1e-8) << "the two double models (measured up to 1e-9), shininess " << shininess;
        if (estimates) {
            EXPECT_GT(between, 0.0) << "the estimates build gives the fallback's image: are they compiled?";
            EXPECT_LE(between, 1e-5) << "shininess " << shininess;
        } else {
            EXPECT_EQ(between, 0.0) << "one program here: the builds must agree bit for bit";
        }
        std::printf("[ fast ] shininess %g: max abs %.3g (estimates), %.3g (fallback) against the reference, %.3g / %.3g "
                    "against the independent model, %.3g between; the two double models %.3g apart\n",
                    shininess, to_ref[0], to_ref[1], to_independent[0], to_independent[1], between, ref_to_independent);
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
