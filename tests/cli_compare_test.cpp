// `clshade render --mode pixel|vertex|compare` end to end: the files compare mode writes,
// the `compare` statistics, --reference in vertex mode, the mode from the scene file, and
// a bad mode refused without output.
#include <gtest/gtest.h>

#include <fstream>

#include <nlohmann/json.hpp>

#include "host/image/image.h"
#include "tests/test_support.h"

namespace clshade::test {
namespace {

// A coarse sphere (so that Gouraud visibly differs) lit by a point light near it.
std::filesystem::path write_scene(const std::filesystem::path& dir, const std::string& shading = "")
{
    const auto mesh = write_obj(make_uv_sphere(10, 20), dir / "sphere.obj");
    return write_file(dir / "scene.json", R"({
  "image": {"width": 160, "height": 120, "background": [0, 0, 0, 1]},
  "camera": {"eye": [0, 0, 3], "target": [0, 0, 0], "up": [0, 1, 0], "fovy_deg": 45, "near": 0.1, "far": 10},
  "lights": [{"position": [0.6, 0.8, 1.6, 1], "space": "world", "ambient": [0.1, 0.1, 0.1, 1]}],
  "materials": [{"name": "m", "Kd": [0.7, 0.45, 0.3, 0], "Ks": [0.6, 0.6, 0.6, 0], "shininess": 40}],
  "objects": [{"mesh": ")" + mesh.string() + R"(", "material": "m"}])" +
                                            (shading.empty() ? "" : ",\n  \"shading\": " + shading) + "\n}\n");
}

int run_render(const std::string& args, std::string* output)
{
    return run_command(std::string(clshade_binary()) + " render " + args, output);
}

TEST(CliCompare, WritesThePerPixelAndGouraudImagesTheHeatMapAndTheStatistics)
{
    const auto dir = temp_dir();
    const auto scene = write_scene(dir);
    std::string out;
    ASSERT_EQ(run_render(scene.string() + " -o " + (dir / "out.png").string() + " --mode compare --stats " +
                             (dir / "stats.json").string(),
                         &out),
              0)
        << out;
    for (const char* name : {"out.png", "out.vertex.png", "out.diff.png", "stats.json"})
        EXPECT_TRUE(std::filesystem::exists(dir / name)) << name;
    const Image pixel = read_image_float(dir / "out.png");
    const Image vertex = read_image_float(dir / "out.vertex.png");
    const Image diff = read_image_float(dir / "out.diff.png");
    EXPECT_EQ(pixel.width, 160);
    EXPECT_EQ(vertex.width, 160);
    EXPECT_EQ(vertex.height, 120);
    EXPECT_EQ(diff.width, 160);
    EXPECT_GT(diff.height, 120); // the legend band

    const nlohmann::json stats = test::read_json(dir / "stats.json");
    EXPECT_EQ(stats["mode"], "compare");
    ASSERT_TRUE(stats.contains("compare")) << stats.dump(2);
    const nlohmann::json& c = stats["compare"];
    for (const char* key : {"rmse", "max_abs", "psnr_db", "frac_over_1_255", "frac_over_8_255"})
        EXPECT_TRUE(c.contains(key) && c[key].is_number()) << key;
    EXPECT_GT(c["rmse"].get<double>(), 1e-3); // 10 x 20 sphere: Gouraud differs visibly
    EXPECT_GE(c["max_abs"].get<double>(), c["rmse"].get<double>());
    EXPECT_GE(c["frac_over_1_255"].get<double>(), c["frac_over_8_255"].get<double>());
    EXPECT_LE(c["frac_over_1_255"].get<double>(), 1.0);
    EXPECT_EQ(c["pixels"], stats["pixels_covered"]);
    for (const char* path : {"pixel", "vertex"}) {
        ASSERT_TRUE(c.contains(path)) << path;
        EXPECT_TRUE(c[path]["raster_ms"].is_number());
        EXPECT_TRUE(c[path]["shade_ms"].is_number());
        EXPECT_TRUE(c[path]["total_ms"].is_number());
    }
    EXPECT_TRUE(c["vertex"]["vertex_kernel_ms"].is_number());
    EXPECT_TRUE(c["vertex"]["interpolate_ms"].is_number());
    // 11 x 21 grid vertices, less the two the sphere's triangles never use (OpenMesh drops them).
    EXPECT_EQ(c["vertex"]["vertices"], 11 * 21 - 2);
}

TEST(CliCompare, ExrOutputKeepsItsExtensionForTheGouraudImage)
{
    const auto dir = temp_dir();
    const auto scene = write_scene(dir);
    std::string out;
    ASSERT_EQ(run_render(scene.string() + " -o " + (dir / "out.exr").string() + " --mode compare", &out), 0) << out;
    EXPECT_TRUE(std::filesystem::exists(dir / "out.exr"));
    EXPECT_TRUE(std::filesystem::exists(dir / "out.vertex.exr"));
    EXPECT_TRUE(std::filesystem::exists(dir / "out.diff.png"));
}

TEST(CliCompare, VertexModeReportsTheKernelsErrorAgainstTheDoubleReference)
{
    const auto dir = temp_dir();
    const auto scene = write_scene(dir);
    std::string out;
    ASSERT_EQ(run_render(scene.string() + " -o " + (dir / "v.exr").string() + " --mode vertex --reference --stats " +
                             (dir / "stats.json").string(),
                         &out),
              0)
        << out;
    const nlohmann::json stats = test::read_json(dir / "stats.json");
    EXPECT_EQ(stats["mode"], "vertex");
    ASSERT_TRUE(stats.contains("reference")) << stats.dump(2);
    const nlohmann::json& r = stats["reference"];
    EXPECT_GT(r["samples"].get<size_t>(), 1000u);
    EXPECT_LT(r["max_abs"].get<double>(), 1e-5);
    EXPECT_GT(r["psnr_db"].get<double>(), 100.0);
    EXPECT_TRUE(r["worst"].is_object());
    EXPECT_FALSE(std::filesystem::exists(dir / "v.vertex.exr")); // only compare mode writes it
}

TEST(CliCompare, TheSceneFileChoosesTheModeAndTheFlagOverridesIt)
{
    const auto dir = temp_dir();
    const auto scene = write_scene(dir, R"({"mode": "compare"})");
    std::string out;
    ASSERT_EQ(run_render(scene.string() + " -o " + (dir / "a.png").string(), &out), 0) << out;
    EXPECT_TRUE(std::filesystem::exists(dir / "a.vertex.png"));
    EXPECT_TRUE(std::filesystem::exists(dir / "a.diff.png"));
    ASSERT_EQ(run_render(scene.string() + " -o " + (dir / "b.png").string() + " --mode pixel", &out), 0) << out;
    EXPECT_TRUE(std::filesystem::exists(dir / "b.png"));
    EXPECT_FALSE(std::filesystem::exists(dir / "b.vertex.png"));
    EXPECT_FALSE(std::filesystem::exists(dir / "b.diff.png"));
}

TEST(CliCompare, AnUnknownModeIsRefusedWithoutOutput)
{
    const auto dir = temp_dir();
    const auto scene = write_scene(dir);
    std::string out;
    EXPECT_NE(run_render(scene.string() + " -o " + (dir / "x.png").string() + " --mode gouraud", &out), 0);
    EXPECT_NE(out.find("--mode"), std::string::npos) << out;
    EXPECT_FALSE(std::filesystem::exists(dir / "x.png"));
}

} // namespace
} // namespace clshade::test
