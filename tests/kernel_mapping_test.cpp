// Surface mapping in the per-pixel kernel (kernels/surface_mapping.h): each technique on a
// plane whose result is known in closed form (derived by hand below, or marched in double
// here), every technique against the double reference (host/reference/mapping_reference.h)
// on brick maps with materials mixed within a chunk, and the variants: a scene without
// mapping builds the kernel it always built.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>

#include <nlohmann/json.hpp>

#include "host/model/kernel_variant.h"
#include "host/reference/reference.h"
#include "host/shade/pixel_shader.h"
#include "host/texture/texture.h"
#include "tests/test_support.h"

namespace clshade {
namespace {

constexpr double kPi = 3.14159265358979323846;

using Images = std::vector<std::pair<std::filesystem::path, TextureImage>>;
using Texel = std::function<glm::dvec4(double u, double v)>;

// A float image (as from an EXR) whose texel (i, j) holds f at its centre
// ((i + 1/2) / w, (j + 1/2) / h); row 0 is v = 0.
TextureImage float_image(int w, int h, const Texel& f)
{
    TextureImage t;
    t.width = w, t.height = h;
    t.rgba.resize(static_cast<size_t>(w) * h * 4);
    for (int j = 0; j < h; ++j)
        for (int i = 0; i < w; ++i) {
            const glm::dvec4 c = f((i + 0.5) / w, (j + 0.5) / h);
            for (int k = 0; k < 4; ++k)
                t.rgba[4 * (static_cast<size_t>(j) * w + i) + k] = static_cast<float>(c[k]);
        }
    return t;
}

// A texture whose colour is its own coordinate: linear filtering reproduces (u, v) exactly
// (up to float rounding) anywhere at least half a texel inside the edges, so a material
// in "replace" mode with it as base_map shows the coordinate it sampled.
TextureImage coordinate_image() { return float_image(64, 64, [](double u, double v) { return glm::dvec4(u, v, 0, 1); }); }

// A plane facing +z (normal (0, 0, 1)), tangent t (xyz, w) at every pixel; position
// ((2s - 1) * 1.5, (1 - 2r), -2) and uv (0.3 + 0.4 s, 0.3 + 0.4 (1 - r)) for the pixel's
// fractions s, r across the image: the eye at the origin sees each pixel from its own
// angle.
GBuffer plane(int w, int h, const glm::vec4& tangent, const glm::vec3& normal = {0, 0, 1})
{
    GBuffer g;
    g.allocate(w, h, false, size_t(1) << 30, true);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const size_t i = g.index(x, y);
            const double s = (x + 0.5) / w, r = (y + 0.5) / h;
            g.px[i] = static_cast<float>((2 * s - 1) * 1.5);
            g.py[i] = static_cast<float>(1 - 2 * r);
            g.pz[i] = -2;
            g.nx[i] = normal.x, g.ny[i] = normal.y, g.nz[i] = normal.z;
            g.u[i] = static_cast<float>(0.3 + 0.4 * s);
            g.v[i] = static_cast<float>(0.3 + 0.4 * (1 - r));
            g.tx[i] = tangent.x, g.ty[i] = tangent.y, g.tz[i] = tangent.z, g.tw[i] = tangent.w;
            g.material[i] = 0;
        }
    return g;
}

// The inputs of a scene with `materials` (JSON) and one light, textures bound to `images`.
ShadingInputs mapping_inputs(const std::string& materials, const std::string& lights, const Images& images,
                             Precision precision = Precision::Precise)
{
    Scene scene = parse_scene(nlohmann::json::parse(R"({"objects": [{"mesh": "m.obj"}], "lights": )" + lights +
                                                    R"(, "materials": )" + materials + "}"),
                              "scene.json", "/t");
    scene.shading.precision = precision;
    ShadingInputs in = make_shading_inputs(scene, glm::dmat4(1));
    in.textures = bind_scene_textures(scene, images);
    return in;
}

Image shade_mapped(const GBuffer& g, const ShadingInputs& in, std::string* variant = nullptr)
{
    PixelShader shader(test::runtime());
    Image image;
    image.format = PixelFormat::Float;
    const ShadeStats stats = shader.shade(g, in, image);
    if (variant != nullptr)
        *variant = stats.variant;
    return image;
}

// The shaded normal N' per pixel, read back through the lighting: a material with Kd = 1
// and nothing else, lit by one directional light along +axis and then -axis, has red
// max(N'.L, 0), so N'[axis] = red(+axis) - red(-axis).
std::vector<glm::dvec3> shaded_normals(const GBuffer& g, const std::string& material_fields, const Images& images)
{
    const std::string material = R"([{"name": "m", "Ke": [0, 0, 0, 1], "Ka": [0, 0, 0, 0], "Kd": [1, 1, 1, 0],
                                      "Ks": [0, 0, 0, 0], )" + material_fields + "}]";
    std::vector<glm::dvec3> n(g.plane_size(), glm::dvec3(0));
    for (int axis = 0; axis < 3; ++axis)
        for (int sign : {1, -1}) {
            glm::dvec3 d(0);
            d[axis] = sign;
            const std::string light = "[{\"position\": [" + std::to_string(d.x) + ", " + std::to_string(d.y) + ", " +
                                      std::to_string(d.z) +
                                      R"(, 0], "ambient": [0, 0, 0, 0], "diffuse": [1, 1, 1, 0], "specular": [0, 0, 0, 0]}])";
            const Image image = shade_mapped(g, mapping_inputs(material, light, images));
            for (size_t i = 0; i < n.size(); ++i)
                n[i][axis] += sign * static_cast<double>(image.r[i]);
        }
    return n;
}

