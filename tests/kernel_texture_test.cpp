// Textures in the per-pixel kernel against the double reference (same sampling code,
// kernels/texture_sampling.h), replace mode, the variants, and the masked two-layer scene
// through the whole pipeline.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <random>

#include <OpenImageIO/imageio.h>
#include <nlohmann/json.hpp>

#include "host/reference/reference.h"
#include "host/texture/sampling.h"
#include "host/render/renderer.h"
#include "host/shade/pixel_shader.h"
#include "host/texture/texture.h"
#include "tests/test_support.h"

namespace clshade {
namespace {

// A G-buffer of a bumpy surface in front of the camera covering `coverage` of the image
// (a centred disc), with texture coordinates running over [-1, 2] x [-0.5, 1.5] (so that
// both wrap modes matter) and `materials` materials in bands of 7 pixels (so that the
// lanes of one chunk disagree).
GBuffer textured_surface(int width, int height, int materials, double coverage = 1.0)
{
    GBuffer g;
    g.allocate(width, height, false, size_t(1) << 32);
    const double r2 = coverage >= 1 ? HUGE_VAL : coverage * width * height / 3.14159265358979;
    for (int y = 0; y < height; ++y)
        for (int x = 0; x < width; ++x) {
            const double dx = x + 0.5 - width / 2.0, dy = y + 0.5 - height / 2.0;
            if (dx * dx + dy * dy > r2)
                continue;
            const size_t i = g.index(x, y);
            const double s = (x + 0.5) / width, t = (y + 0.5) / height;
            const double depth = 3 + 0.3 * std::sin(5 * s) * std::cos(4 * t);
            g.px[i] = static_cast<float>((2 * s - 1) * 0.4 * depth);
            g.py[i] = static_cast<float>((1 - 2 * t) * 0.4 * depth);
            g.pz[i] = static_cast<float>(-depth);
            g.nx[i] = static_cast<float>(0.6 * std::sin(7 * s + 1));
            g.ny[i] = static_cast<float>(0.6 * std::cos(5 * t));
            g.nz[i] = 1.0f;
            g.u[i] = static_cast<float>(3 * s - 1);
            g.v[i] = static_cast<float>(1.5 - 2 * t);
            g.material[i] = static_cast<uint32_t>((x / 7) % materials);
        }
    return g;
}

// Random texels: bytes / 255 (an 8-bit image: the packed RGBA8 buffer) or, with
// bytes = false, floats in [0, 2) (as from an EXR: the float buffer).
TextureImage random_texture(int w, int h, unsigned seed, bool bytes = true)
{
    std::mt19937 rng(seed);
    std::uniform_int_distribution<int> byte(0, 255);
    std::uniform_real_distribution<float> real(0.0f, 2.0f);
    TextureImage t;
    t.width = w, t.height = h;
    t.eight_bit = bytes;
    t.rgba.resize(static_cast<size_t>(w) * h * 4);
    for (float& c : t.rgba)
        c = bytes ? static_cast<float>(byte(rng)) / 255.0f : real(rng);
    return t;
}

// Every combination the kernels know, one material each: both wraps and filters, a
// non-power-of-two and a power-of-two image, multiply and add, replace, no texture.
const char* const kMaterials = R"([
  {"name": "repeat-linear",  "base_map": "npot.png", "Ks": [0.5, 0.5, 0.5, 0]},
  {"name": "clamp-linear",   "base_map": "npot.png", "wrap": "clamp"},
  {"name": "repeat-nearest", "base_map": "pot.png", "filter": "nearest"},
  {"name": "clamp-nearest",  "base_map": "npot.png", "wrap": "clamp", "filter": "nearest"},
  {"name": "multiply",       "base_map": "npot.png", "second_map": "pot.png", "Ke": [0.1, 0, 0, 1]},
  {"name": "add",            "base_map": "pot.png", "second_map": "npot.png", "combine": "add"},
  {"name": "replace",        "base_map": "npot.png", "texture_mode": "replace"},
  {"name": "plain"}])";

struct TexturedScene {
    Scene scene;
    ShadingInputs inputs;
};

using Images = std::vector<std::pair<std::filesystem::path, TextureImage>>;

Images test_images(bool bytes = true)
{
    return {{"/t/npot.png", random_texture(37, 23, 1, bytes)}, {"/t/pot.png", random_texture(64, 32, 2, bytes)}};
}

TexturedScene textured_scene(const char* materials, Precision precision = Precision::Precise,
                             const Images& images = test_images())
{
    TexturedScene t;
    t.scene = parse_scene(nlohmann::json::parse(std::string(R"({"objects": [{"mesh": "m.obj"}],
        "lights": [{"position": [1, 2, 1, 1], "ambient": [0.1, 0.1, 0.1, 0], "attenuation": [1, 0.1, 0.02]},
                   {"position": [-1, 0, 1, 0], "diffuse": [0.3, 0.4, 0.5, 1]}],
        "materials": )") + materials + "}"),
                          "scene.json", "/t");
    t.scene.shading.precision = precision;
    t.inputs = make_shading_inputs(t.scene, glm::dmat4(1));
    t.inputs.textures = bind_scene_textures(t.scene, images);
    return t;
}

