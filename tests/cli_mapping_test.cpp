// Surface mapping through the clshade executable: every technique rendered end to end
// (meshes from OBJ files, tangents on the host, the G-buffer's tangent planes) with its
// error against the double reference in the stats, the G-buffer EXR's T channels, the
// unmapped path unchanged, per-vertex mode ignoring mapping, and bad input.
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


// Bricks: a grey height map (mortar 0.1, bricks 0.9 with bevels) and its RGB normal map,
// 64 x 32, written as PNG (the first row of the file is the top of the image).
void write_brick_maps(const fs::path& dir)
{
    const int w = 64, h = 32;
    auto height = [&](int i, int j) {
        i = (i % w + w) % w, j = (j % h + h) % h;
        const int row = j / 8, x = (i + (row % 2) * 16) % 32, y = j % 8;
        const int edge = std::min({x, 31 - x, y, 7 - y});
        return edge == 0 ? 0.1 : edge == 1 ? 0.5 : 0.9;
    };
    std::vector<uint8_t> grey, rgb;
    for (int r = 0; r < h; ++r)
        for (int i = 0; i < w; ++i) {
            const int j = h - 1 - r; // rows bottom-up in uv
            grey.push_back(static_cast<uint8_t>(std::lround(height(i, j) * 255)));
            const double hu = (height(i + 1, j) - height(i - 1, j)) / 2, hv = (height(i, j + 1) - height(i, j - 1)) / 2;
            const double len = std::sqrt(hu * hu + hv * hv + 1);
            for (double c : {-hu / len, -hv / len, 1 / len})
                rgb.push_back(static_cast<uint8_t>(std::lround((0.5 + 0.5 * c) * 255)));
        }
    test::write_png(dir / "height.png", w, h, 1, grey);
    test::write_png(dir / "normal.png", w, h, 3, rgb);
    std::vector<uint8_t> base;
    for (int i = 0; i < 16 * 16; ++i)
        base.insert(base.end(), {static_cast<uint8_t>(150 + i % 7 * 10), static_cast<uint8_t>(80 + i % 5 * 9), 60});
    test::write_png(dir / "base.png", 16, 16, 3, base);
}

// A folder with a quad (quad.obj), a sphere (sphere.obj), the same quad without texture
// coordinates (plain.obj) and the brick maps.
fs::path mapping_dir()
{
    const fs::path dir = test::temp_dir();
    write_obj(test::make_quad(-1, -1, 1, 1, 4), dir / "quad.obj");
    write_obj(make_uv_sphere(16, 32, 0.6f), dir / "sphere.obj");
    test::write_file(dir / "plain.obj", "v -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nf 1 2 3\nf 1 3 4\n");
    write_brick_maps(dir);
    return dir;
}

// A tilted quad (seen at an angle: the shifts of parallax and relief show) with material
// `mapped`, and a sphere with a second, unmapped material.
json mapped_scene(const json& mapped, const std::string& mesh = "quad.obj")
{
    json s = json::parse(R"({
        "image": {"width": 96, "height": 72, "background": [0, 0, 0.2, 1]},
        "camera": {"eye": [0, 0, 3], "target": [0, 0, 0], "fovy_deg": 50},
        "lights": [{"position": [1, 1, 2, 1], "ambient": [0.1, 0.1, 0.1, 0], "attenuation": [1, 0.1, 0]},
                   {"position": [-1, 0.3, 1, 0], "diffuse": [0.4, 0.4, 0.5, 0]}],
        "materials": [{"name": "plain", "Kd": [0.2, 0.6, 0.3, 0]}],
        "objects": [{"mesh": "MESH", "material": "m", "transform": {"rotate": [1, 0.3, 0, -40]}},
                    {"mesh": "sphere.obj", "material": "plain", "transform": {"translate": [0.9, 0.6, 0.3]}}]})");
    s["objects"][0]["mesh"] = mesh;
    json m = mapped;
    m["name"] = "m";
    s["materials"].push_back(m);
    return s;
}

json render_stats(const fs::path& dir, const json& scene, const std::string& out, const std::string& extra = "")
{
    test::write_file(dir / "s.json", scene.dump());
    const CliRun r = run_clshade("render " + (dir / "s.json").string() + " -o " + (dir / out).string() + " --stats " +
                                 (dir / "st.json").string() + " " + extra);
    EXPECT_EQ(r.status, 0) << r.output;
    return r.status == 0 ? json::parse(std::ifstream(dir / "st.json")) : json();
}

