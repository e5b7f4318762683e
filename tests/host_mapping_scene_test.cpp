// The surface mapping fields of a material (README, "Scene file"; kernels/surface_mapping.md): their
// defaults, the MTL statements that set them, and the errors for bad values, each naming
// the file, the material, the field, the value and what was expected.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "host/common/errors.h"
#include "host/scene/mtl.h"
#include "host/scene/scene.h"
#include "tests/test_support.h"

namespace clshade {
namespace {

using test::scene_error;
using test::scene_with_materials;
TEST(MappingScene, DefaultsAndFields)
{
    const Scene plain = parse_scene(scene_with_materials(R"({"name": "p"})"), "scene.json", "/s");
    const Material& p = plain.materials[0];
    EXPECT_EQ(p.mapping, SurfaceMapping::None);
    EXPECT_FALSE(p.normal_flip_y);
    EXPECT_EQ(p.bump_multiplier, 1);
    EXPECT_EQ(p.height_scale, 0.05);
    EXPECT_EQ(p.layers, 32);
    EXPECT_EQ(p.refinement, 5);
    EXPECT_FALSE(p.uses_mapping());
    const Scene s = parse_scene(
        scene_with_materials(R"({"name": "r", "normal_map": "n.png", "normal_map_y": "-y", "height_map": "/abs/h.exr",
                          "mapping": "relief", "bump_multiplier": 0.5, "height_scale": 0.1, "layers": 256,
                          "refinement": 0, "wrap": "clamp"})"),
        "scene.json", "/s");
    const Material& r = s.materials[0];
    EXPECT_EQ(r.normal_map, std::filesystem::path("/s/n.png"));
    EXPECT_EQ(r.height_map, std::filesystem::path("/abs/h.exr"));
    EXPECT_TRUE(r.normal_flip_y);
    EXPECT_EQ(r.mapping, SurfaceMapping::Relief);
    EXPECT_EQ(r.bump_multiplier, 0.5);
    EXPECT_EQ(r.height_scale, 0.1);
    EXPECT_EQ(r.layers, 256);
    EXPECT_EQ(r.refinement, 0);
    EXPECT_EQ(r.wrap, WrapMode::Clamp); // wrap applies to the maps of a mapping
    EXPECT_TRUE(r.uses_uvs());
}

TEST(MappingScene, BadValuesNameFileMaterialFieldValueAndExpectation)
{
    struct Case {
        const char* material;
        const char* message;
    };
    for (const Case& c : {
             Case{R"({"name": "w", "mapping": "normal"})",
                  R"(scene.json: materials[0].mapping (material "w"): got "normal", expected a normal_map too)"},
             Case{R"({"name": "w", "mapping": "bump", "normal_map": "n.png"})",
                  R"(materials[0].mapping (material "w"): got "bump", expected a height_map too)"},
             Case{R"({"name": "w", "mapping": "parallax"})", R"(got "parallax", expected a height_map too)"},
             Case{R"({"name": "w", "mapping": "occlusion"})", R"(got "occlusion", expected a height_map too)"},
             Case{R"({"name": "w", "mapping": "relief"})", R"(got "relief", expected a height_map too)"},
             Case{R"({"name": "w", "mapping": "steep", "height_map": "h.png"})",
                  R"(materials[0].mapping (material "w"): got "steep", expected one of "none" "normal" "bump" "parallax" "occlusion" "relief")"},
             Case{R"({"name": "w", "normal_map": "n.png", "normal_map_y": "y"})",
                  R"(materials[0].normal_map_y (material "w"): got "y", expected one of "+y" "-y")"},
             Case{R"({"name": "w", "height_map": "h.png", "layers": 0})",
                  R"(materials[0].layers (material "w"): got 0, expected a whole number from 1 to 256)"},
             Case{R"({"name": "w", "height_map": "h.png", "layers": 257})", R"(got 257, expected a whole number from 1 to 256)"},
             Case{R"({"name": "w", "height_map": "h.png", "layers": 2.5})", R"(got 2.5, expected a whole number from 1 to 256)"},
             Case{R"({"name": "w", "height_map": "h.png", "refinement": 17})",
                  R"(materials[0].refinement (material "w"): got 17, expected a whole number from 0 to 16)"},
             Case{R"({"name": "w", "height_map": "h.png", "height_scale": -0.1})",
                  R"(materials[0].height_scale (material "w"): got -0.1, expected a finite number >= 0)"},
             Case{R"({"name": "w", "height_map": "h.png", "bump_multiplier": 0})",
                  R"(materials[0].bump_multiplier (material "w"): got 0, expected a finite number > 0)"},
             Case{R"({"name": "w", "height_map": "h.png", "bump_multiplier": -1})", R"(got -1, expected a finite number > 0)"},
             Case{R"({"name": "w", "normal_map": ""})",
                  R"(materials[0].normal_map (material "w"): got "", expected an image file path)"},
             Case{R"({"name": "w", "layers": 8})", "layers only together with height_map (the material has none)"},
             Case{R"({"name": "w", "normal_map_y": "-y"})", "normal_map_y only together with normal_map"},
         }) {
        const std::string e = scene_error(scene_with_materials(c.material));
        EXPECT_NE(e.find(c.message), std::string::npos) << c.material << "\n  -> " << e;
        EXPECT_EQ(e.rfind("scene.json: ", 0), 0u) << e;
    }
}

TEST(MappingScene, MtlNormAndBumpChooseTheDefaultTechnique)
{
    const auto dir = test::temp_dir();
    test::write_file(dir / "n.png", "not read here");
    test::write_file(dir / "h.png", "not read here");
    const MtlLibrary lib = parse_mtl("newmtl normal\nnorm n.png\n"
                                     "newmtl bump\nmap_bump -bm 0.3 h.png\n"
                                     "newmtl both\nbump h.png\nnorm n.png\n"
                                     "newmtl plain\nKd 1 1 1\n",
                                     dir / "lib.mtl");
    ASSERT_EQ(lib.materials.size(), 4u);
    EXPECT_EQ(lib.materials[0].mapping, SurfaceMapping::Normal);
    EXPECT_EQ(lib.materials[1].mapping, SurfaceMapping::Bump);
    EXPECT_EQ(lib.materials[1].bump_multiplier, 0.3);
    EXPECT_EQ(lib.materials[2].mapping, SurfaceMapping::Normal); // norm wins (kernels/surface_mapping.md, "Degenerate cases")
    EXPECT_EQ(lib.materials[3].mapping, SurfaceMapping::None);
    // A scene's from_mtl override may choose another technique, or none.
    test::write_file(dir / "lib.mtl", "newmtl both\nbump h.png\nnorm n.png\n");
    const Scene s = parse_scene(nlohmann::json::parse(R"({"objects": [{"mesh": "m.obj"}], "materials": [
        {"name": "both", "from_mtl": "lib.mtl", "mapping": "parallax", "height_scale": 0.02}]})"),
                                "scene.json", dir);
    EXPECT_EQ(s.materials[0].mapping, SurfaceMapping::Parallax);
    EXPECT_EQ(s.materials[0].height_scale, 0.02);
    EXPECT_EQ(s.materials[0].normal_map, dir / "n.png");
}

TEST(MappingScene, MtlBumpMultiplierMustBePositive)
{
    const auto dir = test::temp_dir();
    test::write_file(dir / "h.png", "not read here");
    try {
        parse_mtl("newmtl wall\nmap_bump -bm 0 h.png\n", dir / "lib.mtl");
        FAIL() << "expected an error";
    } catch (const InputError& e) {
        const std::string m = e.what();
        EXPECT_NE(m.find("lib.mtl: line 2: map_bump: got \"-bm 0\" (material \"wall\"), expected a finite number > 0 after -bm"),
                  std::string::npos)
            << m;
    }
}

} // namespace
} // namespace clshade
