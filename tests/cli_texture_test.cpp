// Textures through the clshade executable: textured and masked renders, the G-buffer
// round trip, the demo scenes, and bad input (a clear error naming the material and the
// file, exit code 2, no output file).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>

#include <OpenImageIO/imageio.h>
#include <nlohmann/json.hpp>

#include "host/image/image.h"
#include "tests/test_support.h"

namespace clshade {
namespace {

using nlohmann::json;
using test::CliRun;
using test::run_clshade;
namespace fs = std::filesystem;


// A folder with a textured quad (quad.obj, with vt), the same quad without texture
// coordinates (plain.obj), an 8x8 RGB texture and a 4x1 stripe mask.
fs::path texture_dir()
{
    const fs::path dir = test::temp_dir();
    write_obj(test::make_quad(-1, -1, 1, 1, 4), dir / "quad.obj");
    test::write_file(dir / "plain.obj", "v -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nf 1 2 3\nf 1 3 4\n");
    std::vector<uint8_t> rgb;
    for (int i = 0; i < 64; ++i)
        rgb.insert(rgb.end(), {static_cast<uint8_t>(i * 4), static_cast<uint8_t>(255 - i * 3),
                               static_cast<uint8_t>((i * 37) % 256)});
    test::write_png(dir / "tex.png", 8, 8, 3, rgb);
    test::write_png(dir / "mask.png", 4, 1, 1, {0, 255, 0, 255});
    return dir;
}

json textured_scene(const json& material, const std::string& mesh = "quad.obj")
{
    json s = json::parse(R"({
        "image": {"width": 80, "height": 60, "background": [0, 0, 1, 1]},
        "camera": {"eye": [0, 0, 3], "target": [0, 0, 0], "fovy_deg": 50},
        "lights": [{"position": [1, 1, 2, 1], "ambient": [0.1, 0.1, 0.1, 0], "attenuation": [1, 0.1, 0]}],
        "objects": [{"mesh": "MESH", "material": "m"}]})");
    s["objects"][0]["mesh"] = mesh;
    json m = material;
    m["name"] = "m";
    s["materials"] = json::array({m});
    return s;
}

TEST(TextureCli, TexturedRenderMatchesTheReference)
{
    const fs::path dir = texture_dir();
    test::write_file(dir / "s.json", textured_scene({{"base_map", "tex.png"}, {"Ks", {0.5, 0.5, 0.5, 0}}}).dump());
    CliRun r = run_clshade("render " + (dir / "s.json").string() + " -o " + (dir / "out.png").string() +
                           " --reference --stats " + (dir / "st.json").string());
    ASSERT_EQ(r.status, 0) << r.output;
    EXPECT_TRUE(fs::exists(dir / "out.png"));
    json stats = json::parse(std::ifstream(dir / "st.json"));
    EXPECT_NE(stats["variant"].get<std::string>().find("-DCLS_TEXTURES"), std::string::npos);
    EXPECT_LT(stats["reference"]["max_abs"].get<double>(), 1e-5) << stats.dump(2);
    EXPECT_GT(stats["pixels_covered"].get<int>(), 1000);
}

TEST(TextureCli, GbufferRoundTripKeepsTheTextureCoordinates)
{
    const fs::path dir = texture_dir();
    test::write_file(dir / "s.json", textured_scene({{"base_map", "tex.png"}, {"wrap", "clamp"}}).dump());
    CliRun a = run_clshade("render " + (dir / "s.json").string() + " -o " + (dir / "a.exr").string() +
                           " --gbuffer-out " + (dir / "gb.exr").string());
    ASSERT_EQ(a.status, 0) << a.output;
    CliRun b = run_clshade("shade " + (dir / "gb.exr").string() + " " + (dir / "s.json").string() + " -o " +
                           (dir / "b.exr").string());
    ASSERT_EQ(b.status, 0) << b.output;
    Image x = read_image_float(dir / "a.exr"), y = read_image_float(dir / "b.exr");
    ASSERT_EQ(x.width, y.width);
    double worst = 0;
    for (size_t i = 0; i < x.r.size(); ++i)
        worst = std::max({worst, double(std::fabs(x.r[i] - y.r[i])), double(std::fabs(x.g[i] - y.g[i])),
                          double(std::fabs(x.b[i] - y.b[i]))});
    EXPECT_LE(worst, 1e-6);
}

TEST(TextureCli, MaskedQuadShowsTheBackgroundThroughItsHoles)
{
    const fs::path dir = texture_dir();
    test::write_file(dir / "s.json", textured_scene({{"mask_map", "mask.png"},
                                                     {"filter", "nearest"},
                                                     {"Ke", {1, 0, 0, 1}},
                                                     {"Ka", {0, 0, 0, 0}},
                                                     {"Kd", {0, 0, 0, 0}},
                                                     {"Ks", {0, 0, 0, 0}}})
                                         .dump());
    CliRun r = run_clshade("render " + (dir / "s.json").string() + " -o " + (dir / "out.png").string() + " --stats " +
                           (dir / "st.json").string());
    ASSERT_EQ(r.status, 0) << r.output;
    json stats = json::parse(std::ifstream(dir / "st.json"));
    EXPECT_EQ(stats["variant"].get<std::string>().find("CLS_TEX"), std::string::npos); // no texture code
    Image image = read_image_float(dir / "out.png");
    // Row 30 crosses the quad (x in [-1, 1] at distance 3, fovy 50: pixels 15.7 to 64.3):
    // four stripes, the 1st and 3rd kept (emissive red), the 2nd and 4th the background.
    auto at = [&](int x) { return image.index(x, 30); };
    for (int x : {20, 45}) { // kept
        EXPECT_EQ(image.r[at(x)], 1.0f) << x;
        EXPECT_EQ(image.b[at(x)], 0.0f) << x;
    }
    for (int x : {34, 59}) { // holes: the background
        EXPECT_EQ(image.r[at(x)], 0.0f) << x;
        EXPECT_EQ(image.b[at(x)], 1.0f) << x;
    }
}

TEST(TextureCli, DemoScenesRender)
{
    const fs::path dir = test::temp_dir();
    for (const char* name : {"spot_textured.json", "spot_masked.json"}) {
        CliRun r = run_clshade("render " + (test::source_dir() / "meshes" / name).string() + " --size 160x90 -o " +
                               (dir / (std::string(name) + ".png")).string() + " --reference");
        EXPECT_EQ(r.status, 0) << name << ": " << r.output;
        EXPECT_NE(r.output.find("max_abs"), std::string::npos) << r.output;
    }
}

TEST(TextureCli, BadTexturesFailNamingTheMaterialAndTheFile)
{
    const fs::path dir = texture_dir();
    test::write_file(dir / "empty.png", "");
    test::write_file(dir / "garbage.png", "not an image");
    struct Case {
        json material;
        std::string mesh;
        std::vector<std::string> expected; // parts of the message
    };
    const std::string d = dir.string();
    const std::vector<Case> cases = {
        {{{"base_map", "missing.png"}}, "quad.obj", {"materials[0] \"m\".base_map", d + "/missing.png", "no such file"}},
        {{{"base_map", "empty.png"}}, "quad.obj", {"materials[0] \"m\".base_map", d + "/empty.png", "empty (0 bytes)"}},
        {{{"base_map", "tex.png"}, {"second_map", "garbage.png"}},
         "quad.obj",
         {"materials[0] \"m\".second_map", d + "/garbage.png", "cannot read the image"}},
        {{{"mask_map", "missing.png"}}, "quad.obj", {"materials[0] \"m\".mask_map", d + "/missing.png"}},
        {{{"mask_map", "mask.png"}, {"mask_threshold", 1.5}},
         "quad.obj",
         {"s.json", "materials[0].mask_threshold (material \"m\"): got 1.5", "from 0 to 1"}},
        {{{"mask_map", "mask.png"}, {"mask_threshold", -0.25}}, "quad.obj", {"s.json", "(material \"m\"): got -0.25"}},
        {{{"base_map", "tex.png"}}, "plain.obj", {"objects[0]", d + "/plain.obj", "material \"m\"", "no texture coordinates"}},
    };
    for (const Case& c : cases) {
        test::write_file(dir / "s.json", textured_scene(c.material, c.mesh).dump());
        fs::remove(dir / "out.png");
        CliRun r = run_clshade("render " + (dir / "s.json").string() + " -o " + (dir / "out.png").string());
        EXPECT_EQ(r.status, 2) << c.material.dump() << ": " << r.output;
        for (const std::string& part : c.expected)
            EXPECT_NE(r.output.find(part), std::string::npos) << "missing \"" << part << "\" in: " << r.output;
        EXPECT_FALSE(fs::exists(dir / "out.png")) << c.material.dump();
    }
    // A threshold that is not finite: 1e999 in the file.
    std::string text = textured_scene({{"mask_map", "mask.png"}, {"mask_threshold", 0.5}}).dump();
    text.replace(text.find("0.5"), 3, "1e999");
    test::write_file(dir / "s.json", text);
    CliRun r = run_clshade("render " + (dir / "s.json").string() + " -o " + (dir / "out.png").string());
    EXPECT_EQ(r.status, 2) << r.output;
    EXPECT_NE(r.output.find("mask_threshold"), std::string::npos) << r.output;
    EXPECT_FALSE(fs::exists(dir / "out.png"));
    // A generated mapping renders the mesh without coordinates.
    test::write_file(dir / "s.json", textured_scene({{"base_map", "tex.png"}, {"uv", "planar"}}, "plain.obj").dump());
    r = run_clshade("render " + (dir / "s.json").string() + " -o " + (dir / "out.png").string());
    EXPECT_EQ(r.status, 0) << r.output;
}

// A second render of a textured scene takes its texture from the texture cache (a cache of
// its own here) and writes the same bytes; --stats counts the files and the cached ones.
TEST(TextureCli, ASecondRenderTakesItsTextureFromTheCache)
{
    const fs::path work = test::temp_dir();
    const std::string env = "CLSHADE_CACHE_DIR='" + (work / "cache").string() + "'";
    const std::string args = "render '" + (test::source_dir() / "meshes/spot_textured.json").string() +
                             "' --size 64x48 -o ";
    ASSERT_EQ(test::clshade_in(work, args + "a.png --stats a.json", nullptr, env), 0);
    ASSERT_EQ(test::clshade_in(work, args + "b.png --stats b.json", nullptr, env), 0);
    const nlohmann::json a = test::read_json(work / "a.json"), b = test::read_json(work / "b.json");
    EXPECT_EQ(a["texture_files"], 1);
    EXPECT_EQ(a["textures_from_cache"], 0);
    EXPECT_EQ(b["texture_files"], 1);
    EXPECT_EQ(b["textures_from_cache"], 1);
    EXPECT_EQ(test::read_file(work / "a.png"), test::read_file(work / "b.png"));
}

} // namespace
} // namespace clshade
