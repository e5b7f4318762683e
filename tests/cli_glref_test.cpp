// clshade's images against an independent OpenGL implementation (Mesa's llvmpipe through
// OSMesa, bench/glref) running the classic GLSL shaders, on a real mesh nobody here made
// (meshes/spot.obj, Keenan Crane's public-domain cow).
//
// Tolerances (issue 2): on the pixels both cover, colour within 2/255 on at least 99.9 %
// of them; coverage differs on at most 0.5 % of the covered pixels (edge pixels).
#include <gtest/gtest.h>

#include "host/image_compare.h"
#include "tests/test_support.h"

namespace clshade::test {
namespace {

constexpr double kMinWithin = 0.999;
constexpr double kMaxCoverageMismatch = 0.005;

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
  "objects": [{"mesh": ")" + (source_dir() / "meshes/spot.obj").string() +
           R"(", "material": "clay", "transform": {"rotate": [0, 1, 0, 150]}}],
  "shading": {"mode": ")" + mode + R"("}
})";
}

ImageAgreement render_both(const std::string& mode, const std::string& extra_light)
{
    auto dir = temp_dir();
    auto scene = write_file(dir / "scene.json", scene_text(mode, extra_light));
    std::string out;
    EXPECT_EQ(run_command(std::string(clshade_binary()) + " render " + scene.string() + " -o " +
                              (dir / "clshade.png").string(), &out), 0) << out;
    EXPECT_EQ(run_command(glref_binary() + " " + scene.string() + " --mode " + mode + " -o " +
                              (dir / "gl.png").string(), &out), 0) << out;
    ImageAgreement a = compare_rgba8_files(dir / "gl.png", dir / "clshade.png", 0xFF000000u, 2);
    std::cout << "[agreement " << mode << "] " << a.summary() << "\n";
    return a;
}

TEST(OpenGLAgreement, PerPixelMatchesLlvmpipeOnSpot)
{
    ASSERT_FALSE(glref_binary().empty()) << "clshade-glref is built with CLSHADE_GLREF=ON";
    ImageAgreement a = render_both("pixel", R"(, {"position": [-1, 0.5, 1, 0], "space": "view",
        "ambient": [0, 0, 0, 0], "diffuse": [0.2, 0.25, 0.4, 0], "specular": [0.2, 0.2, 0.3, 0]})");
    EXPECT_GT(a.covered_both, 20000u);
    EXPECT_GE(a.fraction_within(), kMinWithin);
    EXPECT_LE(a.fraction_coverage_mismatch(), kMaxCoverageMismatch);
}

} // namespace
} // namespace clshade::test