TEST(MappingCli, EveryTechniqueRendersAndReportsItsErrorAgainstTheReference)
{
    // The error against the double reference (tests/kernel_mapping_test.cpp for the
    // tolerances): float rounding for the techniques without a search; occlusion and
    // relief may move a few pixels by a layer, so their bound is on the RMS error. The
    // image is float (EXR), which the error is measured on: one kernel build per technique.
    const fs::path dir = mapping_dir();
    struct Case {
        json material;
        const char* flag;
    };
    const json base = {{"base_map", "base.png"}, {"Ks", {0.4, 0.4, 0.4, 0}}};
    for (const Case& c : {
             Case{{{"normal_map", "normal.png"}, {"mapping", "normal"}}, "-DCLS_MAP_NORMAL"},
             Case{{{"height_map", "height.png"}, {"mapping", "bump"}, {"bump_multiplier", 0.05}}, "-DCLS_MAP_BUMP"},
             Case{{{"height_map", "height.png"}, {"mapping", "parallax"}, {"normal_map", "normal.png"}},
                  "-DCLS_MAP_PARALLAX"},
             Case{{{"height_map", "height.png"}, {"mapping", "occlusion"}, {"height_scale", 0.08}}, "-DCLS_MAP_OCCLUSION"},
             Case{{{"height_map", "height.png"}, {"mapping", "relief"}, {"normal_map", "normal.png"}}, "-DCLS_MAP_RELIEF"},
         }) {
        json material = base;
        material.update(c.material);
        const json stats = render_stats(dir, mapped_scene(material), "out.exr", "--reference");
        ASSERT_FALSE(stats.is_null());
        const std::string technique = c.material["mapping"];
        EXPECT_NE(stats["variant"].get<std::string>().find(c.flag), std::string::npos) << stats["variant"];
        const json& e = stats["reference"];
        EXPECT_GT(e["samples"].get<int>(), 1500) << technique;
        EXPECT_EQ(e["non_finite"].get<int>(), 0) << technique;
        std::printf("%-9s max_abs %.3g rmse %.3g\n", technique.c_str(), e["max_abs"].get<double>(),
                    e["rmse"].get<double>());
        if (technique == "occlusion" || technique == "relief")
            EXPECT_LT(e["rmse"].get<double>(), 1e-3) << technique << " " << e.dump();
        else
            EXPECT_LT(e["max_abs"].get<double>(), 1e-4) << technique << " " << e.dump();
    }
}

TEST(MappingCli, MappingChangesTheImageWhereTheMappedMaterialIs)
{
    const fs::path dir = mapping_dir();
    render_stats(dir, mapped_scene({{"base_map", "base.png"}}), "plain.exr");
    render_stats(
        dir,
        mapped_scene(
            {{"base_map", "base.png"}, {"height_map", "height.png"}, {"mapping", "relief"}, {"height_scale", 0.1}}),
        "relief.exr");
    const Image a = read_image_float(dir / "plain.exr"), b = read_image_float(dir / "relief.exr");
    size_t changed = 0, sphere_same = 0;
    for (int y = 0; y < a.height; ++y)
        for (int x = 0; x < a.width; ++x) {
            const size_t i = a.index(x, y);
            changed += std::fabs(a.r[i] - b.r[i]) > 1e-3f;
            // The sphere's pixels (green-dominated, unmapped) keep their colour exactly.
            if (a.g[i] > a.r[i] + 0.1f && a.g[i] > a.b[i])
                sphere_same += a.r[i] == b.r[i] && a.g[i] == b.g[i] && a.b[i] == b.b[i];
        }
    EXPECT_GT(changed, 300u);
    EXPECT_GT(sphere_same, 100u);
}

