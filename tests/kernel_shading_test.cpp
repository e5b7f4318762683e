// The lighting model and the OpenCL pixel kernel.
//  - Model: the double reference (reference_shade_point, the kernels' own header compiled
//    as C++) against values computed here by hand: literals where the geometry is simple,
//    and the model written out independently in plain double (hand_model) otherwise.
//  - Kernel: kernels/shade_pixels.cl on the default device against the double reference
//    on an analytic sphere G-buffer (exact positions and normals), max abs error < 1e-5
//    for shininess 8, 32 and 128; RGBA8 output is the rounded reference.
//  - Spaces: a scene shaded in view space and in world space gives the same image.
#include <cmath>
#include <iomanip>
#include <iostream>
#include <sstream>

#include <glm/gtc/matrix_transform.hpp>
#include <gtest/gtest.h>

#include "host/common/errors.h"
#include "host/raster/rasterizer.h"
#include "host/reference/reference.h"
#include "host/render/renderer.h"
#include "host/shade/pixel_shader.h"
#include "tests/test_support.h"

namespace clshade {
namespace {

// --- The model against hand-computed values ---------------------------------------------

// One material and view-space lights as ShadingInputs (identity view matrix).
ShadingInputs inputs_for(const Material& m, const std::vector<Light>& lights)
{
    Scene s;
    s.materials = {m};
    s.lights = lights;
    return make_shading_inputs(s, glm::dmat4(1));
}

glm::dvec4 reference_at(const ShadingInputs& in, glm::dvec3 p, glm::dvec3 n)
{
    const double pp[3] = {p.x, p.y, p.z}, nn[3] = {n.x, n.y, n.z};
    double c[4];
    reference_shade_point(in, pp, nn, 0, c);
    return {c[0], c[1], c[2], c[3]};
}

// The model as the issue writes it, in plain double with no shared code: N = normalize(n),
// L = normalize(light - P) (or the light's direction), R = reflect(-L, N) = 2 (N.L) N - L,
// V = normalize(-P), att = 1 / (kc + kl d + kq d^2) (1 for directional lights),
// colour = Ke + sum [Ka La + att (Kd Ld max(N.L, 0) + Ks Ls max(R.V, 0)^n)], with
// max(R.V, 0)^0 = 1.
glm::dvec4 hand_model(const Material& m, const std::vector<Light>& lights, glm::dvec3 p, glm::dvec3 n)
{
    n = glm::normalize(n);
    const glm::dvec3 v = glm::normalize(-p);
    glm::dvec4 colour = m.ke;
    for (const Light& l : lights) {
        glm::dvec3 to_light;
        double att = 1;
        if (l.position.w == 0) {
            to_light = glm::normalize(glm::dvec3(l.position));
        } else {
            const glm::dvec3 delta = glm::dvec3(l.position) - p;
            const double d = glm::length(delta);
            to_light = delta / d;
            att = 1 / (l.attenuation.x + l.attenuation.y * d + l.attenuation.z * d * d);
        }
        const double n_dot_l = glm::dot(n, to_light);
        const glm::dvec3 r = 2 * n_dot_l * n - to_light;
        const double r_dot_v = std::max(glm::dot(r, v), 0.0);
        const double power = m.shininess == 0 ? 1 : std::pow(r_dot_v, m.shininess);
        colour += m.ka * l.ambient + att * (m.kd * l.diffuse * std::max(n_dot_l, 0.0) + m.ks * l.specular * power);
    }
    return colour;
}

// Dyadic values, exact in float, so that the only rounding is the model's own.
Material test_material(double shininess)
{
    Material m;
    m.ke = {0.0625, 0, 0, 0};
    m.ka = {0.25, 0.5, 0.125, 0};
    m.kd = {0.5, 0.25, 0.75, 1};
    m.ks = {0.25, 0.5, 0.5, 0};
    m.shininess = shininess;
    return m;
}

Light point_light(glm::dvec3 at, glm::dvec3 attenuation = {1, 0, 0})
{
    Light l;
    l.position = glm::dvec4(at, 1);
    l.ambient = {0.5, 0.25, 0, 0};
    l.diffuse = {1, 0.5, 0.25, 1};
    l.specular = {1, 1, 0.5, 0};
    l.attenuation = attenuation;
    return l;
}

constexpr double kExact = 1e-12; // inputs exact in float: only double rounding
constexpr double kFloatDirection = 1e-7; // a directional light's unit vector is stored as float

#define EXPECT_COLOUR_NEAR(actual, expected, tolerance)                                    \
    do {                                                                                   \
        const glm::dvec4 a_ = (actual), e_ = (expected);                                   \
        for (int c_ = 0; c_ < 4; ++c_)                                                     \
            EXPECT_NEAR(a_[c_], e_[c_], tolerance) << "channel " << c_;                    \
    } while (0)

// Light at the eye, surface facing it at distance 2, attenuation (1, 0.5, 0.25):
// d = 2, att = 1 / (1 + 1 + 1) = 1/3, N.L = 1, R.V = 1, so per channel
// colour = Ke + Ka La + (Kd Ld + Ks Ls) / 3; red: 0.0625 + 0.125 + (0.5 + 0.25) / 3 = 0.4375.
TEST(Model, PointLightWithAttenuationByHand)
{
    const Light l = point_light({0, 0, 0}, {1, 0.5, 0.25});
    const ShadingInputs in = inputs_for(test_material(32), {l});
    const glm::dvec4 c = reference_at(in, {0, 0, -2}, {0, 0, 1});
    EXPECT_NEAR(c.x, 0.4375, kExact);
    EXPECT_NEAR(c.y, 0.125 + (0.125 + 0.5) / 3, kExact);   // 0 + 0.5*0.25 + (0.25*0.5 + 0.5*1)/3
    EXPECT_NEAR(c.z, 0.0 + (0.1875 + 0.25) / 3, kExact);    // 0.125*0 + (0.75*0.25 + 0.5*0.5)/3
    EXPECT_NEAR(c.w, 1.0 / 3, kExact);                        // Kd.a Ld.a / 3
    // The ambient term is not attenuated: with the light 10x farther only it remains (almost).
    const glm::dvec4 far = reference_at(inputs_for(test_material(32), {point_light({0, 0, 0}, {0, 0, 1})}),
                                        {0, 0, -1000}, {0, 0, 1});
    EXPECT_NEAR(far.x, 0.0625 + 0.125 + 0.75e-6, kExact);
}

// Directional light along +Z (towards the light), normal (0, 1, 1)/sqrt(2): N.L = 1/sqrt(2),
// R = (0, 1, 0), V = (0, 0, 1), R.V = 0: no specular for shininess > 0, and exactly
// Ks Ls for shininess 0 (max(R.V, 0)^0 = 1).
TEST(Model, DirectionalLightAndShininessZeroByHand)
{
    Light l = point_light({0, 0, 5});
    l.position.w = 0; // direction (0, 0, 1)
    l.ambient = glm::dvec4(0);
    Material m = test_material(16);
    m.ke = m.ka = glm::dvec4(0);
    const glm::dvec3 p(0, 0, -2), n(0, 1, 1);
    const glm::dvec4 c = reference_at(inputs_for(m, {l}), p, n);
    EXPECT_NEAR(c.x, 0.5 / std::sqrt(2.0), kFloatDirection);
    EXPECT_NEAR(c.z, 0.75 * 0.25 / std::sqrt(2.0), kFloatDirection);
    m.shininess = 0;
    const glm::dvec4 c0 = reference_at(inputs_for(m, {l}), p, n);
    EXPECT_NEAR(c0.x, 0.5 / std::sqrt(2.0) + 0.25 * 1, kFloatDirection);
    EXPECT_NEAR(c0.y, 0.25 * 0.5 / std::sqrt(2.0) + 0.5 * 1, kFloatDirection);
    EXPECT_COLOUR_NEAR(c0, hand_model(m, {l}, p, n), kFloatDirection);
}

// The specular term is not gated by N.L (the classic GLSL shaders): a light grazing from
// below the surface, N.L = -0.0995 < 0, still reflects towards the eye with R.V = 0.517.
TEST(Model, SpecularIsNotGatedByNDotL)
{
    const glm::dvec3 p(0, -3, -4), n(0, 0, 1); // V = (0, 0.6, 0.8)
    const Light l = point_light(p + glm::dvec3(0, -5, -0.5));
    Material m = test_material(2);
    m.ke = m.ka = glm::dvec4(0);
    const glm::dvec3 to_light = glm::normalize(glm::dvec3(0, -5, -0.5));
    const double n_dot_l = to_light.z;
    const double r_dot_v = -to_light.y * 0.6 + to_light.z * 0.8; // R = (0, -Ly, Lz)
    ASSERT_LT(n_dot_l, 0);
    ASSERT_NEAR(r_dot_v, 0.5174, 1e-4);
    const glm::dvec4 c = reference_at(inputs_for(m, {l}), p, n);
    EXPECT_NEAR(c.x, 0.25 * 1 * r_dot_v * r_dot_v, kExact); // Ks Ls (R.V)^2, no diffuse
    EXPECT_NEAR(c.y, 0.5 * 1 * r_dot_v * r_dot_v, kExact);
    EXPECT_NEAR(c.w, 0.0, kExact);                          // Kd.a Ld.a N.L clamped to 0
    EXPECT_GT(c.x, 0.05);
}

// A light behind the surface: N.L = -1 and R.V = -1: only Ke and the ambient term remain,
// except that shininess 0 makes the specular factor 1 even there (the documented 0^0).
TEST(Model, LightBehindTheSurfaceLeavesEmissiveAndAmbient)
{
    const glm::dvec3 p(0, 0, -2), n(0, 0, 1);
    const Light l = point_light({0, 0, -5});
    Material m = test_material(32);
    const glm::dvec4 c = reference_at(inputs_for(m, {l}), p, n);
    EXPECT_COLOUR_NEAR(c, m.ke + m.ka * l.ambient, kExact);
    m.shininess = 0;
    const glm::dvec4 c0 = reference_at(inputs_for(m, {l}), p, n);
    EXPECT_COLOUR_NEAR(c0, m.ke + m.ka * l.ambient + m.ks * l.specular, kExact);
}

// General positions and normals, several lights of both kinds, attenuation and
// shininess 0 to 128: the reference equals the model written out here. (The directional
// light is along an axis so that its unit vector is exact in float.)
TEST(Model, MatchesThePlainDoubleFormulaOnGeneralCases)
{
    Light directional = point_light({0, 0, 1});
    directional.position.w = 0;
    const std::vector<Light> lights = {point_light({2, 2, 0}), point_light({-1.5, 0.5, -1}, {0.5, 0.25, 0.125}),
                                       directional};
    const glm::dvec3 points[][2] = {{{0.1, 0.2, -3}, {0.2, 0.4, 1}},
                                    {{-0.5, 0.3, -2.5}, {-0.7, 0.1, 0.7}},
                                    {{0.8, -0.6, -4}, {0.3, -0.9, 0.2}}};
    for (double shininess : {0.0, 1.0, 8.0, 32.0, 128.0}) {
        const Material m = test_material(shininess);
        const ShadingInputs in = inputs_for(m, lights);
        for (const auto& pn : points) {
            SCOPED_TRACE(testing::Message() << "shininess " << shininess << " at " << pn[0].x << " " << pn[0].y);
            EXPECT_COLOUR_NEAR(reference_at(in, pn[0], pn[1]), hand_model(m, lights, pn[0], pn[1]), 1e-11);
        }
    }
}

// --- The kernel against the double reference on an analytic sphere ---------------------

// A G-buffer seen through a 45-degree camera: the unit sphere at (0.1, -0.05, -3), each
// pixel's position the exact ray intersection and its normal the exact unit normal
// (rounded to float once). Pixels the sphere misses are uncovered.
GBuffer analytic_sphere_gbuffer(int w, int h, uint32_t material = 0)
{
    GBuffer g;
    g.allocate(w, h, false, size_t(1) << 30);
    const glm::dvec3 centre(0.1, -0.05, -3);
    const double t = std::tan(glm::radians(45.0) / 2);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const glm::dvec3 d = glm::normalize(
                glm::dvec3(((x + 0.5) / w * 2 - 1) * t * w / h, (1 - (y + 0.5) / h * 2) * t, -1));
            const double along = glm::dot(centre, d), off2 = glm::dot(centre, centre) - along * along;
            if (off2 >= 1)
                continue;
            const glm::dvec3 p = (along - std::sqrt(1 - off2)) * d, n = p - centre;
            const size_t i = g.index(x, y);
            g.px[i] = float(p.x), g.py[i] = float(p.y), g.pz[i] = float(p.z);
            g.nx[i] = float(n.x), g.ny[i] = float(n.y), g.nz[i] = float(n.z);
            g.material[i] = material;
        }
    return g;
}

std::vector<Light> light_set(int k)
{
    Light directional = point_light({0.3, 0.5, 1});
    directional.position.w = 0;
    switch (k) {
    case 0: return {point_light({2, 2, 0})};                          // above right, at the eye plane
    case 1: return {point_light({0, 0, 0})};                          // at the eye: the highlight faces it
    case 2: return {point_light({-1.5, 0.5, -1.5}, {1, 0.1, 0.05})}; // close, grazing, attenuated
    case 3: return {directional};
    default: return {point_light({2, 2, 0}), point_light({0, 0, 0}), point_light({-1.5, 0.5, -1.5}, {1, 0.1, 0.05}),
                     directional};
    }
}
const char* const kLightSetNames[] = {"point (2,2,0)", "point at the eye", "point (-1.5,0.5,-1.5) attenuated",
                                      "directional (0.3,0.5,1)", "all four"};

ErrorReport kernel_error(const GBuffer& g, const ShadingInputs& in, Image* out = nullptr)
{
    PixelShader shader(test::runtime());
    Image image;
    image.format = PixelFormat::Float;
    shader.shade(g, in, image);
    ReferenceImage ref = reference_shade_pixels(g, in);
    ErrorReport e = compare_to_reference(image, ref, g);
    if (out != nullptr)
        *out = std::move(image);
    return e;
}

// The stable specular power keeps the float kernel within 1e-5 of the double reference
// for shininess up to 128 (the issue quotes 2.2e-5 for the textbook pow(max(R.V,0), n) at
// 128; that figure is printed for comparison, not asserted).
TEST(KernelVsReference, AnalyticSphereWithin1e5ForShininess8To128)
{
    const GBuffer g = analytic_sphere_gbuffer(256, 192);
    size_t covered = 0;
    for (size_t i = 0; i < g.plane_size(); ++i)
        covered += g.covered(i);
    ASSERT_GT(covered, 8000u);
    for (double shininess : {8.0, 32.0, 128.0}) {
        double worst = 0, worst_naive = 0, worst_rmse = 0;
        for (int k = 0; k < 5; ++k) {
            SCOPED_TRACE(testing::Message() << "shininess " << shininess << ", lights: " << kLightSetNames[k]);
            Material m = test_material(shininess);
            m.kd = {0.6, 0.5, 0.4, 1};
            m.ks = {0.5, 0.5, 0.5, 0};
            ShadingInputs in = inputs_for(m, light_set(k));
            const ErrorReport e = kernel_error(g, in);
            EXPECT_EQ(e.samples, covered);
            EXPECT_EQ(e.non_finite, 0u);
            EXPECT_LT(e.max_abs, 1e-5) << "worst pixel (" << e.worst_x << ", " << e.worst_y << "): kernel "
                                       << e.worst_kernel << ", reference " << e.worst_reference;
            std::cout << "[ kernel vs reference ] shininess " << std::setw(3) << shininess << ", "
                      << std::setw(34) << std::left << kLightSetNames[k] << std::right << ": max_abs "
                      << std::scientific << std::setprecision(2) << e.max_abs << ", rmse " << e.rmse;
            if (shininess == 128) { // the textbook formula, for comparison
                in.power = PowerFormula::Naive;
                const double naive = kernel_error(g, in).max_abs;
                worst_naive = std::max(worst_naive, naive);
                std::cout << " (naive pow: max_abs " << naive << ")";
            }
            std::cout << std::defaultfloat << std::setprecision(6) << "\n";
            worst = std::max(worst, e.max_abs);
            worst_rmse = std::max(worst_rmse, e.rmse);
        }
        std::ostringstream key, value;
        key << "max_abs_shininess_" << shininess;
        value << worst << " (rmse " << worst_rmse << ")";
        if (shininess == 128)
            value << ", naive pow " << worst_naive;
        RecordProperty(key.str(), value.str());
        std::cout << "[ kernel vs reference ] shininess " << shininess << ": worst max_abs " << worst
                  << " over the light sets\n";
    }
}

// RGBA8 output is round(clamp(colour, 0, 1) * 255) of the kernel's float colour, which is
// within 1e-5 of the reference: so each channel equals the rounded reference except where
// the reference lies within 1e-5 * 255 of a rounding boundary, and never differs by more
// than 1 level.
TEST(KernelVsReference, Rgba8OutputIsTheRoundedReference)
{
    const GBuffer g = analytic_sphere_gbuffer(160, 120);
    Material m = test_material(32);
    m.ka = {0.1, 0.1, 0.1, 0};
    const ShadingInputs in = inputs_for(m, light_set(4));
    PixelShader shader(test::runtime());
    Image image;
    image.format = PixelFormat::Rgba8;
    shader.shade(g, in, image);
    const ReferenceImage ref = reference_shade_pixels(g, in);
    int differ = 0, unexplained = 0;
    for (int y = 0; y < g.height; ++y)
        for (int x = 0; x < g.width; ++x) {
            const size_t i = g.index(x, y);
            const double r[4] = {ref.r[i], ref.g[i], ref.b[i], ref.a[i]};
            for (int c = 0; c < 4; ++c) {
                const double scaled = std::min(std::max(r[c], 0.0), 1.0) * 255;
                const int expected = static_cast<int>(std::lround(scaled));
                const int got = static_cast<int>((image.rgba8[i] >> (8 * c)) & 0xFF);
                if (got == expected)
                    continue;
                ++differ;
                const double to_boundary = std::fabs(scaled - std::floor(scaled) - 0.5);
                unexplained += std::abs(got - expected) > 1 || to_boundary > 1e-5 * 255;
            }
        }
    std::cout << "[ rgba8 ] " << differ << " channels differ from the rounded reference by 1 level\n";
    EXPECT_EQ(unexplained, 0);
}

// Uncovered pixels get the background exactly; a covered pixel with a non-finite
// position is counted invalid and gets the background too.
TEST(KernelVsReference, BackgroundAndInvalidPixels)
{
    GBuffer g = analytic_sphere_gbuffer(64, 48);
    const size_t bad = g.index(32, 24);
    ASSERT_TRUE(g.covered(bad));
    g.px[bad] = std::nanf("");
    Scene s;
    s.image.background = {0.25, 0.5, 0.75, 1};
    s.materials = {test_material(8)};
    s.lights = light_set(0);
    const ShadingInputs in = make_shading_inputs(s, glm::dmat4(1));
    PixelShader shader(test::runtime());
    Image image;
    image.format = PixelFormat::Float;
    const ShadeStats stats = shader.shade(g, in, image);
    EXPECT_EQ(stats.pixels_invalid, 1u);
    for (size_t i : {bad, g.index(0, 0), g.index(63, 47)}) {
        EXPECT_EQ(image.r[i], 0.25f);
        EXPECT_EQ(image.g[i], 0.5f);
        EXPECT_EQ(image.b[i], 0.75f);
        EXPECT_EQ(image.a[i], 1.0f);
    }
}

// --- The coverage index ----------------------------------------------------------------

// Shading with the rasterizer's coverage index gives the image shade() gives when it
// indexes the material plane itself, byte for byte: RGBA8 and float, with light lists (the
// tile bounds come from the listed chunks) and without, on a frame that covers part of
// its chunks with two materials. An index naming a material the scene lacks is refused
// with the pixel that has it.
TEST(CoverageIndex, RasterizerIndexShadesLikeTheMaterialPlane)
{
    // Two quads at different depths, partly overlapping, one material each.
    RasterMesh mesh;
    auto quad = [&](glm::vec3 lo, glm::vec3 hi, uint32_t material) {
        const uint32_t base = static_cast<uint32_t>(mesh.positions.size());
        for (glm::vec3 p : {lo, glm::vec3(hi.x, lo.y, lo.z), hi, glm::vec3(lo.x, hi.y, hi.z)}) {
            mesh.positions.push_back(p);
            mesh.normals.emplace_back(0.2f, 0.1f, 1.0f);
            mesh.uvs.emplace_back(0.0f, 0.0f);
        }
        for (uint32_t i : {0u, 1u, 2u, 0u, 2u, 3u})
            mesh.indices.push_back(base + i);
        for (int t = 0; t < 2; ++t) {
            mesh.triangle_material.push_back(material);
            mesh.triangle_cull_back.push_back(0);
        }
    };
    quad({-1.5f, -0.8f, -3.0f}, {0.3f, 0.9f, -3.4f}, 0);
    quad({-0.2f, -1.2f, -2.5f}, {1.1f, 0.2f, -2.5f}, 1);
    GBuffer g;
    g.allocate(203, 117, false, size_t(1) << 30);
    CoverageIndex index;
    rasterize(mesh, glm::perspective(glm::radians(45.0), 203.0 / 117.0, 0.1, 100.0), g, 2, nullptr, &index);
    size_t empty_chunks = 0;
    for (uint8_t c : index.covered)
        empty_chunks += c == 0;
    ASSERT_GT(empty_chunks, index.covered.size() / 5) << "the frame should leave chunks uncovered";
    ASSERT_GT(index.pixels_covered, g.plane_size() / 5);

    Scene s;
    s.image.background = {0.25, 0.5, 0.75, 1};
    s.materials = {test_material(8), test_material(64)};
    s.materials[1].kd = {0.2, 0.7, 0.3, 1};
    s.lights = {point_light({0, 0, 0}, {1, 0.1, 0.05}), point_light({-1, 1, -2}), point_light({1, -1, -2})};
    for (Light& l : s.lights)
        l.range = 2.0;
    PixelShader shader(test::runtime());
    for (int lists : {1, 0})
        for (PixelFormat format : {PixelFormat::Rgba8, PixelFormat::Float}) {
            SCOPED_TRACE(testing::Message() << "light lists " << lists << ", float " << (format == PixelFormat::Float));
            ShadeOptions options;
            options.light_lists = lists;
            const ShadingInputs in = make_shading_inputs(s, glm::dmat4(1));
            Image with, without;
            with.format = without.format = format;
            const ShadeStats a = shader.shade(g, in, with, &index, options);
            const ShadeStats b = shader.shade(g, in, without, nullptr, options);
            EXPECT_EQ(a.pixels_covered, b.pixels_covered);
            EXPECT_EQ(a.chunks, b.chunks);
            EXPECT_EQ(a.light_pairs, b.light_pairs);
            EXPECT_EQ(with.rgba8, without.rgba8);
            EXPECT_EQ(with.r, without.r);
            EXPECT_EQ(with.g, without.g);
            EXPECT_EQ(with.b, without.b);
            EXPECT_EQ(with.a, without.a);
            if (format == PixelFormat::Float) {
                EXPECT_EQ(with.r[g.index(0, 0)], 0.25f) << "an uncovered chunk gets the background";
                EXPECT_EQ(with.b[g.index(g.stride - 1, g.height - 1)], 0.75f);
            }
        }

    // One material fewer than the G-buffer uses: refused, with a pixel of material 1.
    s.materials.pop_back();
    const ShadingInputs one = make_shading_inputs(s, glm::dmat4(1));
    Image out;
    try {
        shader.shade(g, one, out, &index);
        ADD_FAILURE() << "expected an InputError";
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("material 1, expected an index below the scene's 1 materials"),
                  std::string::npos)
            << e.what();
    }
}

