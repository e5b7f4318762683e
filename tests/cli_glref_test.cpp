// clshade's images against an independent OpenGL implementation (Mesa's llvmpipe through
// OSMesa, bench/glref) running the classic GLSL shaders, on a real mesh nobody here made
// (meshes/spot.obj, Keenan Crane's public-domain cow, with its texture spot_texture.png).
//
// Tolerances. Lighting: on the pixels both cover, colour within 2/255 on at least
// 99.9 % of them; coverage differs on at most 0.5 % of the covered pixels (edge pixels).
// Textures and the mask: within 2/255 on at least 99.5 % (texture filtering
// precision differs between implementations), coverage as above. Measured here at 640x400:
// 99.987 % (nearest: a sample within rounding of a texel edge picks the other texel) to
// 100 %; at 1280x720 see bench/glref/README.md.
#include <gtest/gtest.h>

#include <filesystem>
#include <iostream>
#include <string>
#include <utility>
#include <vector>

#include "host/testing/image_compare.h"
#include "tests/test_support.h"

namespace clshade::test {
namespace {

constexpr double kMinWithin = 0.999;
constexpr double kMinWithinTextured = 0.995;

std::string mesh_path(const char* file) { return (source_dir() / "meshes" / file).string(); }

std::string scene_text(const std::string& mode, const std::string& extra_light)
{
    return R"({
  "image": {"width": 640, "height": 400, "background": [0, 0, 0, 1]},
  "camera": {"eye": [1.9, 1.0, 2.4], "target": [0, 0.15, 0], "up": [0, 1, 0], "fovy_deg": 40, "near": 0.5, "far": 20},
  "lights": [{"position": [2, 3, 4, 1], "space": "world", "ambient": [0.1, 0.1, 0.1, 0],
              "diffuse": [1, 0.9, 0.8, 0], "specular": [1, 1, 1, 0], "attenuation": [1, 0.05, 0.02]})" +
           extra_light + R"(],
  "materials": [{"name": "clay", "Ke": [0, 0, 0, 1], "Ka": [0.3, 0.25, 0.2, 0], "Kd": [0.8, 0.55, 0.35, 0],
                 "Ks": [0.6, 0.6, 0.6, 0], "shininess": 40}],
  "objects": [{"mesh": ")" +
           mesh_path("spot.obj") +
           R"(", "material": "clay", "transform": {"rotate": [0, 1, 0, 150]}}],
  "shading": {"mode": ")" +
           mode + R"("}
})";
}

// The textured cow of meshes/spot_textured.json at 640x400 on a transparent background
// (a texel that lights to black still counts as covered); `maps` are the material's
// texture fields, e.g. "base_map": "...".
std::string textured_scene_text(const std::string& mode, const std::string& maps)
{
    return R"({
  "image": {"width": 640, "height": 400, "background": [0, 0, 0, 0]},
  "camera": {"eye": [2.2, 1.2, 2.8], "target": [0, 0.1, 0], "up": [0, 1, 0], "fovy_deg": 40, "near": 0.1, "far": 100},
  "lights": [{"position": [3, 4, 5, 1], "space": "world", "ambient": [0.15, 0.15, 0.15, 0],
              "diffuse": [1, 0.95, 0.9, 0], "specular": [0.6, 0.6, 0.6, 0], "attenuation": [1, 0.02, 0.01]}],
  "materials": [{"name": "spot", "Ke": [0, 0, 0, 1], "Ka": [1, 1, 1, 0], "Kd": [0.9, 0.9, 0.9, 0],
                 "Ks": [0.3, 0.3, 0.3, 0], "shininess": 32, )" +
           maps + R"(}],
  "objects": [{"mesh": ")" +
           mesh_path("spot.obj") +
           R"(", "material": "spot", "transform": {"rotate": [0, 1, 0, 150]}}],
  "shading": {"mode": ")" +
           mode + R"("}
})";
}