ErrorReport texture_kernel_error(const GBuffer& g, const ShadingInputs& inputs, std::string* variant = nullptr)
{
    PixelShader shader(test::runtime());
    Image image;
    image.format = PixelFormat::Float;
    ShadeStats stats = shader.shade(g, inputs, image);
    if (variant)
        *variant = stats.variant;
    return compare_to_reference(image, reference_shade_pixels(g, inputs), g);
}

TEST(TextureKernel, MatchesTheDoubleReferenceInEveryMode)
{
    TexturedScene t = textured_scene(kMaterials);
    const GBuffer g = textured_surface(203, 97, static_cast<int>(t.scene.materials.size()));
    std::string variant;
    ErrorReport e = texture_kernel_error(g, t.inputs, &variant);
    EXPECT_NE(variant.find("-DCLS_TEXTURES -DCLS_TEX_RGBA8 -DCLS_TEX_SECOND"), std::string::npos) << variant;
    EXPECT_EQ(e.samples, static_cast<size_t>(203 * 97));
    EXPECT_EQ(e.non_finite, 0u);
    std::printf("textured kernel vs double reference, 8 materials: max_abs %.3g, rmse %.3g\n", e.max_abs, e.rmse);
    EXPECT_LT(e.max_abs, 1e-5) << "worst at (" << e.worst_x << ", " << e.worst_y << ") material "
                               << e.worst_material;
}

TEST(TextureKernel, FloatTexelsMatchTheReference)
{
    // A float image (EXR) makes the whole buffer float: the other gather of the kernels.
    TexturedScene t = textured_scene(kMaterials, Precision::Precise, test_images(false));
    ASSERT_FALSE(t.inputs.textures->rgba8);
    const GBuffer g = textured_surface(203, 97, static_cast<int>(t.scene.materials.size()));
    std::string variant;
    ErrorReport e = texture_kernel_error(g, t.inputs, &variant);
    EXPECT_EQ(variant.find("CLS_TEX_RGBA8"), std::string::npos) << variant;
    std::printf("float texels, 8 materials: max_abs %.3g\n", e.max_abs);
    EXPECT_LT(e.max_abs, 1e-5);
}

TEST(TextureKernel, OneMaterialPerModeMatchesTheReference)
{
    // One material: the CLS_SINGLE_MATERIAL variant, every lane the same binding.
    nlohmann::json all = nlohmann::json::parse(kMaterials);
    for (const auto& m : all) {
        if (!m.contains("base_map"))
            continue;
        TexturedScene t = textured_scene(("[" + m.dump() + "]").c_str());
        const GBuffer g = textured_surface(131, 67, 1);
        std::string variant;
        ErrorReport e = texture_kernel_error(g, t.inputs, &variant);
        EXPECT_NE(variant.find("-DCLS_SINGLE_MATERIAL"), std::string::npos);
        EXPECT_LT(e.max_abs, 1e-5) << m.dump();
    }
}

TEST(TextureKernel, DoublePrecisionKernelMatchesTheReference)
{
    if (!test::runtime().device().fp64)
        GTEST_SKIP() << "the device has no cl_khr_fp64";
    TexturedScene t = textured_scene(kMaterials, Precision::Double);
    const GBuffer g = textured_surface(97, 61, static_cast<int>(t.scene.materials.size()));
    ErrorReport e = texture_kernel_error(g, t.inputs);
    std::printf("double kernel vs reference: max_abs %.3g\n", e.max_abs);
    EXPECT_LT(e.max_abs, 1e-6); // the float output's rounding
}

TEST(TextureKernel, ReplaceGivesTheTextureColourUnlit)
{
    TexturedScene t = textured_scene(R"([{"name": "r", "base_map": "npot.png", "texture_mode": "replace",
                                          "wrap": "clamp", "filter": "nearest", "Ke": [1, 1, 1, 1]}])");
    const GBuffer g = textured_surface(64, 32, 1);
    PixelShader shader(test::runtime());
    Image image;
    image.format = PixelFormat::Float;
    shader.shade(g, t.inputs, image);
    for (int y = 0; y < g.height; y += 3)
        for (int x = 0; x < g.width; x += 5) {
            const size_t i = g.index(x, y);
            double c[4];
            sample_texture(*t.inputs.textures, t.inputs.textures->materials[0].base, g.u[i], g.v[i], c);
            // Nearest: exactly one texel, whatever the lights and Ke.
            EXPECT_EQ(image.r[i], static_cast<float>(c[0])) << x << "," << y;
            EXPECT_EQ(image.g[i], static_cast<float>(c[1]));
            EXPECT_EQ(image.b[i], static_cast<float>(c[2]));
            EXPECT_EQ(image.a[i], static_cast<float>(c[3]));
        }
}

