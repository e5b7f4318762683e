// Surface mapping (normal, bump, parallax, occlusion, relief; kernels/surface_mapping.md) in
// clshade against the independent OpenGL oracle bench/glref, which implements the same
// specification with the classic GLSL shaders and its own tangent frame (vertex attribute,
// TBN in the shaders), on assets made here (tests/mapping_assets.h): a brick height map,
// its normal map by finite differences, grids with plain and mirrored uvs, an OBJ + MTL pair.
//
// Bars (the issue's): coverage differs on at most 0.5 % of the covered pixels; normal, bump
// and parallax: at least 99.5 % of the pixels both cover within 2/255; occlusion and relief
// (equal layer counts in both): at least 99 %.
//
// The GlrefMapping tests check the oracle on its own against hand-computed values (a constant
// normal map, a height ramp) and against identities of the formulas (a flat height field
// makes parallax and occlusion a no-op; a constant height 0.5 makes occlusion and relief
// land on the same point), so that the agreement does not rest on two copies of one mistake.
#include <gtest/gtest.h>

#include <OpenImageIO/imageio.h>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "host/testing/image_compare.h"
#include "tests/mapping_assets.h"
#include "tests/test_support.h"

namespace clshade::test {
namespace {

namespace fs = std::filesystem;

constexpr double kMinWithinNormalBumpParallax = 0.995;
constexpr double kMinWithinSearches = 0.99; // occlusion, relief
constexpr double kNormalStrength = 0.02;    // of the normal map and, as bump_multiplier, of bump

// The files every test here uses, written into `dir`.
struct Assets {
    fs::path height, normal, colour, holes, grid, mirrored;
};

Assets write_assets(const fs::path& dir)
{
    Assets a;
    const FloatImage height = brick_height_image(256);
    a.height = write_image(height, dir / "bricks_height.exr");
    a.normal = write_image(normal_map_from_height(height, kNormalStrength), dir / "bricks_normal.png", 16);
    a.colour = write_image(brick_colour_image(256), dir / "bricks_colour.png", 8);
    a.holes = write_image(holes_image(128), dir / "holes.png", 8);
    a.grid = write_file(dir / "grid.obj", grid_obj_text(16, 2, false));
    a.mirrored = write_file(dir / "mirrored.obj", grid_obj_text(16, 2, true));
    return a;
}

std::string quoted(const fs::path& p) { return "\"" + p.string() + "\""; }

// The grid seen at a grazing angle (so that parallax shows), lit by a point light; on a
// transparent background, objects opaque (Ke alpha 1). `material`: more JSON fields of the
// material (none when empty).
std::string oblique_scene(const fs::path& mesh, const std::string& material, int width = 400, int height = 300)
{
    return R"({
  "image": {"width": )" + std::to_string(width) + R"(, "height": )" + std::to_string(height) +
           R"(, "background": [0, 0, 0, 0]},
  "camera": {"eye": [0.35, -1.9, 1.5], "target": [0, 0, 0], "up": [0, 0, 1], "fovy_deg": 50, "near": 0.1, "far": 20},
  "lights": [{"position": [1.2, -0.8, 1.6, 1], "space": "world", "ambient": [0.15, 0.15, 0.15, 0],
              "diffuse": [1, 0.95, 0.9, 0], "specular": [0.7, 0.7, 0.7, 0], "attenuation": [1, 0, 0]}],
  "materials": [{"name": "wall", "Ke": [0, 0, 0, 1], "Ka": [1, 1, 1, 0], "Kd": [0.8, 0.8, 0.8, 0],
                 "Ks": [0.4, 0.4, 0.4, 0], "shininess": 24)" +
           (material.empty() ? "" : ", " + material) + R"(}],
  "objects": [{"mesh": )" + quoted(mesh) + R"(, "material": "wall"}]
})";
}

// The grid seen head on from (0, 0, 3), fovy 45, 200 x 200, one directional light towards
// `light` (view space), ambient 0.1, Kd 0.5, no specular: a pixel's colour is
// 0.1 + 0.5 * max(N'.L, 0) with L = normalize(light).
std::string frontal_scene(const fs::path& mesh, const std::string& material, const std::string& light)
{
    return R"({
  "image": {"width": 200, "height": 200, "background": [0, 0, 0, 0]},
  "camera": {"eye": [0, 0, 3], "target": [0, 0, 0], "up": [0, 1, 0], "fovy_deg": 45, "near": 0.1, "far": 20},
  "lights": [{"position": )" + light + R"(, "space": "view", "ambient": [0.1, 0.1, 0.1, 0],
              "diffuse": [1, 1, 1, 0], "specular": [0, 0, 0, 0]}],
  "materials": [{"name": "flat", "Ke": [0, 0, 0, 1], "Ka": [1, 1, 1, 0], "Kd": [0.5, 0.5, 0.5, 0],
                 "Ks": [0, 0, 0, 0], "shininess": 1, )" +
           material + R"(}],
  "objects": [{"mesh": )" + quoted(mesh) + R"(, "material": "flat"}]
})";
}