// The uv' each pixel sampled: the material shows its coordinate texture unlit.
std::vector<glm::dvec2> shifted_uvs(const GBuffer& g, const std::string& material_fields, const Images& images,
                                    std::string* variant = nullptr)
{
    const std::string material = R"([{"name": "m", "base_map": "coord.exr", "texture_mode": "replace",
                                      "wrap": "clamp", )" + material_fields + "}]";
    const Image image = shade_mapped(g, mapping_inputs(material, R"([{"position": [0, 0, 1, 0]}])", images), variant);
    std::vector<glm::dvec2> uv(g.plane_size());
    for (size_t i = 0; i < uv.size(); ++i)
        uv[i] = glm::dvec2(image.r[i], image.g[i]);
    return uv;
}

// ---- Normal mapping ------------------------------------------------------------------

TEST(MappingKernel, NormalMapWithAConstantColourGivesTheHandComputedNormal)
{
    // Normal-map colour c = (0.75, 0.25, 0.9): n_ts = 2c - 1 = (0.5, -0.5, 0.8). Frame:
    // N = (0, 0, 1); the interpolated tangent (2, 0, 1) is not orthogonal to N: T is its
    // projection (1, 0, 0); w = -1: B = -cross(N, T) = (0, -1, 0).
    // N' = normalize(0.5 T - 0.5 B + 0.8 N) = (0.5, 0.5, 0.8) / sqrt(1.14).
    // With "-y": n_ts.y = +0.5, N' = (0.5, -0.5, 0.8) / sqrt(1.14).
    const Images images = {
        {"/t/n.exr", float_image(4, 4, [](double, double) { return glm::dvec4(0.75, 0.25, 0.9, 1); })}};
    const GBuffer g = plane(48, 32, {2, 0, 1, -1});
    const double k = 1 / std::sqrt(1.14);
    for (bool flip : {false, true}) {
        const std::string fields = std::string(R"("normal_map": "n.exr", "mapping": "normal")") +
                                   (flip ? R"(, "normal_map_y": "-y")" : "");
        const std::vector<glm::dvec3> n = shaded_normals(g, fields, images);
        const glm::dvec3 expected(0.5 * k, (flip ? -0.5 : 0.5) * k, 0.8 * k);
        for (size_t i = 0; i < n.size(); ++i)
            if (g.covered(i)) {
                ASSERT_NEAR(n[i].x, expected.x, 1e-5) << i << (flip ? " -y" : " +y");
                ASSERT_NEAR(n[i].y, expected.y, 1e-5) << i;
                ASSERT_NEAR(n[i].z, expected.z, 1e-5) << i;
            }
    }
}