std::string base_map() { return R"("base_map": ")" + mesh_path("spot_texture.png") + R"(")"; }
std::string second_or_mask(const char* field)
{
    return std::string(R"(, ")") + field + R"(": ")" + mesh_path("spot_mask.png") + R"(")";
}

// Renders `text` with clshade and with clshade-glref (files in `dir` named after `label`)
// and compares them, `background` being RGBA8 with R in the lowest byte.
ImageAgreement render_both(const std::filesystem::path& dir, const std::string& label, const std::string& mode,
                           const std::string& text, uint32_t background)
{
    auto scene = write_file(dir / (label + ".json"), text);
    const auto clshade_png = dir / (label + ".clshade.png"), gl_png = dir / (label + ".gl.png");
    std::string out;
    EXPECT_EQ(
        run_command(std::string(clshade_binary()) + " render " + scene.string() + " -o " + clshade_png.string(), &out),
        0)
        << out;
    EXPECT_EQ(run_command(glref_binary() + " " + scene.string() + " --mode " + mode + " -o " + gl_png.string(), &out),
              0)
        << out;
    ImageAgreement a = compare_rgba8_files(gl_png, clshade_png, background, 2);
    std::cout << "[agreement " << label << " " << mode << "] " << a.summary() << "\n";
    return a;
}

ImageAgreement render_textured(const std::filesystem::path& dir, const std::string& label, const std::string& mode,
                               const std::string& maps)
{
    return render_both(dir, label, mode, textured_scene_text(mode, maps), 0x00000000u);
}

void expect_textured_agreement(const ImageAgreement& a)
{
    EXPECT_GT(a.covered_both, 15000u);
    EXPECT_GE(a.fraction_within(), kMinWithinTextured);
    EXPECT_LE(a.fraction_coverage_mismatch(), kMaxCoverageMismatch);
}

TEST(OpenGLAgreement, PerPixelMatchesLlvmpipeOnSpot)
{
    ASSERT_FALSE(glref_binary().empty()) << "clshade-glref is built with CLSHADE_GLREF=ON";
    ImageAgreement a =
        render_both(temp_dir(), "lit", "pixel", scene_text("pixel", R"(, {"position": [-1, 0.5, 1, 0], "space": "view",
        "ambient": [0, 0, 0, 0], "diffuse": [0.2, 0.25, 0.4, 0], "specular": [0.2, 0.2, 0.3, 0]})"),
                    0xFF000000u);
    EXPECT_GT(a.covered_both, 20000u);
    EXPECT_GE(a.fraction_within(), kMinWithin);
    EXPECT_LE(a.fraction_coverage_mismatch(), kMaxCoverageMismatch);
}

// texture_mode modulate (Ke + lit * T), linear filtering, repeat: the default texture path.
TEST(OpenGLAgreement, TexturedMatchesLlvmpipeOnSpot)
{
    ASSERT_FALSE(glref_binary().empty()) << "clshade-glref is built with CLSHADE_GLREF=ON";
    expect_textured_agreement(render_textured(temp_dir(), "modulate", "pixel", base_map()));
}

// GL_NEAREST with GL_CLAMP_TO_EDGE, lit per vertex (Ke + interpolated lit * T(uv) per pixel),
// and replace mode (T, unlit).
TEST(OpenGLAgreement, TexturedNearestPerVertexAndReplaceMatchLlvmpipeOnSpot)
{
    ASSERT_FALSE(glref_binary().empty()) << "clshade-glref is built with CLSHADE_GLREF=ON";
    const auto dir = temp_dir();
    expect_textured_agreement(
        render_textured(dir, "nearest-clamp", "vertex", base_map() + R"(, "filter": "nearest", "wrap": "clamp")"));
    expect_textured_agreement(render_textured(dir, "replace", "pixel", base_map() + R"(, "texture_mode": "replace")"));
}