// Renders `scene_text` with clshade-glref into dir/label.gl.png; expects exit 0.
fs::path render_glref(const fs::path& dir, const std::string& label, const std::string& scene_text)
{
    const auto scene = write_file(dir / (label + ".json"), scene_text);
    const auto png = dir / (label + ".gl.png");
    std::string out;
    EXPECT_EQ(run_command(glref_binary() + " " + scene.string() + " -o " + png.string(), &out), 0) << out;
    return png;
}

// Renders `scene_text` with clshade and with clshade-glref and compares them (background
// transparent black).
ImageAgreement render_mapped_both(const fs::path& dir, const std::string& label, const std::string& scene_text)
{
    const auto gl_png = render_glref(dir, label, scene_text);
    const auto clshade_png = dir / (label + ".clshade.png");
    std::string out;
    EXPECT_EQ(run_command(std::string(clshade_binary()) + " render " + (dir / (label + ".json")).string() + " -o " +
                              clshade_png.string(),
                          &out),
              0)
        << out;
    ImageAgreement a = compare_rgba8_files(gl_png, clshade_png, 0x00000000u, 2);
    std::cout << "[agreement " << label << "] " << a.summary() << "\n";
    return a;
}

void expect_glref_agreement(const ImageAgreement& a, double min_within, size_t min_covered = 30000)
{
    EXPECT_GT(a.covered_both, min_covered);
    EXPECT_GE(a.fraction_within(), min_within);
    EXPECT_LE(a.fraction_coverage_mismatch(), kMaxCoverageMismatch);
}

// The 8-bit value of 0.1 + 0.5 * cos_nl, as the framebuffer rounds it.
int expected_grey(double cos_nl) { return int(std::lround(255 * (0.1 + 0.5 * std::max(cos_nl, 0.0)))); }

void expect_grey(const Rgba8Pixels& im, int x, int y, int expected, const std::string& what)
{
    const uint8_t* p = im.at(x, y);
    for (int c = 0; c < 3; ++c)
        EXPECT_NEAR(int(p[c]), expected, 1) << what << " at (" << x << ", " << y << ") channel " << c;
    EXPECT_EQ(int(p[3]), 255) << what;
}

// ------------------------------------------------------------------------------------------
// The oracle on its own
// ------------------------------------------------------------------------------------------

// A constant normal map n_ts = (0.6, 0, 0.8) (rgb (0.8, 0.5, 0.9), float EXR) on the frontal
// grid, T = +X, B = +Y, N = +Z in view space, lit from L = (1, 0, 1)/sqrt(2): N'.L = 1.4/sqrt(2).
// On the mirrored grid the right half's tangent is -X (w = -1, B still +Y), so there
// N' = (-0.6, 0, 0.8) and N'.L = 0.2/sqrt(2): the handedness split at the shared centre
// vertices is what keeps the left half at 1.4/sqrt(2) up to the centre line.
TEST(GlrefMapping, ConstantNormalMapGivesTheHandComputedShadeOnPlainAndMirroredUvs)
{
    ASSERT_FALSE(glref_binary().empty());
    const auto dir = temp_dir();
    const Assets a = write_assets(dir);
    const auto map = write_image(constant_image(4, 4, 0.8f, 0.5f, 0.9f), dir / "constant_normal.exr");
    const std::string material = R"("mapping": "normal", "normal_map": )" + quoted(map);
    const int lit = expected_grey(1.4 / std::sqrt(2.0)), grazing = expected_grey(0.2 / std::sqrt(2.0));

    const Rgba8Pixels plain = read_rgba8(render_glref(dir, "plain", frontal_scene(a.grid, material, "[1, 0, 1, 0]")));
    const Rgba8Pixels mirrored =
        read_rgba8(render_glref(dir, "mirrored", frontal_scene(a.mirrored, material, "[1, 0, 1, 0]")));
    ASSERT_EQ(plain.width, 200);
    ASSERT_EQ(mirrored.width, 200);
    for (int y : {40, 100, 160}) {
        for (int x : {40, 80, 98}) {
            expect_grey(plain, x, y, lit, "plain, left");
            expect_grey(mirrored, x, y, lit, "mirrored, left");
        }
        for (int x : {102, 120, 160}) {
            expect_grey(plain, x, y, lit, "plain, right");
            expect_grey(mirrored, x, y, grazing, "mirrored, right (u mirrored)");
        }
    }
}