// ---- Bump mapping --------------------------------------------------------------------

TEST(MappingKernel, BumpOnALinearHeightGivesTheAnalyticNormal)
{
    // h(u, v) = a u + b v + c: bilinear filtering reproduces a linear function exactly, so
    // the central differences are hu = a, hv = b at every pixel. With bump_multiplier m:
    // n_ts = (-m a, -m b, 1), and in the frame T = (1, 0, 0), B = (0, 1, 0) (w = +1),
    // N = (0, 0, 1): N' = (-m a, -m b, 1) / sqrt(1 + m^2 (a^2 + b^2)).
    const double a = 0.3, b = -0.2, c = 0.4, m = 2;
    const Images images = {
        {"/t/h.exr", float_image(16, 16, [&](double u, double v) { return glm::dvec4(a * u + b * v + c, 0, 0, 1); })}};
    const GBuffer g = plane(40, 24, {1, 0, 0, 1});
    const std::vector<glm::dvec3> n = shaded_normals(
        g, R"("height_map": "h.exr", "mapping": "bump", "bump_multiplier": 2, "wrap": "clamp")", images);
    const double len = std::sqrt(1 + m * m * (a * a + b * b));
    for (size_t i = 0; i < n.size(); ++i)
        if (g.covered(i)) {
            ASSERT_NEAR(n[i].x, -m * a / len, 1e-5) << i;
            ASSERT_NEAR(n[i].y, -m * b / len, 1e-5) << i;
            ASSERT_NEAR(n[i].z, 1 / len, 1e-5) << i;
        }
}

// ---- Parallax, occlusion and relief: the shifted coordinates --------------------------

// V_ts of the plane's pixel i (frame T = x, B = y, N = z; the eye at the origin).
glm::dvec3 view_in_tangent_space(const GBuffer& g, size_t i)
{
    return glm::normalize(-glm::dvec3(g.px[i], g.py[i], g.pz[i]));
}

TEST(MappingKernel, ParallaxMatchesTheClosedForm)
{
    // Constant height h = 0.9: uv' = uv + s (h - 0.5) V_ts.xy with s = height_scale = 0.1.
    const Images images = {{"/t/coord.exr", coordinate_image()},
                           {"/t/h.exr", float_image(8, 8, [](double, double) { return glm::dvec4(0.9, 0, 0, 1); })}};
    const GBuffer g = plane(40, 24, {1, 0, 0, 1});
    std::string variant;
    const std::vector<glm::dvec2> uv =
        shifted_uvs(g, R"("height_map": "h.exr", "mapping": "parallax", "height_scale": 0.1)", images, &variant);
    EXPECT_NE(variant.find("-DCLS_MAP_PARALLAX"), std::string::npos) << variant;
    for (size_t i = 0; i < uv.size(); ++i)
        if (g.covered(i)) {
            const glm::dvec3 v = view_in_tangent_space(g, i);
            const glm::dvec2 expected = glm::dvec2(g.u[i], g.v[i]) + 0.1 * (0.9 - 0.5) * glm::dvec2(v.x, v.y);
            ASSERT_NEAR(uv[i].x, expected.x, 1e-5) << i;
            ASSERT_NEAR(uv[i].y, expected.y, 1e-5) << i;
        }
}

// A smooth height field, h in [0.2, 0.8].
double smooth_height(double u, double v) { return 0.5 + 0.3 * std::sin(2 * kPi * 2 * u) * std::cos(2 * kPi * 1.5 * v); }

// The layers of the search for |V_ts.z| = z (the specification's formula, computed here
// on its own): max(1, round(mix(layers, ceil(layers / 4), z))).
double layer_count(int layers, double z)
{
    const double quarter = std::ceil(layers / 4.0);
    return std::max(1.0, std::round(layers + (quarter - layers) * z));
}