TEST(MappingCli, GbufferExrCarriesTheTangentsAndShadeReproducesTheRender)
{
    const fs::path dir = mapping_dir();
    const json scene =
        mapped_scene({{"height_map", "height.png"}, {"normal_map", "normal.png"}, {"mapping", "occlusion"}});
    render_stats(dir, scene, "a.exr", "--gbuffer-out " + (dir / "gb.exr").string());
    auto in = OIIO::ImageInput::open((dir / "gb.exr").string());
    ASSERT_TRUE(in);
    const std::vector<std::string> names = in->spec().channelnames;
    for (const char* t : {"T.X", "T.Y", "T.Z", "T.W"})
        EXPECT_NE(std::find(names.begin(), names.end(), t), names.end()) << t;
    in->close();
    const CliRun b = run_clshade("shade " + (dir / "gb.exr").string() + " " + (dir / "s.json").string() + " -o " +
                                 (dir / "b.exr").string());
    ASSERT_EQ(b.status, 0) << b.output;
    const Image x = read_image_float(dir / "a.exr"), y = read_image_float(dir / "b.exr");
    ASSERT_EQ(x.r.size(), y.r.size());
    for (size_t i = 0; i < x.r.size(); ++i)
        ASSERT_EQ(x.r[i], y.r[i]) << i;

    // An unmapped scene writes no T channels; shading that G-buffer with a mapped scene is
    // an error, with the plain scene it is not.
    render_stats(dir, mapped_scene({{"Kd", {1, 1, 1, 0}}}), "c.exr", "--gbuffer-out " + (dir / "plain.exr").string());
    auto plain = OIIO::ImageInput::open((dir / "plain.exr").string());
    ASSERT_TRUE(plain);
    const std::vector<std::string> plain_names = plain->spec().channelnames;
    EXPECT_EQ(std::find(plain_names.begin(), plain_names.end(), "T.X"), plain_names.end());
    plain->close();
    test::write_file(dir / "mapped.json", scene.dump());
    const CliRun c = run_clshade("shade " + (dir / "plain.exr").string() + " " + (dir / "mapped.json").string() +
                                 " -o " + (dir / "d.png").string());
    EXPECT_EQ(c.status, 2) << c.output;
    EXPECT_NE(c.output.find("no tangent planes (T.X T.Y T.Z T.W)"), std::string::npos) << c.output;
    EXPECT_FALSE(fs::exists(dir / "d.png"));
}

TEST(MappingCli, MirroredUvsGiveNegativeHandednessInTheGbuffer)
{
    // A strip x in [-1, 1] with u = |x| (the left half mirrored), seen head-on: the
    // G-buffer's tangent is dP/du = (-1, 0, 0) with T.W = -1 left of the mirror line and
    // (1, 0, 0) with T.W = +1 right of it (the camera's view matrix is a translation).
    const fs::path dir = mapping_dir();
    test::write_file(dir / "mirror.obj", "v -1 -1 0\nv 0 -1 0\nv 1 -1 0\nv -1 1 0\nv 0 1 0\nv 1 1 0\n"
                                         "vt 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvt 1 1\nvn 0 0 1\n"
                                         "f 1/1/1 2/2/1 5/5/1\nf 1/1/1 5/5/1 4/4/1\n"
                                         "f 2/2/1 3/3/1 6/6/1\nf 2/2/1 6/6/1 5/5/1\n");
    json scene = mapped_scene({{"normal_map", "normal.png"}, {"mapping", "normal"}}, "mirror.obj");
    scene["objects"] = json::array({scene["objects"][0]});
    scene["objects"][0].erase("transform");
    render_stats(dir, scene, "m.png", "--gbuffer-out " + (dir / "gb.exr").string());
    auto in = OIIO::ImageInput::open((dir / "gb.exr").string());
    ASSERT_TRUE(in);
    const OIIO::ImageSpec spec = in->spec();
    std::vector<float> pixels(static_cast<size_t>(spec.width) * spec.height * spec.nchannels);
    ASSERT_TRUE(in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, pixels.data()));
    const auto channel = [&](const char* name) {
        return static_cast<int>(std::find(spec.channelnames.begin(), spec.channelnames.end(), name) -
                                spec.channelnames.begin());
    };
    const int a = channel("A"), tx = channel("T.X"), tw = channel("T.W");
    ASSERT_LT(tw, spec.nchannels);
    size_t left = 0, right = 0;
    const int y = spec.height / 2;
    for (int x = 0; x < spec.width; ++x) {
        const float* p = &pixels[(static_cast<size_t>(y) * spec.width + x) * spec.nchannels];
        if (p[a] < 0.5f || std::abs(x + 0.5 - spec.width / 2.0) < 1.5)
            continue; // uncovered, or at the mirror line
        const bool is_left = x + 0.5 < spec.width / 2.0;
        EXPECT_EQ(p[tw], is_left ? -1.0f : 1.0f) << x;
        EXPECT_NEAR(p[tx], is_left ? -1.0f : 1.0f, 1e-6) << x;
        (is_left ? left : right) += 1;
    }
    EXPECT_GT(left, 10u);
    EXPECT_GT(right, 10u);
}