// normal_map_y "-y" flips the map's green: n_ts = (0, 0.6, 0.8) becomes (0, -0.6, 0.8). Lit
// from (0, 1, 1): N'.L = 1.4/sqrt(2) with "+y", 0.2/sqrt(2) with "-y".
TEST(GlrefMapping, NormalMapYConventionFlipsTheGreenChannel)
{
    ASSERT_FALSE(glref_binary().empty());
    const auto dir = temp_dir();
    const Assets a = write_assets(dir);
    const auto map = write_image(constant_image(4, 4, 0.5f, 0.8f, 0.9f), dir / "constant_normal.exr");
    const std::string material = R"("mapping": "normal", "normal_map": )" + quoted(map);
    const Rgba8Pixels up = read_rgba8(render_glref(dir, "plus-y", frontal_scene(a.grid, material, "[0, 1, 1, 0]")));
    const Rgba8Pixels down = read_rgba8(
        render_glref(dir, "minus-y", frontal_scene(a.grid, material + R"(, "normal_map_y": "-y")", "[0, 1, 1, 0]")));
    for (int x : {40, 100, 160}) {
        expect_grey(up, x, 100, expected_grey(1.4 / std::sqrt(2.0)), "+y");
        expect_grey(down, x, 100, expected_grey(0.2 / std::sqrt(2.0)), "-y");
    }
}

// Bump on the height ramp h = u (256 x 1 float texels at (x + 0.5)/256, clamped): the central
// differences give hu = 1, hv = 0, so with bump_multiplier 0.75 n_ts = (-0.75, 0, 1)/1.25 =
// (-0.6, 0, 0.8). Lit from (-1, 0, 1): 1.4/sqrt(2); from (1, 0, 1): 0.2/sqrt(2).
TEST(GlrefMapping, BumpOnAHeightRampGivesTheHandComputedNormal)
{
    ASSERT_FALSE(glref_binary().empty());
    const auto dir = temp_dir();
    FloatImage ramp{256, 1, 1, {}};
    for (int x = 0; x < 256; ++x)
        ramp.values.push_back((x + 0.5f) / 256);
    const auto height = write_image(ramp, dir / "ramp.exr");
    const auto grid = write_file(dir / "grid1.obj", grid_obj_text(4, 1, false));
    const std::string material =
        R"("mapping": "bump", "bump_multiplier": 0.75, "wrap": "clamp", "height_map": )" + quoted(height);
    const Rgba8Pixels towards =
        read_rgba8(render_glref(dir, "towards", frontal_scene(grid, material, "[-1, 0, 1, 0]")));
    const Rgba8Pixels away = read_rgba8(render_glref(dir, "away", frontal_scene(grid, material, "[1, 0, 1, 0]")));
    for (int x : {40, 100, 160}) {
        for (int y : {40, 160}) {
            expect_grey(towards, x, y, expected_grey(1.4 / std::sqrt(2.0)), "light towards the slope");
            expect_grey(away, x, y, expected_grey(0.2 / std::sqrt(2.0)), "light away from the slope");
        }
    }
}

