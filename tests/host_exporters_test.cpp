// A corpus of OBJ + MTL files as exporters write them (tests/data/exporters/, README.md
// there), each read by the scene parser with the outcome written here by hand: the
// materials' fields are the numbers in the files, the warnings the lines that ask for
// what clshade goes without (line numbers counted in the files).
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "host/common/errors.h"
#include "host/scene/scene.h"
#include "tests/test_support.h"

namespace clshade {
namespace {

namespace fs = std::filesystem;

fs::path corpus_dir(const std::string& folder) { return test::source_dir() / "tests/data/exporters" / folder; }

Scene read_corpus_scene(const std::string& folder, const std::string& obj)
{
    const std::string doc = R"({"objects": [{"mesh": ")" + obj + R"("}]})";
    return parse_scene(nlohmann::json::parse(doc), corpus_dir(folder) / "s.json", corpus_dir(folder));
}

const Material& corpus_material(const Scene& s, const std::string& name)
{
    for (const Material& m : s.materials)
        if (m.name == name)
            return m;
    ADD_FAILURE() << "no material " << name;
    return s.materials[0];
}

bool same_corpus_file(const fs::path& a, const fs::path& b) { return a.lexically_normal() == b.lexically_normal(); }

// Crytek's Sponza as 3ds Max wrote it: CRLF, tab-indented statements, textures\x.png,
// 26 materials, three textures absent (a map_Kd, a map_d and a bump with its map_bump).
TEST(Exporters, SponzaFrom3dsMaxReadsWithOneWarningPerAbsentTexture)
{
    // The files keep their CRLF line ends (.gitattributes: -text).
    ASSERT_NE(test::read_file(corpus_dir("sponza_max") / "sponza.mtl").find("\r\n\tmap_Kd textures\\"),
              std::string::npos);
    const Scene s = read_corpus_scene("sponza_max", "sponza.obj");
    ASSERT_EQ(s.materials.size(), 27u); // the default, then the 26 of the MTL
    const fs::path dir = corpus_dir("sponza_max");
    const std::vector<Warning>& w = s.warnings.list();
    ASSERT_EQ(w.size(), 3u) << s.warnings.to_error().what();
    const std::pair<size_t, std::string> expected[3] = {{31, "map_Kd \"textures\\vase_round.png\""},
                                                        {280, "map_d \"textures\\chain_texture_mask.png\""},
                                                        {347, "map_bump \"textures\\lion_bump.png\""}};
    const char* resolved[3] = {"textures/vase_round.png", "textures/chain_texture_mask.png", "textures/lion_bump.png"};
    for (int i = 0; i < 3; ++i) {
        EXPECT_EQ(fs::path(w[i].file).filename(), "sponza.mtl");
        EXPECT_EQ(w[i].line, expected[i].first);
        EXPECT_NE(w[i].text().find(expected[i].second + " (resolved as " + (dir / resolved[i]).string() +
                                    "): no such file, the map is left out"),
                  std::string::npos)
            << w[i].text();
    }
    // The maps that are there, with the backslash as a separator; those absent left out.
    const Material& bricks = corpus_material(s, "sponza.mtl:bricks");
    EXPECT_TRUE(same_corpus_file(bricks.base_map, dir / "textures/spnza_bricks_a_diff.png"));
    EXPECT_TRUE(same_corpus_file(bricks.height_map, dir / "textures/spnza_bricks_a_bump.png"));
    EXPECT_EQ(bricks.mapping, SurfaceMapping::Bump);
    EXPECT_EQ(bricks.kd, glm::dvec4(0.588, 0.588, 0.588, 0));
    EXPECT_EQ(bricks.ke.w, 1.0); // d 1, then Tr 0
    EXPECT_TRUE(corpus_material(s, "sponza.mtl:leaf").has_mask());
    EXPECT_FALSE(corpus_material(s, "sponza.mtl:vase_round").has_texture());
    EXPECT_FALSE(corpus_material(s, "sponza.mtl:chain").has_mask());
    EXPECT_TRUE(corpus_material(s, "sponza.mtl:chain").has_texture());
    EXPECT_TRUE(corpus_material(s, "sponza.mtl:lion").height_map.empty());
    EXPECT_EQ(corpus_material(s, "sponza.mtl:lion").mapping, SurfaceMapping::None);
    EXPECT_EQ(s.objects[0].face_materials.size(), 26u);
    // --strict's error names every absent texture.
    const std::string strict = s.warnings.to_error().what();
    EXPECT_NE(strict.find("textures\\vase_round.png"), std::string::npos) << strict;
    EXPECT_NE(strict.find("textures\\lion_bump.png"), std::string::npos) << strict;
    EXPECT_NE(strict.find("(--strict: warnings are errors)"), std::string::npos) << strict;
    EXPECT_EQ(strict.find("left out"), std::string::npos) << strict; // refused, not left out
}

// 3ds Max: map_refl, which clshade does not know (a warning), bump -bm, maps\x.png.
TEST(Exporters, MaxMapReflIsOneWarningAndBumpKeepsItsMultiplier)
{
    const Scene s = read_corpus_scene("max_refl", "max_refl.obj");
    ASSERT_EQ(s.warnings.list().size(), 1u) << s.warnings.to_error().what();
    EXPECT_EQ(s.warnings.list()[0].line, 16u);
    EXPECT_NE(s.warnings.list()[0].text().find("map_refl: unknown statement, ignored"), std::string::npos);
    const Material& wood = corpus_material(s, "max_refl.mtl:wood");
    EXPECT_EQ(wood.kd, glm::dvec4(0.6, 0.4, 0.2, 0));
    EXPECT_EQ(wood.shininess, 30);
    EXPECT_TRUE(same_corpus_file(wood.base_map, corpus_dir("max_refl") / "maps/wood.png"));
    EXPECT_TRUE(same_corpus_file(wood.height_map, corpus_dir("max_refl") / "maps/wood_bump.png"));
    EXPECT_EQ(wood.bump_multiplier, 0.5);
    EXPECT_EQ(wood.mapping, SurfaceMapping::Bump);
}

// Blender: comment headers, map_Bump -bm 1.000000, o, s off, a loose edge (l): no warning.
TEST(Exporters, BlenderReadsWithoutWarnings)
{
    const Scene s = read_corpus_scene("blender", "blender.obj");
    EXPECT_TRUE(s.warnings.empty()) << s.warnings.to_error().what();
    const Material& m = corpus_material(s, "blender.mtl:Material");
    EXPECT_EQ(m.kd, glm::dvec4(0.8, 0.2, 0.1, 0));
    EXPECT_EQ(m.ka, glm::dvec4(1, 1, 1, 0));
    EXPECT_EQ(m.shininess, 250);
    EXPECT_EQ(m.bump_multiplier, 1.0);
    EXPECT_TRUE(same_corpus_file(m.height_map, corpus_dir("blender") / "bump.png"));
    EXPECT_TRUE(same_corpus_file(m.base_map, corpus_dir("blender") / "base.png"));
}

// Maya: illum 4, Tf, g default / g pPlane1, initialShadingGroup: no warning.
TEST(Exporters, MayaReadsWithoutWarnings)
{
    const Scene s = read_corpus_scene("maya", "maya.obj");
    EXPECT_TRUE(s.warnings.empty()) << s.warnings.to_error().what();
    EXPECT_EQ(corpus_material(s, "maya.mtl:initialShadingGroup").kd, glm::dvec4(0.5, 0.5, 0.5, 0));
    EXPECT_EQ(corpus_material(s, "maya.mtl:initialShadingGroup").ka, glm::dvec4(0, 0, 0, 0));
}

// A Sketchfab download without its MTL: a warning, and every face takes the default material.
TEST(Exporters, MissingMtllibIsAWarningAndTheDefaultMaterial)
{
    const Scene s = read_corpus_scene("sketchfab", "model.obj");
    ASSERT_EQ(s.warnings.list().size(), 1u);
    const Warning& w = s.warnings.list()[0];
    EXPECT_EQ(fs::path(w.file).filename(), "model.obj");
    EXPECT_EQ(w.line, 2u);
    EXPECT_NE(w.text().find("mtllib \"model.mtl\" (resolved as " + (corpus_dir("sketchfab") / "model.mtl").string() +
                             "): no such file, its materials are left out"),
              std::string::npos)
        << w.text();
    EXPECT_EQ(s.materials.size(), 1u);
    EXPECT_TRUE(s.objects[0].face_materials.empty());
}

// A classic research scene: CRLF, tabs, inline comments, Tr, -o/-s identities and -clamp,
// an MTL in a folder named with a backslash, a file name with a space; Km (an old Alias
// statement) and vc (no format's) are one warning each.
TEST(Exporters, ResearchSceneCommentsTrAndOptions)
{
    const Scene s = read_corpus_scene("research", "research.obj");
    ASSERT_EQ(s.warnings.list().size(), 2u) << s.warnings.to_error().what();
    EXPECT_EQ(s.warnings.list()[0].text(), (corpus_dir("research") / "research.obj").string() +
                                               ":3: vc: unknown statement, ignored");
    EXPECT_EQ(fs::path(s.warnings.list()[1].file).filename(), "research.mtl");
    EXPECT_EQ(s.warnings.list()[1].line, 8u);
    EXPECT_NE(s.warnings.list()[1].message.find("Km: unknown statement"), std::string::npos);
    const Material& m = corpus_material(s, "research.mtl:stone"); // the comment is not part of the name
    EXPECT_EQ(m.ka, glm::dvec4(0.1, 0.1, 0.1, 0));
    EXPECT_EQ(m.kd, glm::dvec4(0.5, 0.25, 0.125, 0));
    EXPECT_EQ(m.shininess, 8);
    EXPECT_EQ(m.ke.w, 0.75); // Tr 0.25
    EXPECT_EQ(m.wrap, WrapMode::Clamp);
    EXPECT_TRUE(same_corpus_file(m.base_map, corpus_dir("research") / "tex/stone wall.png"));
}

// The same warning is kept once: the same absent texture named by many statements, the
// same unknown statement on many lines, an MTL read twice (an override and the OBJ).
TEST(Exporters, EachWarningIsKeptOnce)
{
    const fs::path dir = test::temp_dir();
    test::write_file(dir / "m.obj", "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nusemtl a\nf 1 2 3\nusemtl b\nf 1 3 2\n");
    test::write_file(dir / "m.mtl", "newmtl a\nmap_refl x.png\nmap_Kd gone.png\n"
                                    "newmtl b\nmap_refl y.png\nmap_Kd gone.png\nmap_d gone.png\n");
    const Scene s = parse_scene(nlohmann::json::parse(R"({"materials": [{"name": "a", "from_mtl": "m.mtl"}],
                                                          "objects": [{"mesh": "m.obj"}]})"),
                                dir / "s.json", dir);
    ASSERT_EQ(s.warnings.list().size(), 2u) << s.warnings.to_error().what();
    EXPECT_EQ(s.warnings.list()[0].line, 2u); // map_refl, first at line 2
    EXPECT_EQ(s.warnings.list()[1].line, 3u); // gone.png, first at line 3
    // A malformed value stays an error.
    test::write_file(dir / "m.mtl", "newmtl a\nmap_refl x.png\nKd 1 x 1\nnewmtl b\n");
    EXPECT_NE(test::input_error_of([&] {
                  parse_scene(nlohmann::json::parse(R"({"objects": [{"mesh": "m.obj"}]})"), dir / "s.json", dir);
              }).find("m.mtl: line 3: Kd: got \"x\""),
              std::string::npos);
}

// An mtllib that names something other than a file stays an error, with both spellings.
TEST(Exporters, MtllibThatIsAFolderIsAnErrorNamingBothSpellings)
{
    const fs::path dir = test::temp_dir();
    fs::create_directories(dir / "lib/sub.mtl");
    test::write_file(dir / "m.obj", "v 0 0 0\nv 1 0 0\nv 1 1 0\nmtllib lib\\sub.mtl\nusemtl a\nf 1 2 3\n");
    const std::string error = test::input_error_of([&] {
        parse_scene(nlohmann::json::parse(R"({"objects": [{"mesh": "m.obj"}]})"), dir / "s.json", dir);
    });
    EXPECT_NE(error.find("m.obj: line 4: mtllib \"lib\\sub.mtl\": " + (dir / "lib/sub.mtl").string() +
                         ": cannot open MTL file (not a readable regular file)"),
              std::string::npos)
        << error;
}

} // namespace
} // namespace clshade
