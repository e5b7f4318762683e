// The stress suite (host/testing/stress.h) under CTest: every edge case, with a fixed seed and
// small sample counts (bench/stress_bench runs them at full size), shaded by the kernel in
// each precision mode against the double reference:
//   - finite output wherever the inputs are finite, in every mode;
//   - precise mode within the case's documented bound, double mode within 1e-12 (of the
//     same kind: absolute or relative with the case's floor);
//   - non-finite inputs counted as invalid and written as the background, nothing else
//     changed;
//   - the obvious formulations (naive power, normalise, attenuation) break where the
//     stable ones hold;
//   - the crafted edge-case G-buffer EXR, shaded by `clshade shade`, has no non-finite
//     output pixel and stays within its bound.
#include <cmath>
#include <cstdio>
#include <fstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "host/image/image.h"
#include "host/reference/reference.h"
#include "host/render/renderer.h"
#include "host/testing/stress.h"
#include "tests/test_support.h"

namespace clshade {
namespace {

constexpr uint64_t kSeed = 20240605;
constexpr size_t kSamples = 20000;        // per edge case
constexpr size_t kRandomSamples = 100000; // well-conditioned pixels

// Every case with its reference, made once per test process (each test is a process
// under CTest; the cases take about half a second).
struct Suite {
    std::vector<stress::StressCase> cases = stress::make_stress_cases(kSeed, kSamples, kRandomSamples);
    std::vector<ReferenceImage> references;
    Suite()
    {
        for (const auto& c : cases)
            references.push_back(reference_shade_pixels(c.gbuffer, c.inputs));
    }
};

const Suite& suite()
{
    static const Suite s;
    return s;
}

TEST(StressSuite, PreciseIsFiniteAndWithinEveryCaseBound)
{
    for (size_t k = 0; k < suite().cases.size(); ++k) {
        const stress::StressCase& c = suite().cases[k];
        SCOPED_TRACE(c.name + ": " + c.description);
        ShadeStats stats;
        const stress::StressResult r = stress::run_stress_case(test::runtime(), c, Precision::Precise,
                                                               PowerFormula::Stable, suite().references[k], &stats);
        EXPECT_EQ(r.non_finite, 0u);
        EXPECT_EQ(r.wrong_invalid, 0u);
        EXPECT_EQ(stats.pixels_invalid, c.non_finite_inputs);
        EXPECT_EQ(r.samples + c.non_finite_inputs, c.samples);
        EXPECT_LE(r.max_error, c.bound.value) << "worst: " << stress::describe_pixel(c, r.worst_pixel) << " kernel "
                                              << r.worst_kernel << " reference " << r.worst_reference;
        std::printf("[ stress ] %-16s precise: max error %.3g (bound %s %.0e)\n", c.name.c_str(), r.max_error,
                    c.bound.kind == stress::BoundKind::Absolute ? "abs" : "rel", c.bound.value);
    }
}

TEST(StressSuite, FastIsFiniteAndCountsInvalidPixels)
{
    for (size_t k = 0; k < suite().cases.size(); ++k) {
        const stress::StressCase& c = suite().cases[k];
        SCOPED_TRACE(c.name);
        ShadeStats stats;
        const stress::StressResult r = stress::run_stress_case(test::runtime(), c, Precision::Fast,
                                                               PowerFormula::Stable, suite().references[k], &stats);
        EXPECT_EQ(r.non_finite, 0u);
        EXPECT_EQ(r.wrong_invalid, 0u);
        EXPECT_EQ(stats.pixels_invalid, c.non_finite_inputs);
        // Fast mode has no stress bound of its own; it stays within 10x precise's here.
        EXPECT_LE(r.max_error, 10 * c.bound.value);
    }
}

TEST(StressSuite, DoubleIsWithin1e12OnEveryCase)
{
    if (!test::runtime().device().fp64)
        GTEST_SKIP() << "the device has no fp64";
    for (size_t k = 0; k < suite().cases.size(); ++k) {
        const stress::StressCase& c = suite().cases[k];
        SCOPED_TRACE(c.name);
        const stress::StressResult r = stress::run_stress_case(test::runtime(), c, Precision::Double,
                                                               PowerFormula::Stable, suite().references[k]);
        EXPECT_EQ(r.non_finite, 0u);
        EXPECT_EQ(r.wrong_invalid, 0u);
        EXPECT_LE(r.max_error, 1e-12) << stress::describe_pixel(c, r.worst_pixel);
    }
}

TEST(StressSuite, GeneratorIsDeterministicInItsSeed)
{
    const stress::StressCase a = stress::make_stress_case("rv_near_one", 5, 2000);
    const stress::StressCase b = stress::make_stress_case("rv_near_one", 5, 2000);
    const stress::StressCase c = stress::make_stress_case("rv_near_one", 6, 2000);
    EXPECT_EQ(a.gbuffer.px, b.gbuffer.px);
    EXPECT_EQ(a.gbuffer.nz, b.gbuffer.nz);
    EXPECT_EQ(a.gbuffer.material, b.gbuffer.material);
    EXPECT_NE(a.gbuffer.px, c.gbuffer.px);
    EXPECT_THROW(stress::make_stress_case("no_such_case", 5, 10), InputError);
}

TEST(StressSuite, EdgesAreWhereTheCasesSayTheyAre)
{
    // rv_near_one: 1 - R.V within 8 float ulp of 0, in double on the stored inputs.
    const stress::StressCase c = stress::make_stress_case("rv_near_one", kSeed, 5000);
    const ClsLight& l = c.inputs.lights[0];
    double worst = 0;
    for (size_t s = 0; s < c.samples; ++s) {
        const size_t i = c.gbuffer.index(static_cast<int>(s % c.gbuffer.width), static_cast<int>(s / c.gbuffer.width));
        const glm::dvec3 p(c.gbuffer.px[i], c.gbuffer.py[i], c.gbuffer.pz[i]);
        const glm::dvec3 n = glm::normalize(glm::dvec3(c.gbuffer.nx[i], c.gbuffer.ny[i], c.gbuffer.nz[i]));
        const glm::dvec3 to = glm::normalize(glm::dvec3(l.position[0], l.position[1], l.position[2]) - p);
        const glm::dvec3 r = 2 * glm::dot(n, to) * n - to;
        worst = std::max(worst, 1 - glm::dot(r, glm::normalize(-p)));
    }
    EXPECT_LE(worst, 2e-6); // 8 ulp of 1 plus the rounding of the stored float inputs
    // grazing: |N.L| within a few ulp of 0 (plus the inputs' rounding).
    const stress::StressCase gz = stress::make_stress_case("grazing", kSeed, 5000);
    const ClsLight& lg = gz.inputs.lights[0];
    double largest = 0;
    for (size_t s = 0; s < gz.samples; ++s) {
        const size_t i = gz.gbuffer.index(static_cast<int>(s % gz.gbuffer.width), static_cast<int>(s / gz.gbuffer.width));
        const glm::dvec3 p(gz.gbuffer.px[i], gz.gbuffer.py[i], gz.gbuffer.pz[i]);
        const glm::dvec3 n = glm::normalize(glm::dvec3(gz.gbuffer.nx[i], gz.gbuffer.ny[i], gz.gbuffer.nz[i]));
        const glm::dvec3 to = glm::normalize(glm::dvec3(lg.position[0], lg.position[1], lg.position[2]) - p);
        largest = std::max(largest, std::fabs(glm::dot(n, to)));
    }
    EXPECT_LE(largest, 3e-6);
}

TEST(StressSuite, NonFiniteInputsChangeNothingButTheirOwnPixels)
{
    const stress::StressCase c = stress::make_stress_case("non_finite", kSeed, kSamples);
    ASSERT_GT(c.non_finite_inputs, 1000u);
    // The same G-buffer with the non-finite pixels uncovered instead.
    GBuffer clean = c.gbuffer;
    for (size_t i = 0; i < clean.plane_size(); ++i)
        if (clean.covered(i) && !(std::isfinite(clean.px[i]) && std::isfinite(clean.py[i]) &&
                                  std::isfinite(clean.pz[i]) && std::isfinite(clean.nx[i]) &&
                                  std::isfinite(clean.ny[i]) && std::isfinite(clean.nz[i])))
            clean.material[i] = kNoMaterial;
    PixelShader shader(test::runtime());
    for (PixelFormat format : {PixelFormat::Float, PixelFormat::Rgba8}) {
        Image with, without;
        with.format = without.format = format;
        const ShadeStats s = shader.shade(c.gbuffer, c.inputs, with);
        const ShadeStats t = shader.shade(clean, c.inputs, without);
        EXPECT_EQ(s.pixels_invalid, c.non_finite_inputs);
        EXPECT_EQ(t.pixels_invalid, 0u);
        EXPECT_EQ(s.pixels_covered, t.pixels_covered);
        // Identical images: an invalid pixel is the background, as an uncovered one is,
        // and its neighbours in the same 16-pixel chunk are untouched.
        if (format == PixelFormat::Float) {
            EXPECT_EQ(with.r, without.r);
            EXPECT_EQ(with.g, without.g);
            EXPECT_EQ(with.b, without.b);
            EXPECT_EQ(with.a, without.a);
        } else {
            EXPECT_EQ(with.rgba8, without.rgba8);
        }
    }
}

TEST(StressSuite, ObviousFormulationsBreakWhereTheStableOnesHold)
{
    auto error = [](const stress::StressCase& c, const ReferenceImage& ref, const char* options) {
        stress::KernelRun run =
            stress::shade_with_options(test::runtime(), c.gbuffer, c.inputs, options, stress::KernelOutput::Float);
        return stress::evaluate(c, run.colours, ref, true);
    };
    {
        // Specular power near R.V = 1 at high shininess.
        const stress::StressCase c = stress::make_stress_case("high_shininess", kSeed, kSamples);
        const ReferenceImage ref = reference_shade_pixels(c.gbuffer, c.inputs);
        const double stable = error(c, ref, "").max_error, naive = error(c, ref, "-DCLS_POWER_NAIVE").max_error;
        EXPECT_LE(stable, c.bound.value);
        EXPECT_GE(naive, 20 * stable);
        EXPECT_GT(naive, c.bound.value);
    }
    {
        // Normals of length 0, 1e-45, 1e-30, 1e30, 3e38: v * rsqrt(v.v) over- or underflows.
        const stress::StressCase c = stress::make_stress_case("normal_lengths", kSeed, kSamples);
        const ReferenceImage ref = reference_shade_pixels(c.gbuffer, c.inputs);
        const stress::StressResult stable = error(c, ref, ""), naive = error(c, ref, "-DCLS_NORMALIZE_NAIVE");
        EXPECT_LE(stable.max_error, c.bound.value);
        EXPECT_EQ(stable.non_finite, 0u);
        EXPECT_TRUE(naive.max_error > 1 || naive.non_finite > 0) << naive.max_error;
    }
    {
        // Distances of 1e-30 to 1e30: the squared distance over- and underflows.
        const stress::StressCase c = stress::make_stress_case("attenuation", kSeed, kSamples);
        const ReferenceImage ref = reference_shade_pixels(c.gbuffer, c.inputs);
        const stress::StressResult stable = error(c, ref, ""), naive = error(c, ref, "-DCLS_ATTENUATION_NAIVE");
        EXPECT_LE(stable.max_error, c.bound.value);
        EXPECT_EQ(stable.non_finite, 0u);
        EXPECT_TRUE(naive.max_error > 1e-2 || naive.non_finite > 0) << naive.max_error;
    }
}

TEST(StressSuite, DegenerateVectorsGiveNoDiffuseAndNoSpecular)
{
    // The documented rule: a zero normal, the light exactly on the surface, or the point
    // at the eye leave Ke + Ka La (and the other lights' terms); never NaN.
    ShadingInputs in;
    ClsLight l{};
    const float light[4] = {1, 2, 3, 1}, one[4] = {1, 1, 1, 1};
    std::copy(light, light + 4, l.position);
    std::copy(one, one + 4, l.diffuse);
    std::copy(one, one + 4, l.specular);
    l.attenuation[0] = 1;
    l.attenuation[3] = INFINITY;
    ClsMaterial m{};
    const float ke[4] = {0.1f, 0.2f, 0.3f, 0.4f}, ka[4] = {0.5f, 0.5f, 0.5f, 0.5f};
    std::copy(ke, ke + 4, m.ke);
    std::copy(ka, ka + 4, m.ka);
    std::copy(one, one + 4, m.kd);
    std::copy(one, one + 4, m.ks);
    m.shininess = 10;
    in.lights = {l};
    in.materials = {m};
    in.frame.light_count = 1;
    in.frame.material_count = 1;
    for (int k = 0; k < 4; ++k)
        in.frame.ambient_sum[k] = 0.2f;
    GBuffer g;
    g.allocate(16, 1, false, ~size_t(0));
    const float pixels[3][6] = {{0, 0, -2, 0, 0, 0},  // zero normal
                                {1, 2, 3, 0, 0, 1},   // the light on the surface
                                {0, 0, 0, 0, 0, 1}};  // the point at the eye
    for (int i = 0; i < 3; ++i) {
        g.px[i] = pixels[i][0], g.py[i] = pixels[i][1], g.pz[i] = pixels[i][2];
        g.nx[i] = pixels[i][3], g.ny[i] = pixels[i][4], g.nz[i] = pixels[i][5];
        g.material[i] = 0;
    }
    const ReferenceImage ref = reference_shade_pixels(g, in);
    PixelShader shader(test::runtime());
    Image image;
    image.format = PixelFormat::Float;
    shader.shade(g, in, image);
    const PlaneVector<float>* planes[4] = {&image.r, &image.g, &image.b, &image.a};
    const std::vector<double>* refs[4] = {&ref.r, &ref.g, &ref.b, &ref.a};
    for (int i = 0; i < 3; ++i)
        for (int c = 0; c < 4; ++c) {
            const double expected = double(ke[c]) + double(ka[c]) * 0.2f;
            EXPECT_NEAR((*planes[c])[i], expected, 1e-7) << "pixel " << i << " channel " << c;
            EXPECT_NEAR((*refs[c])[i], expected, 1e-15) << "pixel " << i << " channel " << c;
        }
}

TEST(EdgeGBuffer, ShadeCliWritesNoNonFinitePixelAndStaysWithinTheBound)
{
    // Every case's pixels in one G-buffer EXR, lit by every case's lights, through the
    // command line exactly as a user runs it; the output EXR holds the float colours.
    const std::filesystem::path dir = test::temp_dir();
    std::vector<stress::StressCase> cases = stress::make_stress_cases(kSeed, 2048, 4096);
    const stress::StressCase all = stress::combine_cases(cases);
    const auto [exr, scene_file] = stress::write_case_files(all, dir, "edge");
    const std::filesystem::path out = dir / "out.exr", stats_file = dir / "stats.json";
    std::string output;
    const int status = test::run_command(std::string(test::clshade_binary()) + " shade " + exr.string() + " " +
                                             scene_file.string() + " -o " + out.string() + " --reference --stats " +
                                             stats_file.string(),
                                         &output);
    ASSERT_EQ(status, 0) << output;
    EXPECT_NE(output.find("had non-finite inputs and were written as the background"), std::string::npos) << output;
    EXPECT_NE(output.find("worst pixel"), std::string::npos) << output;

    nlohmann::json stats;
    std::ifstream(stats_file) >> stats;
    EXPECT_EQ(stats["pixels_invalid"].get<size_t>(), all.non_finite_inputs);
    for (const char* key : {"max_abs", "rmse", "psnr_db", "max_rel", "worst"})
        EXPECT_TRUE(stats["reference"].contains(key)) << key;
    EXPECT_EQ(stats["reference"]["non_finite"].get<size_t>(), 0u);

    // From outside: the written image against our own reference of the files as read back.
    const Image image = read_image_float(out);
    ASSERT_EQ(image.width, all.gbuffer.width);
    ASSERT_EQ(image.height, all.gbuffer.height);
    size_t non_finite = 0;
    for (int y = 0; y < image.height; ++y)
        for (int x = 0; x < image.width; ++x) {
            const size_t i = image.index(x, y);
            non_finite += !(std::isfinite(image.r[i]) && std::isfinite(image.g[i]) && std::isfinite(image.b[i]) &&
                            std::isfinite(image.a[i]));
        }
    EXPECT_EQ(non_finite, 0u);
    const GBuffer read_back = read_gbuffer_exr(exr, size_t(1) << 30);
    Scene scene = load_scene(scene_file);
    scene.image.width = read_back.width;
    scene.image.height = read_back.height;
    const ShadingInputs inputs = make_shading_inputs(scene, glm::dmat4(1));
    stress::StressCase check = all;
    check.gbuffer = read_back;
    check.inputs = inputs;
    // The image has the G-buffer's size; re-pad it to the planes' stride to compare.
    ReferenceImage kernel;
    kernel.width = read_back.width, kernel.height = read_back.height, kernel.stride = read_back.stride;
    for (auto* p : {&kernel.r, &kernel.g, &kernel.b, &kernel.a})
        p->assign(read_back.plane_size(), 0.0);
    kernel.valid.assign(read_back.plane_size(), 0);
    for (int y = 0; y < image.height; ++y)
        for (int x = 0; x < image.width; ++x) {
            const size_t i = image.index(x, y), j = read_back.index(x, y);
            kernel.r[j] = image.r[i], kernel.g[j] = image.g[i], kernel.b[j] = image.b[i], kernel.a[j] = image.a[i];
        }
    const stress::StressResult r = stress::evaluate(check, kernel, reference_shade_pixels(read_back, inputs), true);
    EXPECT_EQ(r.non_finite, 0u);
    EXPECT_EQ(r.wrong_invalid, 0u);
    EXPECT_LE(r.max_error, all.bound.value) << stress::describe_pixel(check, r.worst_pixel);
    std::printf("[ edge EXR ] %zu pixels (%zu with non-finite inputs): max error %.3g (bound rel %.0e, floor %g)\n",
                all.samples, all.non_finite_inputs, r.max_error, all.bound.value, all.bound.floor);
}

} // namespace
} // namespace clshade