// The share of pixels of two glref images within 1/255 (both the same size).
double fraction_equal(const fs::path& a, const fs::path& b)
{
    const ImageAgreement d = compare_rgba8_files(a, b, 0x00000000u, 1);
    std::cout << "[" << a.filename().string() << " vs " << b.filename().string() << "] " << d.summary() << "\n";
    EXPECT_EQ(d.coverage_mismatch, 0u);
    return d.fraction_within();
}

// Identities of the formulas, with the brick colour as base_map: a height map of 0.5
// everywhere leaves parallax's uv unchanged; one of 1 (depth 0) stops occlusion's search
// before its first step; a constant 0.5 makes occlusion's interpolation and relief's search
// (32 layers: 0.5 is a layer boundary) both land on uv - 0.5 P. The brick height map, in
// contrast, changes most of the image for each.
TEST(GlrefMapping, FlatAndConstantHeightFieldsGiveTheFormulasFixedPoints)
{
    ASSERT_FALSE(glref_binary().empty());
    const auto dir = temp_dir();
    const Assets a = write_assets(dir);
    const auto half = write_image(constant_image(8, 8, 0.5f, 0.5f, 0.5f), dir / "half.exr");
    const auto top = write_image(constant_image(8, 8, 1, 1, 1), dir / "top.exr");
    const std::string colour = R"("base_map": )" + quoted(a.colour);
    auto with_height = [&](const char* mapping, const fs::path& height) {
        return colour + R"(, "mapping": ")" + mapping + R"(", "height_scale": 0.08, "height_map": )" + quoted(height);
    };
    const auto plain = render_glref(dir, "plain", oblique_scene(a.grid, colour));
    EXPECT_GE(fraction_equal(plain, render_glref(dir, "parallax-half", oblique_scene(a.grid, with_height("parallax", half)))),
              0.9999);
    EXPECT_GE(fraction_equal(plain, render_glref(dir, "occlusion-top", oblique_scene(a.grid, with_height("occlusion", top)))),
              0.9999);
    const auto occlusion_half = render_glref(dir, "occlusion-half", oblique_scene(a.grid, with_height("occlusion", half)));
    const auto relief_half = render_glref(dir, "relief-half", oblique_scene(a.grid, with_height("relief", half)));
    EXPECT_GE(fraction_equal(occlusion_half, relief_half), 0.999);
    EXPECT_LT(fraction_equal(plain, occlusion_half), 0.5) << "a shift of 0.5 P moves the bricks";
    for (const char* mapping : {"parallax", "occlusion", "relief"}) {
        const auto bricks =
            render_glref(dir, std::string(mapping) + "-bricks", oblique_scene(a.grid, with_height(mapping, a.height)));
        EXPECT_LT(fraction_equal(plain, bricks), 0.7) << mapping << " on the brick height map changed too little";
    }
}

// Gouraud (--mode vertex) ignores the mapping: the image is the unmapped one.
TEST(GlrefMapping, PerVertexModeIgnoresTheMapping)
{
    ASSERT_FALSE(glref_binary().empty());
    const auto dir = temp_dir();
    const Assets a = write_assets(dir);
    const std::string colour = R"("base_map": )" + quoted(a.colour);
    const auto plain = write_file(dir / "plain.json", oblique_scene(a.grid, colour));
    const auto mapped = write_file(dir / "mapped.json", oblique_scene(a.grid, colour + R"(, "mapping": "relief", "normal_map": )" +
                                                                               quoted(a.normal) + R"(, "height_map": )" +
                                                                               quoted(a.height)));
    std::string out;
    for (const auto& scene : {plain, mapped}) {
        ASSERT_EQ(run_command(glref_binary() + " " + scene.string() + " --mode vertex -o " +
                                  (dir / (scene.stem().string() + ".png")).string(),
                              &out),
                  0)
            << out;
    }
    EXPECT_EQ(fraction_equal(dir / "plain.png", dir / "mapped.png"), 1.0);
}