// Multitexturing: spot_texture.png times or plus the striped spot_mask.png (grey: (g, g, g, 1)).
TEST(OpenGLAgreement, SecondMapMatchesLlvmpipeOnSpot)
{
    ASSERT_FALSE(glref_binary().empty()) << "clshade-glref is built with CLSHADE_GLREF=ON";
    const auto dir = temp_dir();
    expect_textured_agreement(render_textured(dir, "multiply", "pixel", base_map() + second_or_mask("second_map")));
    expect_textured_agreement(
        render_textured(dir, "add", "pixel", base_map() + second_or_mask("second_map") + R"(, "combine": "add")"));
}

// The discarding mask: black stripes of spot_mask.png kept (r < 0.5), white ones discarded,
// the inside of the cow showing through. That the mask removed something is checked on the
// OpenGL image against the unmasked one (the agreement alone would pass if both ignored it).
TEST(OpenGLAgreement, MaskedMatchesLlvmpipeOnSpot)
{
    ASSERT_FALSE(glref_binary().empty()) << "clshade-glref is built with CLSHADE_GLREF=ON";
    const auto dir = temp_dir();
    const ImageAgreement a =
        render_textured(dir, "masked", "pixel", base_map() + second_or_mask("mask_map") + R"(, "mask_threshold": 0.5)");
    expect_textured_agreement(a);

    auto scene = write_file(dir / "unmasked.json", textured_scene_text("pixel", base_map()));
    std::string out;
    ASSERT_EQ(run_command(glref_binary() + " " + scene.string() + " -o " + (dir / "unmasked.png").string(), &out), 0)
        << out;
    const ImageAgreement unmasked = compare_rgba8_files(dir / "unmasked.png", dir / "unmasked.png", 0x00000000u, 2);
    std::cout << "[masked] covered " << a.covered_a << " of the unmasked " << unmasked.covered_a << " pixels\n";
    EXPECT_LT(a.covered_a, 0.95 * unmasked.covered_a);
}

// `text` with the first occurrence of `from` replaced by `to` (which must occur).
std::string with(std::string text, const std::string& from, const std::string& to)
{
    const size_t at = text.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    if (at != std::string::npos)
        text.replace(at, from.size(), to);
    return text;
}

// Shininess 0: the specular power is exactly 1 everywhere, also where R.V <= 0 (clshade's
// README and kernels/shading_model.h). Ks is small so that the constant term does not
// saturate the colours. When glref used R.V instead of 1, 92 % of the pixels of this scene
// differed by more than 2/255 (up to 24/255); now 100 % agree within 1/255.
TEST(OpenGLAgreement, ShininessZeroGivesPowerOneEverywhereInBoth)
{
    ASSERT_FALSE(glref_binary().empty()) << "clshade-glref is built with CLSHADE_GLREF=ON";
    const auto dir = temp_dir();
    for (const char* mode : {"pixel", "vertex"}) {
        const std::string text = with(with(scene_text(mode, ""), R"("shininess": 40)", R"("shininess": 0)"),
                                      R"("Ks": [0.6, 0.6, 0.6, 0])", R"("Ks": [0.15, 0.1, 0.05, 0])");
        ImageAgreement a = render_both(dir, std::string("shininess0-") + mode, mode, text, 0xFF000000u);
        EXPECT_GT(a.covered_both, 20000u);
        EXPECT_GE(a.fraction_within(), kMinWithin) << mode;
        EXPECT_LE(a.fraction_coverage_mismatch(), kMaxCoverageMismatch) << mode;
    }
}