// Where the ray uv - s P, s in [0, 1], first meets the depth 1 - h: a fine march in double.
double marched_depth(const glm::dvec2& uv, const glm::dvec2& P)
{
    constexpr int kSteps = 20000;
    for (int k = 0; k <= kSteps; ++k) {
        const double s = static_cast<double>(k) / kSteps;
        const glm::dvec2 at = uv - s * P;
        if (1 - smooth_height(at.x, at.y) <= s)
            return s;
    }
    return 1;
}

// Runs `mapping` on the smooth height field and checks the depth along the ray at which
// each pixel's uv' lies against the march: within one layer (1/n).
void expect_within_one_layer(const char* mapping)
{
    const double scale = 0.12;
    const int layers = 16;
    const Images images = {{"/t/coord.exr", coordinate_image()},
                           {"/t/h.exr", float_image(256, 256, [](double u, double v) {
                                return glm::dvec4(smooth_height(u, v), 0, 0, 1);
                            })}};
    const GBuffer g = plane(48, 32, {1, 0, 0, 1});
    const std::string fields = std::string(R"("height_map": "h.exr", "height_scale": 0.12, "layers": 16, "mapping": ")") +
                               mapping + "\"";
    const std::vector<glm::dvec2> uv = shifted_uvs(g, fields, images);
    double worst = 0;
    for (size_t i = 0; i < uv.size(); ++i) {
        if (!g.covered(i))
            continue;
        const glm::dvec3 v = view_in_tangent_space(g, i);
        const glm::dvec2 P = glm::dvec2(v.x, v.y) / std::max(v.z, 1e-3) * scale;
        const glm::dvec2 start(g.u[i], g.v[i]);
        // uv' lies on the ray: uv' = uv - s P.
        const double s = glm::dot(start - uv[i], P) / glm::dot(P, P);
        const glm::dvec2 off_ray = start - s * P - uv[i];
        ASSERT_LT(glm::length(off_ray), 1e-5) << mapping << " pixel " << i;
        const double n = layer_count(layers, std::fabs(v.z));
        const double error = std::fabs(s - marched_depth(start, P));
        worst = std::max(worst, error * n);
        ASSERT_LE(error, 1 / n + 1e-5) << mapping << " pixel " << i << " n " << n;
    }
    std::printf("%s: largest depth error %.3g layers\n", mapping, worst);
}

TEST(MappingKernel, ReliefMeetsTheHeightFieldWithinOneLayerOfAFineMarch) { expect_within_one_layer("relief"); }

TEST(MappingKernel, OcclusionMeetsTheHeightFieldWithinOneLayerOfAFineMarch) { expect_within_one_layer("occlusion"); }

// ---- Every technique against the double reference ------------------------------------

// A brick wall: 4 rows of bricks, each row shifted by half a brick, 1/16 of a brick's
// height of mortar (h = 0.1), bricks at h = 0.9 with bevelled edges; 8-bit texels.
double brick_height(double u, double v)
{
    const double rows = 4, per_row = 2;
    const double y = v * rows, row = std::floor(y);
    const double x = u * per_row + (static_cast<int>(row) % 2 ? 0.5 : 0);
    const double fx = x - std::floor(x), fy = y - row;
    const double edge = std::min({fx, 1 - fx, (fy) * 2, (1 - fy) * 2}); // distance to the mortar
    const double mortar = 0.03, bevel = 0.08;
    if (edge < mortar)
        return 0.1;
    return 0.1 + 0.8 * std::min(1.0, (edge - mortar) / bevel);
}

TextureImage eight_bit(const TextureImage& f)
{
    TextureImage t = f;
    t.eight_bit = true;
    for (float& c : t.rgba)
        c = std::round(std::clamp(c, 0.0f, 1.0f) * 255.0f) / 255.0f;
    return t;
}