// Values outside the specification's table, and maps a mapping needs, are refused (exit 1)
// with the field named.
TEST(GlrefMapping, RefusesInvalidMappingFields)
{
    ASSERT_FALSE(glref_binary().empty());
    const auto dir = temp_dir();
    const Assets a = write_assets(dir);
    const std::string h = R"("height_map": )" + quoted(a.height);
    const std::vector<std::pair<std::string, std::string>> cases = {
        {R"("mapping": "steep", )" + h, R"(materials[0].mapping: got "steep", expected "none", "normal")"},
        {R"("mapping": "normal")", R"(materials[0].mapping: "normal" needs a normal_map)"},
        {R"("mapping": "relief", "normal_map": )" + quoted(a.normal), R"(materials[0].mapping: "relief" needs a height_map)"},
        {R"("mapping": "occlusion", "layers": 0, )" + h, "materials[0].layers: got 0, expected an integer from 1 to 256"},
        {R"("mapping": "occlusion", "layers": 2.5, )" + h, "materials[0].layers: got 2.5"},
        {R"("mapping": "relief", "refinement": 17, )" + h, "materials[0].refinement: got 17, expected an integer from 0 to 16"},
        {R"("mapping": "parallax", "height_scale": -0.1, )" + h, "materials[0].height_scale: got -0.1, expected a number >= 0"},
        {R"("mapping": "bump", "bump_multiplier": 0, )" + h, "materials[0].bump_multiplier: got 0, expected a number > 0"},
        {R"("normal_map_y": "y", "mapping": "normal", "normal_map": )" + quoted(a.normal), R"(materials[0].normal_map_y: got "y")"},
        {R"("mapping": "bump", "height_map": "missing.exr")", "height_map: no such image file"},
        {R"("mapping": "bump", "bump": 2, )" + h, "materials[0].bump: unknown or unsupported key"},
    };
    for (size_t k = 0; k < cases.size(); ++k) {
        const auto scene = write_file(dir / ("bad" + std::to_string(k) + ".json"), oblique_scene(a.grid, cases[k].first));
        const auto png = dir / ("bad" + std::to_string(k) + ".png");
        std::string out;
        EXPECT_EQ(run_command(glref_binary() + " " + scene.string() + " -o " + png.string(), &out), 1) << out;
        EXPECT_NE(out.find(cases[k].second), std::string::npos) << out;
        EXPECT_FALSE(fs::exists(png));
    }
}

// The OBJ + MTL pair: the grid's left half "bricks" (map_Kd, norm: mapping normal), its right
// half "panel" (map_d holes: discarded where the mask is < 0.5; map_bump -bm: mapping bump;
// d 0.8: alpha 0.8).
struct MtlScene {
    fs::path scene, obj;
};

MtlScene write_mtl_scene(const fs::path& dir, const Assets& a)
{
    write_file(dir / "wall.mtl", "# two materials for the mapping tests\n"
                                 "newmtl bricks\nKa 0.25 0.2 0.2\nKd 0.9 0.85 0.8\nKs 0.3 0.3 0.3\nNs 24\n"
                                 "map_Kd " + a.colour.filename().string() + "\nnorm " + a.normal.filename().string() +
                                     "\n\n"
                                     "newmtl panel\nKa 0.1 0.1 0.15\nKd 0.3 0.5 0.8\nKs 0.6 0.6 0.6\nKe 0.05 0.05 0.05\n"
                                     "Ns 60\nd 0.8\nmap_d " +
                                     a.holes.filename().string() + "\nmap_bump -bm 0.02 " +
                                     a.height.filename().string() + "\n");
    MtlScene s;
    s.obj = write_file(dir / "wall.obj", grid_obj_text(16, 2, false, "mtllib wall.mtl\n", "usemtl bricks\n",
                                                       "usemtl panel\n"));
    std::string text = oblique_scene(s.obj, "");
    const std::string named = R"(, "material": "wall"})";
    text.replace(text.find(named), named.size(), "}");
    s.scene = write_file(dir / "wall.json", text);
    return s;
}