TEST(TextureKernel, UntexturedAndMaskOnlyScenesBuildNoTextureCode)
{
    TexturedScene plain = textured_scene(R"([{"name": "p"}])");
    EXPECT_FALSE(plain.inputs.textures);
    EXPECT_EQ(variant_options(plain.inputs, false, false).find("CLS_TEX"), std::string::npos);
    TexturedScene masked = textured_scene(R"([{"name": "m", "mask_map": "pot.png"}])");
    ASSERT_TRUE(masked.inputs.textures);
    EXPECT_EQ(variant_options(masked.inputs, false, false).find("CLS_TEX"), std::string::npos);
    // And the masked-only scene's kernel shades as the plain one does.
    const GBuffer g = textured_surface(48, 16, 1);
    EXPECT_LT(texture_kernel_error(g, masked.inputs).max_abs, 1e-5);
}

// ---- The whole pipeline: a masked quad in front of a coloured quad -------------------


uint8_t channel(const Image& image, int x, int y, int c)
{
    return static_cast<uint8_t>(image.rgba8[image.index(x, y)] >> (8 * c));
}

TEST(TextureMask, HolesShowTheQuadBehindAndKeptPartsTheFrontOne)
{
    const auto dir = test::temp_dir();
    write_obj(test::make_quad(-1, -1, 1, 1), dir / "front.obj");
    write_obj(test::make_quad(-3, -3, 3, 3), dir / "back.obj");
    // Vertical stripes, 4 texels: black (kept), white (discarded), black, white.
    test::write_png(dir / "stripes.png", 4, 1, 1, std::vector<uint8_t>{0, 255, 0, 255});
    // The front material is lit and textured by its own stripes to show it is shaded.
    const std::string scene = R"({
      "image": {"width": 96, "height": 96, "background": [0, 0, 1, 1]},
      "camera": {"eye": [0, 0, 3], "target": [0, 0, 0], "fovy_deg": 60},
      "lights": [{"position": [0, 0, 1, 0], "ambient": [0, 0, 0, 0], "diffuse": [1, 1, 1, 1], "specular": [0, 0, 0, 0]}],
      "materials": [
        {"name": "front", "Ke": [0, 0, 0, 1], "Ka": [0, 0, 0, 0], "Kd": [1, 0, 0, 0], "Ks": [0, 0, 0, 0],
         "mask_map": "stripes.png", "filter": "nearest"},
        {"name": "back", "Ke": [0, 1, 0, 1], "Ka": [0, 0, 0, 0], "Kd": [0, 0, 0, 0], "Ks": [0, 0, 0, 0]}],
      "objects": [{"mesh": "front.obj", "material": "front"},
                  {"mesh": "back.obj", "material": "back", "transform": {"translate": [0, 0, -1]}}]})";
    test::write_file(dir / "scene.json", scene);
    Renderer renderer;
    RenderRequest request;
    RenderReport report;
    Image image = renderer.render(load_scene(dir / "scene.json"), request, report);
    // The front quad spans x in [-1, 1] at distance 3 with fovy 60: NDC +-0.577, pixels
    // [20.3, 75.7). Its stripes are each 13.9 pixels wide.
    const int y = 48;
    size_t red = 0, green = 0;
    for (int x = 22; x < 74; ++x) {
        const double world_x = ((x + 0.5) / 48 - 1) * 3 * std::tan(3.14159265358979 / 6);
        const double u = (world_x + 1) / 2;
        const int stripe = static_cast<int>(std::floor(u * 4));
        const double edge = std::fabs(u * 4 - std::round(u * 4));
        if (edge < 0.1)
            continue; // within a pixel of a stripe edge
        const int r = channel(image, x, y, 0), g = channel(image, x, y, 1), b = channel(image, x, y, 2);
        if (stripe % 2 == 0) { // kept: the front quad, lit red
            EXPECT_EQ(r, 255) << x;
            EXPECT_EQ(g, 0) << x;
            red += r == 255;
        } else { // discarded: the back quad's green shows, not the blue background
            EXPECT_EQ(r, 0) << x;
            EXPECT_EQ(g, 255) << x;
            EXPECT_EQ(b, 0) << x;
            green += g == 255;
        }
    }
    EXPECT_GT(red, 15u);
    EXPECT_GT(green, 15u);
    // Outside the front quad: the back quad; the corners: the back quad too (it is larger).
    EXPECT_EQ(channel(image, 5, 48, 1), 255);
    EXPECT_EQ(channel(image, 0, 0, 2), 0);
}

} // namespace
} // namespace clshade