// The brick height map and its normal map (central differences of the height, scaled
// by 4, encoded as 0.5 + 0.5 n).
Images brick_images()
{
    const int w = 128, h = 64;
    const TextureImage height =
        eight_bit(float_image(w, h, [](double u, double v) { return glm::dvec4(glm::dvec3(brick_height(u, v)), 1); }));
    const TextureImage normal = eight_bit(float_image(w, h, [&](double u, double v) {
        const double hu = (brick_height(u + 1.0 / w, v) - brick_height(u - 1.0 / w, v)) * w / 2;
        const double hv = (brick_height(u, v + 1.0 / h) - brick_height(u, v - 1.0 / h)) * h / 2;
        const glm::dvec3 n = glm::normalize(glm::dvec3(-hu / 4, -hv / 4, 1));
        return glm::dvec4(0.5 + 0.5 * n, 1);
    }));
    TextureImage base = eight_bit(float_image(32, 16, [](double u, double v) {
        return glm::dvec4(0.6 + 0.3 * std::sin(9 * u), 0.3 + 0.2 * std::cos(7 * v), 0.2, 1);
    }));
    return {{"/t/h.png", height}, {"/t/n.png", normal}, {"/t/base.png", base}};
}

// One material per technique (and one without), all with a base map.
const char* const kTechniques = R"([
  {"name": "none",      "base_map": "base.png"},
  {"name": "normal",    "base_map": "base.png", "normal_map": "n.png", "mapping": "normal", "Ks": [0.6, 0.6, 0.6, 0]},
  {"name": "normal-y",  "base_map": "base.png", "normal_map": "n.png", "mapping": "normal", "normal_map_y": "-y"},
  {"name": "bump",      "base_map": "base.png", "height_map": "h.png", "mapping": "bump", "bump_multiplier": 0.25},
  {"name": "parallax",  "base_map": "base.png", "height_map": "h.png", "mapping": "parallax", "normal_map": "n.png"},
  {"name": "occlusion", "base_map": "base.png", "height_map": "h.png", "mapping": "occlusion", "normal_map": "n.png",
   "height_scale": 0.08},
  {"name": "relief",    "base_map": "base.png", "height_map": "h.png", "mapping": "relief", "layers": 24,
   "refinement": 6, "height_scale": 0.08}])";

const char* const kLights = R"([{"position": [1, 2, 1, 1], "ambient": [0.1, 0.1, 0.1, 0], "attenuation": [1, 0.1, 0.02]},
                                 {"position": [-1, 0.5, 1, 0], "diffuse": [0.3, 0.4, 0.5, 0]}])";

// A curved surface filling the image, materials in bands of 7 pixels (lanes of one chunk
// disagree), uv over [0, 2] x [0, 1] (the maps repeat), a tangent frame that turns with
// the normal and flips handedness in the right half.
GBuffer brick_surface(int width, int height, int materials)
{
    GBuffer g;
    g.allocate(width, height, false, size_t(1) << 30, true);
    for (int y = 0; y < height; ++y)
        for (int x = 0; x < width; ++x) {
            const size_t i = g.index(x, y);
            const double s = (x + 0.5) / width, t = (y + 0.5) / height;
            const double depth = 3 + 0.3 * std::sin(5 * s) * std::cos(4 * t);
            g.px[i] = static_cast<float>((2 * s - 1) * 0.8 * depth);
            g.py[i] = static_cast<float>((1 - 2 * t) * 0.6 * depth);
            g.pz[i] = static_cast<float>(-depth);
            const glm::dvec3 n = glm::normalize(glm::dvec3(0.5 * std::sin(3 * s), 0.4 * std::cos(4 * t), 1));
            const glm::dvec3 tan = glm::normalize(glm::cross(glm::dvec3(0, 1, 0), n));
            g.nx[i] = static_cast<float>(n.x), g.ny[i] = static_cast<float>(n.y), g.nz[i] = static_cast<float>(n.z);
            g.tx[i] = static_cast<float>(tan.x), g.ty[i] = static_cast<float>(tan.y);
            g.tz[i] = static_cast<float>(tan.z), g.tw[i] = s < 0.5 ? 1.0f : -1.0f;
            g.u[i] = static_cast<float>(2 * s);
            g.v[i] = static_cast<float>(1 - t);
            g.material[i] = static_cast<uint32_t>((x / 7) % materials);
        }
    return g;
}

// Per technique (material), the share of pixels within `tolerance` of the reference and
// the largest difference.
struct TechniqueError {
    size_t pixels = 0, within = 0;
    double max_abs = 0;
};