TEST(MappingCli, SceneWithoutMappingRendersTheSameBytesAndKernel)
{
    // Maps named but "mapping": "none": the unmapped render, byte for byte, and the same
    // kernel build.
    const fs::path dir = mapping_dir();
    const json a = render_stats(dir, mapped_scene({{"base_map", "base.png"}}), "a.png");
    const json b = render_stats(dir,
                                mapped_scene({{"base_map", "base.png"},
                                              {"height_map", "height.png"},
                                              {"normal_map", "normal.png"},
                                              {"mapping", "none"}}),
                                "b.png");
    EXPECT_EQ(a["variant"], b["variant"]);
    EXPECT_EQ(a["variant"].get<std::string>().find("CLS_MAP"), std::string::npos);
    const std::string ba = test::read_file(dir / "a.png"), bb = test::read_file(dir / "b.png");
    EXPECT_FALSE(ba.empty());
    EXPECT_TRUE(ba == bb) << "the PNG files differ";
}

TEST(MappingCli, PerVertexModeIgnoresTheMapping)
{
    // Gouraud shading lights the vertices: the mapped material renders as without mapping.
    const fs::path dir = mapping_dir();
    json mapped = mapped_scene({{"base_map", "base.png"}, {"height_map", "height.png"}, {"mapping", "relief"}});
    json unmapped = mapped_scene({{"base_map", "base.png"}});
    mapped["shading"] = unmapped["shading"] = {{"mode", "vertex"}};
    render_stats(dir, mapped, "a.exr");
    render_stats(dir, unmapped, "b.exr");
    const Image x = read_image_float(dir / "a.exr"), y = read_image_float(dir / "b.exr");
    ASSERT_EQ(x.r.size(), y.r.size());
    for (size_t i = 0; i < x.r.size(); ++i)
        ASSERT_EQ(x.r[i], y.r[i]) << i;
    // Compare mode shades the pixels with mapping and shows the difference.
    mapped["shading"] = {{"mode", "compare"}};
    const json c = render_stats(dir, mapped, "c.png");
    EXPECT_NE(c["variant"].get<std::string>().find("-DCLS_MAP_RELIEF"), std::string::npos);
}

TEST(MappingCli, WorldSpaceShadingAgreesWithViewSpace)
{
    // The tangents follow the objects into either shading space (the model matrix, or the
    // model-view matrix): both spaces give the same image to float rounding.
    const fs::path dir = mapping_dir();
    json scene = mapped_scene({{"base_map", "base.png"},
                               {"height_map", "height.png"},
                               {"normal_map", "normal.png"},
                               {"mapping", "parallax"},
                               {"height_scale", 0.1}});
    render_stats(dir, scene, "view.exr");
    scene["shading"] = {{"space", "world"}};
    render_stats(dir, scene, "world.exr");
    const Image a = read_image_float(dir / "view.exr"), b = read_image_float(dir / "world.exr");
    ASSERT_EQ(a.r.size(), b.r.size());
    double worst = 0;
    for (size_t i = 0; i < a.r.size(); ++i)
        worst = std::max({worst, double(std::fabs(a.r[i] - b.r[i])), double(std::fabs(a.g[i] - b.g[i])),
                          double(std::fabs(a.b[i] - b.b[i]))});
    std::printf("view against world space, parallax with a normal map: max %.3g\n", worst);
    EXPECT_LT(worst, 1e-4); // measured: 1.4e-6
}

TEST(MappingCli, BadInputNamesTheFileMaterialFieldAndExpectation)
{
    const fs::path dir = mapping_dir();
    struct Case {
        json scene;
        std::string message;
    };
    const std::string s = (dir / "s.json").string();
    for (const Case& c : {
             Case{mapped_scene({{"height_map", "height.png"}, {"mapping", "bump"}}, "plain.obj"),
                  s + ": objects[0]: the mesh \"" + (dir / "plain.obj").string() +
                      "\" has no texture coordinates, but its material \"m\" has a mapping \"bump\""},
             Case{mapped_scene({{"height_map", "missing.png"}, {"mapping", "parallax"}}),
                  s + ": materials[1] \"m\".height_map: \"" + (dir / "missing.png").string() + "\": no such file"},
             Case{mapped_scene({{"mapping", "normal"}}),
                  s + ": materials[1].mapping (material \"m\"): got \"normal\", expected a normal_map too"},
             Case{mapped_scene({{"height_map", "height.png"}, {"mapping", "relief"}, {"layers", 300}}),
                  s + ": materials[1].layers (material \"m\"): got 300, expected a whole number from 1 to 256"},
         }) {
        test::write_file(dir / "s.json", c.scene.dump());
        const CliRun r = run_clshade("render " + s + " -o " + (dir / "bad.png").string());
        EXPECT_EQ(r.status, 2) << r.output;
        EXPECT_NE(r.output.find(c.message), std::string::npos) << r.output << "\nexpected: " << c.message;
        EXPECT_FALSE(fs::exists(dir / "bad.png"));
    }
}

} // namespace
} // namespace clshade