// --- View-space and world-space shading -------------------------------------------------

// The same scene (a sphere off-centre, a camera off-axis, a world-space point light with
// attenuation and a view-space directional light) rendered with shading.space view and
// world: on the pixels both cover, float colours agree within 1e-5; coverage may differ
// only where a pixel centre lies within float rounding of an edge (at most 0.1 % of the
// pixels); RGBA8 images are identical except at most 0.1 % of the channels by 1 level.
TEST(ShadingSpace, ViewAndWorldSpaceAgreeToFloatRounding)
{
    const auto dir = test::temp_dir();
    const auto mesh = write_obj(make_uv_sphere(24, 48), dir / "sphere.obj");
    Scene scene;
    scene.image.width = 160;
    scene.image.height = 120;
    Camera cam;
    cam.eye = {1.5, 1.0, 3.5};
    cam.target = {0.2, 0.1, 0};
    scene.camera = cam;
    Light world_light = point_light({2, 3, 2}, {1, 0.05, 0.02});
    world_light.space = Space::World;
    Light view_light = point_light({-0.4, 0.3, 1});
    view_light.position.w = 0;
    scene.lights = {world_light, view_light};
    scene.materials = {test_material(48)};
    Object o;
    o.mesh = mesh;
    o.transform.translate = {0.3, 0.1, -0.2};
    o.transform.rotate_axis = {1, 1, 0};
    o.transform.rotate_deg = 25;
    scene.objects = {o};

    Renderer renderer;
    auto render = [&](Space space, PixelFormat format) {
        Scene s = scene;
        s.shading.space = space;
        RenderRequest request;
        request.format = format;
        RenderReport report;
        return renderer.render(s, request, report);
    };
    const Image view = render(Space::View, PixelFormat::Float), world = render(Space::World, PixelFormat::Float);
    ASSERT_EQ(view.width, world.width);
    const Image view8 = render(Space::View, PixelFormat::Rgba8), world8 = render(Space::World, PixelFormat::Rgba8);
    const float bg[4] = {0, 0, 0, 1};
    double max_diff = 0;
    int coverage_differs = 0, both = 0, levels_differ = 0, levels_over_one = 0;
    for (int y = 0; y < view.height; ++y)
        for (int x = 0; x < view.width; ++x) {
            const size_t i = view.index(x, y);
            const float a[4] = {view.r[i], view.g[i], view.b[i], view.a[i]};
            const float b[4] = {world.r[i], world.g[i], world.b[i], world.a[i]};
            const bool in_a = !std::equal(a, a + 4, bg), in_b = !std::equal(b, b + 4, bg);
            if (in_a != in_b) {
                ++coverage_differs;
                continue;
            }
            both += in_a;
            for (int c = 0; c < 4; ++c) {
                max_diff = std::max(max_diff, double(std::fabs(a[c] - b[c])));
                const int la = (view8.rgba8[i] >> (8 * c)) & 0xFF, lb = (world8.rgba8[i] >> (8 * c)) & 0xFF;
                levels_differ += la != lb;
                levels_over_one += std::abs(la - lb) > 1;
            }
        }
    std::cout << "[ spaces ] " << both << " pixels shaded in both: max |view - world| " << max_diff
              << ", coverage differs at " << coverage_differs << " pixels, RGBA8 differs at " << levels_differ
              << " channels\n";
    EXPECT_GT(both, 3000);
    EXPECT_LT(max_diff, 1e-5);
    EXPECT_LE(coverage_differs, view.width * view.height / 1000);
    EXPECT_LE(levels_differ, both * 4 / 1000);
    EXPECT_EQ(levels_over_one, 0);
}

} // namespace
} // namespace clshade