std::vector<TechniqueError> errors_by_material(const Image& k, const ReferenceImage& r, const GBuffer& g,
                                               size_t materials, double tolerance)
{
    std::vector<TechniqueError> e(materials);
    for (size_t i = 0; i < g.plane_size(); ++i) {
        if (!r.valid[i])
            continue;
        TechniqueError& t = e[g.material[i]];
        const double d = std::max({std::fabs(k.r[i] - r.r[i]), std::fabs(k.g[i] - r.g[i]),
                                   std::fabs(k.b[i] - r.b[i]), std::fabs(k.a[i] - r.a[i])});
        ++t.pixels;
        t.within += d <= tolerance;
        t.max_abs = std::max(t.max_abs, d);
    }
    return e;
}

// Tolerances: the techniques without a search differ from the double reference by the
// float rounding of the frame and the samples: below 2e-5 (measured: 3e-6). Occlusion and
// relief decide per layer whether the ray is below the height field, and a float height
// within rounding of a layer's depth may decide the other way and move uv' by a layer:
// at least 99 % of their pixels within `tolerance` (1e-4 in float; measured: every pixel
// within 5e-5 on this surface).
void expect_techniques_match(Precision precision, double tolerance)
{
    const nlohmann::json materials = nlohmann::json::parse(kTechniques);
    const ShadingInputs in = mapping_inputs(kTechniques, kLights, brick_images(), precision);
    const GBuffer g = brick_surface(211, 97, static_cast<int>(materials.size()));
    std::string variant;
    const Image k = shade_mapped(g, in, &variant);
    for (const char* flag : {"-DCLS_MAP_NORMAL", "-DCLS_MAP_BUMP", "-DCLS_MAP_PARALLAX", "-DCLS_MAP_OCCLUSION",
                             "-DCLS_MAP_RELIEF"})
        EXPECT_NE(variant.find(flag), std::string::npos) << variant;
    const ReferenceImage r = reference_shade_pixels(g, in);
    const ErrorReport report = compare_to_reference(k, r, g);
    EXPECT_EQ(report.samples, static_cast<size_t>(211 * 97));
    EXPECT_EQ(report.non_finite, 0u);
    const std::vector<TechniqueError> e = errors_by_material(k, r, g, materials.size(), tolerance);
    for (size_t m = 0; m < materials.size(); ++m) {
        const std::string name = materials[m]["name"];
        std::printf("%-9s %5zu pixels, %.4f %% within %.0e, max_abs %.3g\n", name.c_str(), e[m].pixels,
                    100.0 * e[m].within / e[m].pixels, tolerance, e[m].max_abs);
        ASSERT_GT(e[m].pixels, 1000u);
        if (name == "occlusion" || name == "relief")
            EXPECT_GE(e[m].within, e[m].pixels * 99 / 100) << name;
        else
            EXPECT_LT(e[m].max_abs, 2e-5) << name;
    }
}

TEST(MappingKernel, EveryTechniqueMatchesTheDoubleReferenceOnBrickMaps)
{
    expect_techniques_match(Precision::Precise, 1e-4);
}

TEST(MappingKernel, DoubleLanesMatchTheReference)
{
    ASSERT_TRUE(test::runtime().device().fp64) << "the test device (PoCL) has cl_khr_fp64";
    expect_techniques_match(Precision::Double, 1e-6);
}