// glref draws the two MTL materials: the panel's holes show the background, the two halves
// differ, and the panel's alpha is d.
TEST(GlrefMapping, ObjMtlGivesEachHalfItsMaterial)
{
    ASSERT_FALSE(glref_binary().empty());
    const auto dir = temp_dir();
    const MtlScene s = write_mtl_scene(dir, write_assets(dir));
    const auto png = dir / "wall.gl.png";
    std::string out;
    ASSERT_EQ(run_command(glref_binary() + " " + s.scene.string() + " -o " + png.string(), &out), 0) << out;
    const Rgba8Pixels im = read_rgba8(png);
    // Alpha 255: bricks; 204: the panel; 0 between panel pixels of the same row: a hole.
    size_t left = 0, right = 0, holes = 0;
    for (int y = 0; y < im.height; ++y) {
        int first_panel = -1, last_panel = -1;
        for (int x = 0; x < im.width; ++x) {
            const uint8_t alpha = im.at(x, y)[3];
            left += alpha == 255;
            right += alpha == 204;
            if (alpha == 204) {
                first_panel = first_panel < 0 ? x : first_panel;
                last_panel = x;
            }
        }
        for (int x = first_panel + 1; first_panel >= 0 && x < last_panel; ++x)
            holes += im.at(x, y)[3] == 0;
    }
    std::cout << "[mtl] bricks " << left << ", panel " << right << ", holes " << holes << "\n";
    EXPECT_GT(left, 10000u);
    EXPECT_GT(right, 10000u);
    EXPECT_GT(holes, 1000u);

    const auto mtl = write_file(dir / "bad.mtl", "newmtl a\nKd 1 1 1\nPbr 2\n");
    const auto obj = write_file(dir / "bad.obj", grid_obj_text(2, 1, false, "mtllib bad.mtl\n", "usemtl a\n", ""));
    std::string text = oblique_scene(obj, "\"Kd\": [1, 1, 1, 0]");
    const std::string named = R"("material": "wall"})";
    text.replace(text.find(named), named.size(), R"("material": "mtl"})");
    const auto bad = write_file(dir / "bad.json", text);
    EXPECT_EQ(run_command(glref_binary() + " " + bad.string() + " -o " + (dir / "bad.png").string(), &out), 1) << out;
    EXPECT_NE(out.find(mtl.string() + ": line 3: Pbr: unknown statement"), std::string::npos) << out;
}

// ------------------------------------------------------------------------------------------
// clshade against the oracle
// ------------------------------------------------------------------------------------------

TEST(MappingAgreement, NormalMapMatchesLlvmpipe)
{
    ASSERT_FALSE(glref_binary().empty());
    const auto dir = temp_dir();
    const Assets a = write_assets(dir);
    const std::string normal = R"("base_map": )" + quoted(a.colour) + R"(, "mapping": "normal", "normal_map": )" +
                               quoted(a.normal);
    expect_glref_agreement(render_mapped_both(dir, "normal", oblique_scene(a.grid, normal)),
                           kMinWithinNormalBumpParallax);
    expect_glref_agreement(
        render_mapped_both(dir, "normal-minus-y", oblique_scene(a.grid, normal + R"(, "normal_map_y": "-y")")),
        kMinWithinNormalBumpParallax);
}

TEST(MappingAgreement, BumpMatchesLlvmpipe)
{
    ASSERT_FALSE(glref_binary().empty());
    const auto dir = temp_dir();
    const Assets a = write_assets(dir);
    expect_glref_agreement(
        render_mapped_both(
            dir, "bump",
            oblique_scene(a.grid, R"("mapping": "bump", "bump_multiplier": 0.02, "height_map": )" + quoted(a.height))),
        kMinWithinNormalBumpParallax);
}

// Parallax with the brick colour and the normal map, both sampled at the shifted uv.
TEST(MappingAgreement, ParallaxMatchesLlvmpipe)
{
    ASSERT_FALSE(glref_binary().empty());
    const auto dir = temp_dir();
    const Assets a = write_assets(dir);
    expect_glref_agreement(
        render_mapped_both(
            dir, "parallax",
            oblique_scene(a.grid, R"("base_map": )" + quoted(a.colour) +
                                      R"(, "mapping": "parallax", "height_scale": 0.04, "normal_map": )" +
                                      quoted(a.normal) + R"(, "height_map": )" + quoted(a.height))),
        kMinWithinNormalBumpParallax);
}

