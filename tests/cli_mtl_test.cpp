// OBJ + MTL scenes through the clshade executable: two usemtl materials of different Kd
// side by side, one of them masked by a map_d opacity texture, and the errors for a bad
// number and an unknown usemtl name; per-vertex shading of faces of two materials that
// share vertices (split where the materials meet).
// Missing MTL files and maps are warnings (cli_exporters_test.cpp).
//
// The scene is lit so that each pixel's colour is its Kd, derived by hand: one directional
// light along the view direction (0, 0, 1) with diffuse 1 and no ambient or specular, the
// quads facing the camera (normal (0, 0, 1), N.L = 1), and the materials' Ks 0 and Ke 0:
// colour = Ke + Kd * Ld * max(N.L, 0) = Kd; alpha = Ke's alpha = d = 1.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include <OpenImageIO/imageio.h>

#include "tests/test_support.h"

namespace clshade {
namespace {

using test::read_rgba8;
using test::Rgba8Pixels;
namespace fs = std::filesystem;

// Two unit quads at z = 0: x in [-1, 0] with usemtl red, x in [0, 1] with usemtl green,
// each with u = x - x0 (0 to 1 across the quad). green's map_d is 2x1, opaque left, clear
// right, clamped: opacity 1 for u <= 0.25, 0 for u >= 0.75, 0.5 at u = 0.5 (linear).
struct MtlFolder {
    fs::path dir = test::temp_dir();
    MtlFolder()
    {
        test::write_file(dir / "two.obj", "mtllib two.mtl\n"
                                          "v -1 -0.5 0\nv 0 -0.5 0\nv 0 0.5 0\nv -1 0.5 0\n"
                                          "v 0 -0.5 0\nv 1 -0.5 0\nv 1 0.5 0\nv 0 0.5 0\n"
                                          "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n"
                                          "usemtl red\nf 1/1 2/2 3/3 4/4\n"
                                          "usemtl green\nf 5/1 6/2 7/3 8/4\n");
        write_mtl("newmtl red\nKa 0 0 0\nKd 0.8 0.2 0.1\nKs 0 0 0\n"
                  "newmtl green\nKa 0 0 0\nKd 0.1 0.7 0.3\nKs 0\nmap_d -clamp on opacity.png\n");
        test::write_png(dir / "opacity.png", 2, 1, 1, {255, 0});
    }
    void write_mtl(const std::string& text) const { test::write_file(dir / "two.mtl", text); }
    fs::path scene(const std::string& materials = "[]", const std::string& object_extra = "",
                   const std::string& top_extra = "") const
    {
        return test::write_file(dir / "s.json",
                                "{" + top_extra + R"("image": {"width": 80, "height": 60, "background": [0, 0, 1, 1]},
            "camera": {"eye": [0, 0, 3], "target": [0, 0, 0], "fovy_deg": 50},
            "lights": [{"position": [0, 0, 1, 0], "ambient": [0, 0, 0, 0], "diffuse": [1, 1, 1, 1],
                        "specular": [0, 0, 0, 0]}],
            "materials": )" + materials +
                                    R"(, "objects": [{"mesh": "two.obj")" + object_extra + "}]}");
    }
    int render(std::string* output) const
    {
        return test::run_command(std::string(test::clshade_binary()) + " render " + (dir / "s.json").string() +
                                     " -o " + (dir / "out.png").string(),
                                 output);
    }
};

// The pixel whose centre sees world point (x, y, 0): the camera's half height at z = 0
// is 3 tan(25 deg), its half width that times 80/60.
void pixel_of(double x, double y, int& px, int& py)
{
    const double half_h = 3 * std::tan(25.0 * M_PI / 180), half_w = half_h * 80 / 60;
    px = static_cast<int>(std::floor(40 + x / half_w * 40));
    py = static_cast<int>(std::floor(30 - y / half_h * 30));
}

void expect_colour(const Rgba8Pixels& image, double x, double y, const double (&rgb)[3], const char* what)
{
    int px, py;
    pixel_of(x, y, px, py);
    const uint8_t* p = image.at(px, py);
    for (int c = 0; c < 3; ++c)
        EXPECT_NEAR(p[c], rgb[c] * 255, 1.0) << what << " at pixel " << px << ", " << py << " channel " << c;
    EXPECT_EQ(p[3], 255) << what;
}

TEST(MtlCli, EachUsemtlMaterialHasItsKdAndMapDDiscards)
{
    const MtlFolder f;
    f.scene();
    std::string output;
    ASSERT_EQ(f.render(&output), 0) << output;
    const Rgba8Pixels image = read_rgba8(f.dir / "out.png");
    ASSERT_EQ(image.width, 80);
    expect_colour(image, -0.5, 0, {0.8, 0.2, 0.1}, "red");
    expect_colour(image, -0.9, 0.3, {0.8, 0.2, 0.1}, "red");
    expect_colour(image, 0.1, 0, {0.1, 0.7, 0.3}, "green, opaque (u = 0.1)");
    expect_colour(image, 0.3, -0.3, {0.1, 0.7, 0.3}, "green, opaque (u = 0.3)");
    expect_colour(image, 0.7, 0, {0, 0, 1}, "green, discarded (u = 0.7): the background");
    expect_colour(image, 0.9, 0.3, {0, 0, 1}, "green, discarded (u = 0.9): the background");
    expect_colour(image, 0, 0.8, {0, 0, 1}, "above the quads: the background");
}

TEST(MtlCli, SceneMaterialOverridesTheMtlMaterial)
{
    const MtlFolder f;
    f.scene(R"([{"name": "red", "from_mtl": "two.mtl", "Kd": [1, 1, 0, 0]}])");
    std::string output;
    ASSERT_EQ(f.render(&output), 0) << output;
    const Rgba8Pixels image = read_rgba8(f.dir / "out.png");
    expect_colour(image, -0.5, 0, {1, 1, 0}, "red overridden to yellow");
    expect_colour(image, 0.1, 0, {0.1, 0.7, 0.3}, "green from the MTL");
    // A material named on the object wins over usemtl: one colour, no mask.
    f.scene(R"([{"name": "grey", "Kd": [0.5, 0.5, 0.5, 0], "Ka": [0, 0, 0, 0], "Ks": [0, 0, 0, 0]}])",
            R"(, "material": "grey")");
    ASSERT_EQ(f.render(&output), 0) << output;
    const Rgba8Pixels grey = read_rgba8(f.dir / "out.png");
    expect_colour(grey, -0.5, 0, {0.5, 0.5, 0.5}, "grey");
    expect_colour(grey, 0.9, 0, {0.5, 0.5, 0.5}, "grey, not masked");
}

// Runs a render that must fail: exit code 2, one line naming `expected`, no image.
void expect_error(const MtlFolder& f, const std::string& expected)
{
    fs::remove(f.dir / "out.png");
    std::string output;
    const int status = f.render(&output);
    EXPECT_EQ(status, 2) << output;
    EXPECT_NE(output.find(expected), std::string::npos) << output;
    EXPECT_FALSE(fs::exists(f.dir / "out.png"));
}

TEST(MtlCli, BadAssetsAreErrorsNamingTheFileAndLine)
{
    const MtlFolder f;
    f.scene();
    f.write_mtl("newmtl red\nKd 0.8 0.2 0.1\nnewmtl green\nNs 1e\n");
    expect_error(f, "two.mtl: line 4: Ns: got \"1e\", expected one finite number from 0 to 1000000");
    f.scene();
    f.write_mtl("newmtl red\nnewmtl blue\n");
    expect_error(f, "two.obj: line 16: usemtl \"green\": no such material in its mtllib, expected one of "
                    "(two.mtl: \"red\", \"blue\")");
}

// The two quads sharing their edge x = 0 (vertices 2 and 3), red and green, no map_d. Lit
// as above, every vertex's colour is its material's Kd, so Gouraud shading gives each quad
// its Kd up to the seam, as per-pixel shading does. Were the seam's vertices not split,
// they would have one of the two colours, and the pixels beside the seam on the other
// side (98 % of their weight on those vertices) would take it.
TEST(MtlCli, VertexModeSplitsVerticesWhereMaterialsMeet)
{
    const MtlFolder f;
    test::write_file(f.dir / "two.obj", "mtllib two.mtl\n"
                                        "v -1 -0.5 0\nv 0 -0.5 0\nv 0 0.5 0\nv -1 0.5 0\nv 1 -0.5 0\nv 1 0.5 0\n"
                                        "usemtl red\nf 1 2 3 4\nusemtl green\nf 2 5 6 3\n");
    f.write_mtl("newmtl red\nKa 0 0 0\nKd 0.8 0.2 0.1\nKs 0 0 0\nnewmtl green\nKa 0 0 0\nKd 0.1 0.7 0.3\nKs 0\n");
    for (const char* mode : {"vertex", "compare"}) {
        SCOPED_TRACE(mode);
        f.scene("[]", "", std::string(R"("shading": {"mode": ")") + mode + R"("}, )");
        std::string output;
        ASSERT_EQ(test::run_command(std::string(test::clshade_binary()) + " render " + (f.dir / "s.json").string() +
                                        " -o " + (f.dir / "out.png").string() + " --stats " +
                                        (f.dir / "stats.json").string(),
                                    &output),
                  0)
            << output;
        const Rgba8Pixels image = read_rgba8(f.dir / (std::string(mode) == "vertex" ? "out.png" : "out.vertex.png"));
        for (double x : {-0.9, -0.5, -0.03})
            expect_colour(image, x, 0.2, {0.8, 0.2, 0.1}, "red");
        for (double x : {0.03, 0.5, 0.9})
            expect_colour(image, x, -0.2, {0.1, 0.7, 0.3}, "green");
        if (std::string(mode) == "compare") {
            // Constant colours: the per-pixel and per-vertex images agree within float rounding.
            const nlohmann::json stats = test::read_json(f.dir / "stats.json");
            EXPECT_EQ(stats["compare"]["frac_over_1_255"], 0.0) << stats["compare"].dump();
            EXPECT_LT(stats["compare"]["max_abs"].get<double>(), 1e-5) << stats["compare"].dump();
        }
    }
}

} // namespace
} // namespace clshade