TEST(MappingKernel, MappedMaterialsLeaveTheOthersAlone)
{
    // The unmapped material's pixels come out with the same bytes whether or not another
    // material of the scene maps its surface (the unmapped lanes skip every mapping step).
    const Images images = brick_images();
    const std::string mapped = R"([{"name": "plain", "base_map": "base.png"},
        {"name": "relief", "base_map": "base.png", "height_map": "h.png", "mapping": "relief"}])";
    const std::string unmapped = R"([{"name": "plain", "base_map": "base.png"},
        {"name": "relief", "base_map": "base.png", "height_map": "h.png", "mapping": "none"}])";
    const GBuffer g = brick_surface(96, 40, 2);
    std::string with, without;
    const Image a = shade_mapped(g, mapping_inputs(mapped, kLights, images), &with);
    const Image b = shade_mapped(g, mapping_inputs(unmapped, kLights, images), &without);
    EXPECT_NE(with.find("-DCLS_MAP_RELIEF"), std::string::npos);
    EXPECT_EQ(without.find("CLS_MAP"), std::string::npos);
    size_t plain = 0, differ = 0;
    for (size_t i = 0; i < g.plane_size(); ++i) {
        if (!g.covered(i))
            continue;
        if (g.material[i] == 0) {
            ++plain;
            ASSERT_EQ(a.r[i], b.r[i]) << i;
            ASSERT_EQ(a.g[i], b.g[i]) << i;
            ASSERT_EQ(a.b[i], b.b[i]) << i;
            ASSERT_EQ(a.a[i], b.a[i]) << i;
        } else {
            differ += a.r[i] != b.r[i];
        }
    }
    EXPECT_GT(plain, 1000u);
    EXPECT_GT(differ, 500u); // and the relief material did change
}

// ---- Variants ------------------------------------------------------------------------

TEST(MappingVariant, SceneWithoutMappingBuildsTheKernelItAlwaysBuilt)
{
    // The option string this scene always built, derived by hand from the variant rules
    // (host/model/kernel_variant.h): specular lights and materials (no CLS_NO_SPECULAR),
    // Ke.a = 1 (no CLS_NO_EMISSIVE), an attenuated point light (no CLS_NO_ATTENUATION)
    // without a range (CLS_NO_RANGE), Kd.a = Ks.a = 0 (CLS_NO_LIGHT_ALPHA), two materials,
    // view space (CLS_EYE_ORIGIN), shininess 32, textures (not CLS_NONNEGATIVE), float
    // output, 8-bit images and no second_map.
    const char* const before = "-cl-std=CL1.2 -DCLS_NO_RANGE -DCLS_NO_LIGHT_ALPHA -DCLS_EYE_ORIGIN "
                               "-DCLS_NONZERO_SHININESS -DCLS_OUTPUT_FLOAT -DCLS_TEXTURES -DCLS_TEX_RGBA8";
    const Images images = brick_images();
    const ShadingInputs plain =
        mapping_inputs(R"([{"name": "a", "base_map": "base.png"}, {"name": "b"}])", kLights, images);
    EXPECT_EQ(variant_options(plain, true, false), before);
    // Maps named but no mapping (an MTL material with norm overridden by "mapping": "none"):
    // the same kernel, and the maps are not even loaded.
    const ShadingInputs named = mapping_inputs(
        R"([{"name": "a", "base_map": "base.png", "normal_map": "n.png", "height_map": "h.png", "mapping": "none"},
            {"name": "b"}])",
        kLights, images);
    EXPECT_EQ(variant_options(named, true, false), before);
    EXPECT_EQ(named.textures->files.size(), 1u);
    // A mapped material adds exactly its technique's flags.
    const ShadingInputs bump = mapping_inputs(
        R"([{"name": "a", "base_map": "base.png", "height_map": "h.png", "mapping": "bump"}, {"name": "b"}])", kLights,
        images);
    EXPECT_EQ(variant_options(bump, true, false), std::string(before) + " -DCLS_MAP_BUMP");
}

TEST(MappingVariant, AGBufferWithoutTangentsIsAnErrorOnlyForAMappedScene)
{
    GBuffer g;
    g.allocate(16, 4, false, size_t(1) << 30);
    for (size_t i = 0; i < g.plane_size(); ++i)
        g.material[i] = 0, g.pz[i] = -1, g.nz[i] = 1;
    const Images images = brick_images();
    EXPECT_NO_THROW(shade_mapped(g, mapping_inputs(R"([{"name": "a", "base_map": "base.png"}])", kLights, images)));
    try {
        shade_mapped(
            g, mapping_inputs(R"([{"name": "a", "height_map": "h.png", "mapping": "parallax"}])", kLights, images));
        FAIL() << "expected an error";
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("no tangent planes (T.X T.Y T.Z T.W)"), std::string::npos) << e.what();
    }
}

} // namespace
} // namespace clshade