TEST(MappingAgreement, OcclusionAndReliefMatchLlvmpipeAtEqualLayerCounts)
{
    ASSERT_FALSE(glref_binary().empty());
    const auto dir = temp_dir();
    const Assets a = write_assets(dir);
    const std::string maps = R"("base_map": )" + quoted(a.colour) + R"(, "normal_map": )" + quoted(a.normal) +
                             R"(, "height_map": )" + quoted(a.height) + R"(, "height_scale": 0.06)";
    expect_glref_agreement(
        render_mapped_both(dir, "occlusion", oblique_scene(a.grid, maps + R"(, "mapping": "occlusion", "layers": 32)")),
        kMinWithinSearches);
    expect_glref_agreement(
        render_mapped_both(dir, "relief",
                           oblique_scene(a.grid, maps + R"(, "mapping": "relief", "layers": 32, "refinement": 5)")),
        kMinWithinSearches);
    expect_glref_agreement(render_mapped_both(dir, "occlusion-8",
                                              oblique_scene(a.grid, maps + R"(, "mapping": "occlusion", "layers": 8)")),
                           kMinWithinSearches);
}

// The right half's u is mirrored: its faces have handedness -1 and the centre vertices are
// split; the normal map's x must flip there in both renderers.
TEST(MappingAgreement, MirroredUvNormalMapMatchesLlvmpipe)
{
    ASSERT_FALSE(glref_binary().empty());
    const auto dir = temp_dir();
    const Assets a = write_assets(dir);
    expect_glref_agreement(
        render_mapped_both(dir, "mirrored",
                           oblique_scene(a.mirrored, R"("mapping": "normal", "normal_map": )" + quoted(a.normal))),
        kMinWithinNormalBumpParallax);
}

// A curved surface: the UV sphere (48 x 96, host/testing/shapes.h, uvs scaled by (6, 3)), where tangents vary per
// vertex and are interpolated, seen from above the equator so that a pole shows; normal map,
// then relief with the colour map.
TEST(MappingAgreement, SphereNormalMapAndReliefMatchLlvmpipe)
{
    ASSERT_FALSE(glref_binary().empty());
    const auto dir = temp_dir();
    const Assets a = write_assets(dir);
    Mesh mesh = make_uv_sphere(48, 96, 1.0f);
    for (auto& uv : mesh.uvs)
        uv *= glm::vec2(6, 3); // 12 bricks around, 12 rows from pole to pole
    const auto sphere = write_obj(mesh, dir / "sphere.obj");
    auto scene = [&](const std::string& material) {
        std::string text = oblique_scene(sphere, material);
        for (const auto& [from, to] : {std::pair<std::string, std::string>{R"("eye": [0.35, -1.9, 1.5])", R"("eye": [0.6, 2.2, 2.4])"},
                                       {R"("position": [1.2, -0.8, 1.6, 1])", R"("position": [1.5, 3, 3, 1])"}})
            text.replace(text.find(from), from.size(), to);
        return text;
    };
    const std::string normal = R"("mapping": "normal", "normal_map": )" + quoted(a.normal);
    expect_glref_agreement(render_mapped_both(dir, "sphere-normal", scene(normal)), kMinWithinNormalBumpParallax,
                           20000);
    expect_glref_agreement(
        render_mapped_both(dir, "sphere-relief",
                           scene(R"("base_map": )" + quoted(a.colour) +
                                 R"(, "mapping": "relief", "height_scale": 0.03, )" +
                                 R"("layers": 24, "refinement": 4, "height_map": )" + quoted(a.height))),
        kMinWithinSearches, 20000);
}

// The repository's OBJ + MTL example (meshes/cube_mtl.json: two materials, map_d with -clamp
// on, illum ignored) as docs/mtl.md shows it.
TEST(MappingAgreement, RepositoryCubeMtlMatchesLlvmpipe)
{
    ASSERT_FALSE(glref_binary().empty());
    const auto dir = temp_dir();
    const auto scene = source_dir() / "meshes" / "cube_mtl.json";
    const auto gl_png = dir / "cube.gl.png", clshade_png = dir / "cube.clshade.png";
    std::string out;
    ASSERT_EQ(run_command(glref_binary() + " " + scene.string() + " -o " + gl_png.string(), &out), 0) << out;
    ASSERT_EQ(run_command(std::string(clshade_binary()) + " render " + scene.string() + " -o " + clshade_png.string(), &out),
              0)
        << out;
    // The background (0.05, 0.05, 0.08, 1) as RGBA8: (13, 13, 20, 255).
    const ImageAgreement a = compare_rgba8_files(gl_png, clshade_png, 0xFF140D0Du, 2);
    std::cout << "[agreement cube_mtl] " << a.summary() << "\n";
    expect_glref_agreement(a, kMinWithinNormalBumpParallax, 20000);
}