// A light's range: beyond it the light adds no diffuse or specular (its ambient stays). The
// point light is 5.4 from the cow's centre, so a range of 5.4 cuts through it; that the
// range removed light is checked on the OpenGL image against the one without it (measured:
// 28 % of the pixels differ by more than 2/255, which is what glref got wrong when it
// ignored the key).
TEST(OpenGLAgreement, LightRangeMatchesLlvmpipeOnSpot)
{
    ASSERT_FALSE(glref_binary().empty()) << "clshade-glref is built with CLSHADE_GLREF=ON";
    const auto dir = temp_dir();
    const std::string ranged =
        with(scene_text("pixel", ""), R"("attenuation": [1, 0.05, 0.02]})", R"("attenuation": [1, 0.05, 0.02], "range": 5.4})");
    ImageAgreement a = render_both(dir, "range", "pixel", ranged, 0xFF000000u);
    EXPECT_GT(a.covered_both, 20000u);
    EXPECT_GE(a.fraction_within(), kMinWithin);
    EXPECT_LE(a.fraction_coverage_mismatch(), kMaxCoverageMismatch);

    auto scene = write_file(dir / "unranged.json", scene_text("pixel", ""));
    std::string out;
    ASSERT_EQ(run_command(glref_binary() + " " + scene.string() + " -o " + (dir / "unranged.png").string(), &out), 0)
        << out;
    const ImageAgreement effect = compare_rgba8_files(dir / "range.gl.png", dir / "unranged.png", 0xFF000000u, 2);
    std::cout << "[range] " << effect.summary() << "\n";
    EXPECT_LT(effect.fraction_within(), 0.9) << "the range changed too few pixels to test it";
    EXPECT_GT(effect.fraction_within(), 0.1) << "the range should cut through the cow, not darken all of it";
}

// glref implements only part of the scene format: anything else is refused (exit 1) with
// the key named, rather than drawn as another scene than clshade's.
TEST(OpenGLAgreement, GlrefRefusesSceneKeysItDoesNotImplement)
{
    ASSERT_FALSE(glref_binary().empty()) << "clshade-glref is built with CLSHADE_GLREF=ON";
    const auto dir = temp_dir();
    const std::string base = scene_text("pixel", "");
    const std::vector<std::pair<std::string, std::string>> cases = {
        {with(base, R"("fovy_deg": 40)", R"("fovy_deg": 40, "zoom": 2)"),
         "camera.zoom: unknown or unsupported key, clshade-glref implements: eye, target, up, fovy_deg, near, far"},
        {with(base, R"("specular": [1, 1, 1, 0])", R"("specular": [1, 1, 1, 0], "colour": [1, 0, 0, 0])"),
         "lights[0].colour: unknown or unsupported key"},
        {with(base, R"("shininess": 40)", R"("shininess": 40, "roughness": 0.5)"),
         "materials[0].roughness: unknown or unsupported key"},
        {with(base, R"("shading": {)", R"("light_cutoff": 0.01, "shading": {)"),
         "light_cutoff: got 0.01, clshade-glref implements only 0"},
        {with(base, R"("shading": {)", R"("lighting": "pbr", "shading": {)"), "lighting: unknown or unsupported key"},
        {with(base, R"("mode": "pixel")", R"("mode": "compare")"), "shading.mode: expected \"pixel\" or \"vertex\""},
        {with(base, R"("attenuation": [1, 0.05, 0.02]})", R"("attenuation": [1, 0.05, 0.02], "range": -1})"),
         "lights[0].range: expected a number >= 0"},
    };
    for (size_t k = 0; k < cases.size(); ++k) {
        auto scene = write_file(dir / ("bad" + std::to_string(k) + ".json"), cases[k].first);
        const auto png = dir / ("bad" + std::to_string(k) + ".png");
        std::string out;
        EXPECT_EQ(run_command(glref_binary() + " " + scene.string() + " -o " + png.string(), &out), 1) << out;
        EXPECT_NE(out.find(cases[k].second), std::string::npos) << out;
        EXPECT_FALSE(std::filesystem::exists(png));
    }
    // What it accepts of the format: light_cutoff 0, shading.space world (the same model in
    // other coordinates), precision and power (clshade's arithmetic).
    auto scene = write_file(dir / "accepted.json",
                            with(base, R"("shading": {)",
                                 R"("light_cutoff": 0, "shading": {"space": "world", "precision": "fast", "power": "naive", )"));
    std::string out;
    EXPECT_EQ(run_command(glref_binary() + " " + scene.string() + " -o " + (dir / "accepted.png").string(), &out), 0)
        << out;
}

} // namespace
} // namespace clshade::test
