// The kernel variants the host builds for speed give the images of the full kernel:
// every skipped term (emissive, specular, attenuation, range, per-pixel materials) on
// scenes where that term is zero, per-tile light lists against no lists when the lights'
// ranges bound what they reach, and the error a light cutoff introduces stays within the
// bound it promises (each skipped light contributes at most the cutoff per channel, so a
// pixel's error is at most the cutoff times the lights that may be skipped there).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include "host/gbuffer/gbuffer.h"
#include "host/image/image.h"
#include "host/reference/reference.h"
#include "host/shade/pixel_shader.h"
#include "tests/test_support.h"

namespace clshade {
namespace {

// A 160x96 G-buffer of a bumpy surface in front of the eye (every pixel covered except a
// border strip, two materials in vertical bands), so chunks are full, partial and empty.
GBuffer variant_surface(int materials)
{
    GBuffer g;
    g.allocate(160, 96, false, size_t(1) << 30);
    for (int y = 0; y < g.height; ++y)
        for (int x = 0; x < g.width; ++x) {
            if (x < 5 || y > 90)
                continue; // uncovered
            const size_t i = g.index(x, y);
            const double u = x / 80.0 - 1, v = 1 - y / 48.0;
            const double depth = 3 + 0.3 * std::sin(5 * u) * std::cos(4 * v);
            g.px[i] = static_cast<float>(u * 0.7 * depth);
            g.py[i] = static_cast<float>(v * 0.4 * depth);
            g.pz[i] = static_cast<float>(-depth);
            g.nx[i] = static_cast<float>(0.6 * std::sin(7 * u + 1));
            g.ny[i] = static_cast<float>(0.6 * std::cos(5 * v));
            g.nz[i] = 1.0f;
            g.material[i] = static_cast<uint32_t>((x / 40) % materials);
        }
    return g;
}

void set4(float* out, float a, float b, float c, float d) { out[0] = a, out[1] = b, out[2] = c, out[3] = d; }

// Two point lights and one directional light, two materials; every term on.
ShadingInputs all_terms()
{
    ShadingInputs in;
    ClsLight l{};
    set4(l.position, 2, 2, 1, 1);
    set4(l.diffuse, 0.7f, 0.6f, 0.5f, 1);
    set4(l.specular, 0.5f, 0.5f, 0.5f, 1);
    set4(l.attenuation, 1, 0.1f, 0.02f, 100);
    in.lights.push_back(l);
    set4(l.position, -1.5f, 0.5f, -1, 1);
    set4(l.attenuation, 0.5f, 0.2f, 0.05f, 50);
    in.lights.push_back(l);
    set4(l.position, 0, 0.6f, 0.8f, 0); // directional, unit
    set4(l.attenuation, 1, 0, 0, INFINITY);
    in.lights.push_back(l);
    for (int m = 0; m < 2; ++m) {
        ClsMaterial cm{};
        set4(cm.ke, 0.05f, 0.02f * m, 0, 0);
        set4(cm.ka, 0.2f, 0.2f, 0.2f, 0);
        set4(cm.kd, 0.8f - 0.2f * m, 0.5f, 0.3f, 1);
        set4(cm.ks, 0.5f, 0.4f, 0.3f, 0);
        cm.shininess = 32.0f + 32 * m;
        in.materials.push_back(cm);
    }
    set4(in.frame.ambient_sum, 0.1f, 0.1f, 0.1f, 1);
    set4(in.frame.background, 0.05f, 0.05f, 0.08f, 1);
    in.frame.light_count = static_cast<uint32_t>(in.lights.size());
    in.frame.material_count = static_cast<uint32_t>(in.materials.size());
    return in;
}

struct Shaded {
    Image rgba8, floats;
    std::string variant;
};

Shaded shade_variant(const GBuffer& g, const ShadingInputs& in, bool skip_terms, int light_lists = -1)
{
    PixelShader shader(test::runtime());
    ShadeOptions options;
    options.skip_terms = skip_terms;
    options.light_lists = light_lists;
    Shaded s;
    s.floats.format = PixelFormat::Float;
    s.variant = shader.shade(g, in, s.rgba8, nullptr, options).variant;
    shader.shade(g, in, s.floats, nullptr, options);
    return s;
}

// Largest float difference and count of differing RGBA8 bytes between two results.
void expect_same(const GBuffer& g, const Shaded& a, const Shaded& b, double tolerance, const std::string& what)
{
    double max_abs = 0;
    size_t bytes_differing = 0;
    for (int y = 0; y < g.height; ++y)
        for (int x = 0; x < g.width; ++x) {
            const size_t i = g.index(x, y);
            max_abs = std::max({max_abs, double(std::fabs(a.floats.r[i] - b.floats.r[i])),
                                double(std::fabs(a.floats.g[i] - b.floats.g[i])),
                                double(std::fabs(a.floats.b[i] - b.floats.b[i])),
                                double(std::fabs(a.floats.a[i] - b.floats.a[i]))});
            for (int c = 0; c < 4; ++c)
                bytes_differing += ((a.rgba8.rgba8[i] >> (8 * c)) & 255) != ((b.rgba8.rgba8[i] >> (8 * c)) & 255);
        }
    EXPECT_LE(max_abs, tolerance) << what << ": " << a.variant << " vs " << b.variant;
    // Where the floats agree to 1e-6, an RGBA8 byte can only differ at a rounding tie.
    EXPECT_LE(bytes_differing, static_cast<size_t>(g.width * g.height * 4 / 10000))
        << what << ": " << a.variant << " vs " << b.variant;
}

// Float rounding only: the variants compute the same sums, though the OpenCL compiler may
// contract a multiply-add differently once a term is gone.
constexpr double kVariantTolerance = 2e-6;

TEST(KernelVariants, FullKernelMatchesReferenceOnAllTerms)
{
    const GBuffer g = variant_surface(2);
    const ShadingInputs in = all_terms();
    Shaded full = shade_variant(g, in, true);
    EXPECT_EQ(full.variant.find("CLS_NO_"), std::string::npos) << full.variant;
    ErrorReport e = compare_to_reference(full.floats, reference_shade_pixels(g, in), g);
    EXPECT_LT(e.max_abs, 1e-5);
}

TEST(KernelVariants, EachSkippedTermGivesTheFullKernelsImage)
{
    const GBuffer g1 = variant_surface(1), g2 = variant_surface(2);
    struct Case {
        const char* name;
        const char* flag;
        std::function<void(ShadingInputs&)> zero;
        bool single_material;
    };
    const std::vector<Case> cases = {
        {"no emissive", "CLS_NO_EMISSIVE", [](ShadingInputs& in) { for (auto& m : in.materials) set4(m.ke, 0, 0, 0, 0); }, false},
        {"no specular (Ks 0)", "CLS_NO_SPECULAR", [](ShadingInputs& in) { for (auto& m : in.materials) set4(m.ks, 0, 0, 0, 0); }, false},
        {"no specular (Ls 0)", "CLS_NO_SPECULAR", [](ShadingInputs& in) { for (auto& l : in.lights) set4(l.specular, 0, 0, 0, 0); }, false},
        {"no attenuation", "CLS_NO_ATTENUATION", [](ShadingInputs& in) {
             for (auto& l : in.lights) set4(l.attenuation, 1, 0, 0, l.attenuation[3]); }, false},
        {"no range", "CLS_NO_RANGE", [](ShadingInputs& in) { for (auto& l : in.lights) l.attenuation[3] = INFINITY; }, false},
        {"no light alpha (Kd.a, Ks.a 0)", "CLS_NO_LIGHT_ALPHA", [](ShadingInputs& in) {
             for (auto& m : in.materials) m.kd[3] = m.ks[3] = 0; }, false},
        {"no light alpha (Ld.a, Ls.a 0)", "CLS_NO_LIGHT_ALPHA", [](ShadingInputs& in) {
             for (auto& l : in.lights) l.diffuse[3] = l.specular[3] = 0; }, false},
        {"single material", "CLS_SINGLE_MATERIAL", [](ShadingInputs& in) { in.materials.resize(1);
             in.frame.material_count = 1; }, true},
        {"diffuse only", "CLS_NO_SPECULAR", [](ShadingInputs& in) {
             in.materials.resize(1);
             in.frame.material_count = 1;
             set4(in.materials[0].ke, 0, 0, 0, 0);
             set4(in.materials[0].ks, 0, 0, 0, 0);
             for (auto& l : in.lights) set4(l.attenuation, 1, 0, 0, INFINITY); }, true},
    };
    for (const Case& c : cases) {
        ShadingInputs in = all_terms();
        c.zero(in);
        const GBuffer& g = c.single_material ? g1 : g2;
        Shaded skipped = shade_variant(g, in, true), full = shade_variant(g, in, false);
        EXPECT_NE(skipped.variant.find(c.flag), std::string::npos) << c.name << ": " << skipped.variant;
        EXPECT_EQ(full.variant.find("CLS_NO_"), std::string::npos) << c.name << ": " << full.variant;
        expect_same(g, skipped, full, kVariantTolerance, c.name);
    }
}

TEST(KernelVariants, LightListsGiveTheSameImageWhenRangesBoundTheLights)
{
    const GBuffer g = variant_surface(2);
    ShadingInputs in = all_terms();
    // 40 short-range point lights near the surface, plus the directional one.
    std::mt19937 rng(3);
    std::uniform_real_distribution<float> ux(-2.0f, 2.0f), uy(-1.2f, 1.2f), ur(0.2f, 0.8f);
    for (int k = 0; k < 40; ++k) {
        ClsLight l = in.lights[0];
        set4(l.position, ux(rng), uy(rng), -2.6f, 1);
        l.attenuation[3] = ur(rng);
        in.lights.push_back(l);
    }
    in.frame.light_count = static_cast<uint32_t>(in.lights.size());
    Shaded on = shade_variant(g, in, true, 1), off = shade_variant(g, in, true, 0);
    EXPECT_NE(on.variant.find("CLS_LIGHT_LISTS"), std::string::npos);
    EXPECT_EQ(off.variant.find("CLS_LIGHT_LISTS"), std::string::npos);
    expect_same(g, on, off, kVariantTolerance, "light lists on vs off");
    ErrorReport e = compare_to_reference(on.floats, reference_shade_pixels(g, in), g);
    EXPECT_LT(e.max_abs, 1e-5);
}

// Automatic mode keeps tile lists only where they cull: lights whose ranges reach every
// covered tile (as a tiny light_cutoff gives) are shaded without lists, short ranges with
// them, and either way the image is that of the lists forced on.
TEST(KernelVariants, AutomaticLightListsOnlyWhereTheyCull)
{
    const GBuffer g = variant_surface(2);
    for (float range : {100.0f, 0.5f}) {
        SCOPED_TRACE(testing::Message() << "range " << range);
        ShadingInputs in = all_terms();
        in.lights.resize(1); // the point light
        for (int k = 0; k < 6; ++k) {
            ClsLight l = in.lights[0];
            set4(l.position, -1.5f + 0.6f * k, 0.3f * (k % 3) - 0.3f, -2.6f, 1);
            l.attenuation[3] = range;
            in.lights.push_back(l);
        }
        in.lights[0].attenuation[3] = range;
        in.frame.light_count = static_cast<uint32_t>(in.lights.size());
        PixelShader shader(test::runtime());
        Image image;
        const ShadeStats stats = shader.shade(g, in, image);
        EXPECT_EQ(stats.light_lists, range < 1.0f) << stats.light_pairs << " pairs";
        EXPECT_EQ(stats.variant.find("CLS_LIGHT_LISTS") != std::string::npos, range < 1.0f) << stats.variant;
        Shaded forced = shade_variant(g, in, true, 1), automatic = shade_variant(g, in, true, -1);
        expect_same(g, forced, automatic, kVariantTolerance, "automatic vs forced lists");
    }
}

TEST(KernelVariants, Rgba8IsTheRoundedClampedFloatColour)
{
    // The RGBA8 path packs with float operations instead of convert_uint_sat_rte (which
    // PoCL does not vectorise); it must still store round(clamp(c, 0, 1) * 255).
    const GBuffer g = variant_surface(2);
    ShadingInputs in = all_terms();
    set4(in.frame.ambient_sum, 0.9f, 0.1f, 0.1f, 1); // some channels above 1: clamped
    const Shaded s = shade_variant(g, in, true);
    size_t exact = 0, total = 0;
    int worst = 0;
    for (int y = 0; y < g.height; ++y)
        for (int x = 0; x < g.width; ++x) {
            const size_t i = g.index(x, y);
            const float f[4] = {s.floats.r[i], s.floats.g[i], s.floats.b[i], s.floats.a[i]};
            for (int c = 0; c < 4; ++c) {
                const int expected = static_cast<int>(std::nearbyint(std::fmin(std::fmax(f[c], 0.0f), 1.0f) * 255.0f));
                const int got = static_cast<int>((s.rgba8.rgba8[i] >> (8 * c)) & 255);
                worst = std::max(worst, std::abs(got - expected));
                exact += got == expected;
                ++total;
            }
        }
    EXPECT_LE(worst, 1);
    EXPECT_GE(static_cast<double>(exact) / total, 0.9999) << exact << " of " << total;
}

TEST(KernelVariants, CutoffErrorIsMeasuredAndBounded)
{
    const GBuffer g = variant_surface(1);
    ShadingInputs in = all_terms();
    in.lights.resize(0);
    in.materials.resize(1);
    in.frame.material_count = 1;
    std::mt19937 rng(5);
    std::uniform_real_distribution<float> ux(-2.0f, 2.0f), uy(-1.2f, 1.2f);
    for (int k = 0; k < 24; ++k) {
        ClsLight l{};
        set4(l.position, ux(rng), uy(rng), -2.5f, 1);
        set4(l.diffuse, 0.4f, 0.4f, 0.4f, 1);
        set4(l.specular, 0.2f, 0.2f, 0.2f, 1);
        set4(l.attenuation, 1, 1, 4, INFINITY); // no range of its own
        in.lights.push_back(l);
    }
    in.frame.light_count = static_cast<uint32_t>(in.lights.size());
    const ReferenceImage ref = reference_shade_pixels(g, in); // no cutoff
    // README: a light is skipped where its attenuated contribution cannot exceed the
    // cutoff, i.e. where att(d) * max over channels of (|Kd Ld| + |Ks Ls|) <= cutoff (N.L
    // and the specular power are at most 1). So at each pixel the error is at most the
    // cutoff times the number of lights for which that holds there (k), and 0 where k = 0.
    const ClsMaterial& m = in.materials[0];
    double peak = 0;
    for (int c = 0; c < 4; ++c)
        peak = std::max(peak, std::fabs(double(m.kd[c]) * 0.4) + std::fabs(double(m.ks[c]) * 0.2));
    double previous = 0;
    for (double cutoff : {0.0, 1e-3, 1e-2, 5e-2}) {
        in.light_cutoff = cutoff;
        Shaded s = shade_variant(g, in, true, cutoff > 0 ? 1 : 0);
        ErrorReport e = compare_to_reference(s.floats, ref, g);
        size_t beyond = 0, skippable_pixels = 0;
        double worst_ratio = 0;
        for (int y = 0; y < g.height; ++y)
            for (int x = 0; x < g.width; ++x) {
                const size_t i = g.index(x, y);
                if (!ref.valid[i])
                    continue;
                int k = 0;
                for (const ClsLight& l : in.lights) {
                    const double d = std::sqrt(std::pow(l.position[0] - double(g.px[i]), 2) +
                                               std::pow(l.position[1] - double(g.py[i]), 2) +
                                               std::pow(l.position[2] - double(g.pz[i]), 2));
                    const double att = 1 / (l.attenuation[0] + l.attenuation[1] * d + l.attenuation[2] * d * d);
                    k += cutoff > 0 && att * peak <= cutoff * (1 + 1e-5);
                }
                skippable_pixels += k > 0;
                const double error = std::max({std::fabs(s.floats.r[i] - ref.r[i]), std::fabs(s.floats.g[i] - ref.g[i]),
                                               std::fabs(s.floats.b[i] - ref.b[i]), std::fabs(s.floats.a[i] - ref.a[i])});
                beyond += error > k * cutoff + 1e-5;
                if (k > 0)
                    worst_ratio = std::max(worst_ratio, error / (k * cutoff));
            }
        RecordProperty("max_abs_cutoff_" + std::to_string(cutoff), std::to_string(e.max_abs));
        std::printf("cutoff %g: max_abs %.3g rmse %.3g, worst error / (k x cutoff) %.3f, %zu pixels with k > 0, %s\n",
                    cutoff, e.max_abs, e.rmse, worst_ratio, skippable_pixels, s.variant.c_str());
        EXPECT_EQ(beyond, 0u) << "pixels whose error exceeds k x cutoff, cutoff " << cutoff;
        EXPECT_GE(e.max_abs + 1e-6, previous) << "the error grows with the cutoff";
        previous = e.max_abs;
        if (cutoff == 0) {
            EXPECT_LT(e.max_abs, 1e-5);
        }
    }
    EXPECT_GT(previous, 1e-4) << "a cutoff of 0.05 skips light that matters here";
}

} // namespace
} // namespace clshade