// The repository's mapped OBJ + MTL example (meshes/bricks_mtl.json, written by
// tools/make_mapping_assets mtl) as docs/surface-mapping.md shows it: the MTL's materials as they are,
// norm (normal) on the left half, map_bump -bm 0.02 (bump) on the right. The maps must
// matter: the same scene with both materials' mapping set to none by from_mtl entries
// differs on the bricks' bevels.
TEST(MappingAgreement, RepositoryBricksMtlMatchesLlvmpipe)
{
    ASSERT_FALSE(glref_binary().empty());
    const auto dir = temp_dir();
    const auto meshes = source_dir() / "meshes";
    const auto scene = meshes / "bricks_mtl.json";
    const auto gl_png = dir / "bricks.gl.png", clshade_png = dir / "bricks.clshade.png";
    std::string out;
    ASSERT_EQ(run_command(glref_binary() + " " + scene.string() + " -o " + gl_png.string(), &out), 0) << out;
    ASSERT_EQ(run_command(std::string(clshade_binary()) + " render " + scene.string() + " -o " + clshade_png.string(), &out),
              0)
        << out;
    constexpr uint32_t kBackground = 0xFF140D0Du; // (0.05, 0.05, 0.08, 1) as RGBA8
    const ImageAgreement a = compare_rgba8_files(gl_png, clshade_png, kBackground, 2);
    std::cout << "[agreement bricks_mtl] " << a.summary() << "\n";
    expect_glref_agreement(a, kMinWithinNormalBumpParallax, 50000);

    std::ifstream in(scene);
    nlohmann::json doc = nlohmann::json::parse(in);
    const std::string mtl = (meshes / "bricks_mtl.mtl").string();
    doc["materials"] = {{{"from_mtl", mtl}, {"name", "bricks_norm"}, {"mapping", "none"}},
                        {{"from_mtl", mtl}, {"name", "bricks_bump"}, {"mapping", "none"}}};
    doc["objects"][0]["mesh"] = (meshes / "bricks_mtl.obj").string();
    const auto flat = write_file(dir / "flat.json", doc.dump());
    const auto flat_png = dir / "flat.clshade.png";
    ASSERT_EQ(run_command(std::string(clshade_binary()) + " render " + flat.string() + " -o " + flat_png.string(), &out), 0)
        << out;
    const ImageAgreement f = compare_rgba8_files(clshade_png, flat_png, kBackground, 1);
    std::cout << "[bricks_mtl mapped vs mapping none] " << f.summary() << "\n";
    EXPECT_EQ(f.coverage_mismatch, 0u);
    EXPECT_LT(f.fraction_within(), 0.9) << "the MTL's norm and map_bump should change the bricks";
}

// The OBJ + MTL pair: per-face materials, norm (normal), map_bump -bm (bump), map_d (an
// inverted mask at 0.5), d (alpha); then with a from_mtl override. The mask's edges make
// the coverage mismatch.
TEST(MappingAgreement, ObjMtlTwoMaterialsWithMaskMatchLlvmpipe)
{
    ASSERT_FALSE(glref_binary().empty());
    const auto dir = temp_dir();
    const MtlScene s = write_mtl_scene(dir, write_assets(dir));
    std::string text = test::read_file(s.scene);
    expect_glref_agreement(render_mapped_both(dir, "wall-mtl", text), kMinWithinNormalBumpParallax, 20000);

    // A from_mtl entry turns the bricks' mapping into occlusion (their norm map stays the
    // normal map, at the shifted uv) for the faces that use them.
    const std::string first = R"("materials": [)";
    text.replace(text.find(first), first.size(),
                 first + R"({"from_mtl": "wall.mtl", "name": "bricks", "mapping": "occlusion", "layers": 16, )" +
                     R"("height_scale": 0.05, "height_map": "bricks_height.exr"}, )");
    expect_glref_agreement(render_mapped_both(dir, "wall-from-mtl", text), kMinWithinSearches, 20000);
    EXPECT_LT(fraction_equal(dir / "wall-mtl.gl.png", dir / "wall-from-mtl.gl.png"), 0.9)
        << "the from_mtl entry should change the bricks";
}

} // namespace
} // namespace clshade::test
