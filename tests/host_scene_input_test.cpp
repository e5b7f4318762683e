// How a scene file is read where users trip: a key given twice is refused with both lines
// (JSON parsers keep the last one silently), colours take 3 numbers (alpha 1) or 4, a
// scene for `shade` needs no objects, and an override into the default lights appends to
// them. Expected values are written out by hand.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "host/scene/scene.h"
#include "host/scene/scene_overrides.h"
#include "tests/test_support.h"

namespace clshade {
namespace {

using nlohmann::json;
using test::input_error_of;
using test::parse_scene_text;

std::string json_error(const std::string& text)
{
    return input_error_of([&] { parse_json_text(text, "s.json"); });
}

TEST(SceneInput, AKeyGivenTwiceIsRefusedWithTheObjectAndBothLines)
{
    EXPECT_EQ(json_error("{\n  \"image\": {\"width\": 4},\n  \"objects\": [],\n  \"image\": {\"width\": 8}\n}"),
              "s.json: (top level): key \"image\" given twice (lines 2 and 4), expected each key once");
    // Nested: the second material's Kd, on one line.
    EXPECT_EQ(json_error(R"({"materials": [{"name": "a"}, {"name": "b", "Kd": [1, 1, 1], "Kd": [0, 0, 0]}]})"),
              "s.json: materials[1]: key \"Kd\" given twice (lines 1 and 1), expected each key once");
    EXPECT_EQ(json_error("{\"camera\": {\"eye\": [0, 0, 3],\n\"eye\": [0, 0, 4]}}"),
              "s.json: camera: key \"eye\" given twice (lines 1 and 2), expected each key once");
    // An escaped spelling is the same key.
    EXPECT_NE(json_error(R"({"image": 1, "\u0069mage": 2})").find("key \"image\" given twice"), std::string::npos);
}

// The parser stops at a NUL byte; what follows (an unterminated string, a stray brace) is
// neither scanned nor read past (found by fuzz_job_file).
TEST(SceneInput, TextAfterANulByteIsNotScannedForKeys)
{
    using namespace std::string_literals;
    EXPECT_EQ(json_error("{\"a\": 1}\0{\"a\": 2, \"a\": 3, \"a"s), "(no error)");
    EXPECT_EQ(json_error("55\0}}]\"jsn"s), "(no error)");
}

TEST(SceneInput, TheSameKeyInDifferentObjectsOrInsideStringsIsNoDuplicate)
{
    EXPECT_EQ(json_error(R"({"a": {"x": 1}, "b": {"x": 2}, "c": [{"x": 1}, {"x": 2}]})"), "(no error)");
    EXPECT_EQ(json_error(R"({"a": "{\"a\": 1, \"a\": 2}", "b": "\\", "c": ["a", "a"]})"), "(no error)");
}

TEST(SceneInput, ColoursTakeThreeNumbersWithAlphaOneOrFour)
{
    const Scene s = parse_scene_text(R"({"image": {"background": [0.1, 0.2, 0.3]},
        "lights": [{"position": [0, 0, 1, 0], "diffuse": [0.5, 0.5, 0.5], "ambient": [0.1, 0.1, 0.1, 0]}],
        "materials": [{"name": "m", "Kd": [0.5, 0.25, 0.125], "Ke": [0, 0, 0, 0.5]}],
        "objects": [{"mesh": "a.obj", "material": "m"}]})");
    EXPECT_EQ(s.image.background, glm::dvec4(0.1, 0.2, 0.3, 1));
    EXPECT_EQ(s.lights[0].diffuse, glm::dvec4(0.5, 0.5, 0.5, 1));
    EXPECT_EQ(s.lights[0].ambient, glm::dvec4(0.1, 0.1, 0.1, 0));
    EXPECT_EQ(s.materials[0].kd, glm::dvec4(0.5, 0.25, 0.125, 1));
    EXPECT_EQ(s.materials[0].ke, glm::dvec4(0, 0, 0, 0.5));
    EXPECT_EQ(test::scene_error(json::parse(R"({"materials": [{"name": "m", "Ks": [1, 1]}], "objects": [{"mesh": "a.obj"}]})")),
              "scene.json: materials[0].Ks: got [1,1], expected a colour: an array of 3 finite numbers (RGB, "
              "alpha 1) or 4 (RGBA)");
}

TEST(SceneInput, AShadeSceneNeedsNoObjectsARenderSceneDoes)
{
    const json doc = json::parse(R"({"materials": [{"name": "m", "Kd": [1, 0, 0]}]})");
    const Scene s = parse_scene(doc, "s.json", "/s", SceneUse::Shade);
    EXPECT_TRUE(s.objects.empty());
    ASSERT_EQ(s.materials.size(), 1u);
    EXPECT_EQ(s.materials[0].name, "m");
    EXPECT_NE(input_error_of([&] { parse_scene(doc, "s.json", "/s", SceneUse::Render); })
                  .find("s.json: objects: missing"),
              std::string::npos);
}

TEST(SceneInput, AnOverrideIntoAbsentLightsStartsFromTheDefaultLight)
{
    const json base = json::parse(R"({"objects": [{"mesh": "a.obj"}]})");
    const json out = apply_overrides(base, {{"lights.-", {{"position", {0, 0, 1, 1}}}}}, "test");
    ASSERT_EQ(out["lights"].size(), 2u);
    // The README's default: a view-space directional light from (1, 1, 1), ambient 0.1.
    const Scene s = parse_scene(out, "s.json", "/s");
    const double d = 1 / std::sqrt(3.0);
    EXPECT_EQ(s.lights[0].position, glm::dvec4(d, d, d, 0));
    EXPECT_EQ(s.lights[0].ambient, glm::dvec4(0.1, 0.1, 0.1, 0));
    EXPECT_EQ(s.lights[1].position, glm::dvec4(0, 0, 1, 1));
    // The same light as a scene without lights renders with.
    const Scene plain = parse_scene(base, "s.json", "/s");
    ASSERT_EQ(plain.lights.size(), 1u);
    EXPECT_EQ(plain.lights[0].position, s.lights[0].position);
    EXPECT_EQ(plain.lights[0].diffuse, s.lights[0].diffuse);
    // Changing a field of the default light.
    const json changed = apply_overrides(base, {{"lights.0.diffuse", {0.5, 0.5, 0.5}}}, "test");
    EXPECT_EQ(parse_scene(changed, "s.json", "/s").lights[0].diffuse, glm::dvec4(0.5, 0.5, 0.5, 1));
}

TEST(SceneInput, CommandLineAssignmentsParseJsonOrTakeAWordAsAString)
{
    EXPECT_EQ(parse_override("image.width=320", "--set"), json({{"image.width", 320}}));
    EXPECT_EQ(parse_override("/lights/0/position=[1,2,3,1]", "--set"), json({{"/lights/0/position", {1, 2, 3, 1}}}));
    EXPECT_EQ(parse_override("shading.mode=vertex", "--set"), json({{"shading.mode", "vertex"}}));
    EXPECT_EQ(parse_override("materials.0.name=\"x=y\"", "--set"), json({{"materials.0.name", "x=y"}}));
    EXPECT_EQ(input_error_of([] { parse_override("image.width", "--set"); }),
              "--set: got \"image.width\", expected KEY=VALUE such as image.width=320 or /lights/0/position=[1,2,3,1]");
    EXPECT_NE(input_error_of([] { parse_override("=3", "--set"); }).find("expected KEY=VALUE"), std::string::npos);
    EXPECT_NE(input_error_of([] { parse_override("image..width=3", "--set"); }).find("--set: override key"),
              std::string::npos);
    EXPECT_NE(input_error_of([] { parse_override("camera={\"eye\": [0,0,3], \"eye\": [0,0,4]}", "--set"); })
                  .find("key \"eye\" given twice"),
              std::string::npos);
}

// A usemtl name none of the present libraries defines is warned when another library is
// missing (it may be a typo); one OBJ named two ways warns once.
TEST(SceneInput, AnUnresolvedUsemtlBesideAMissingLibraryIsWarnedOnce)
{
    const std::filesystem::path dir = test::temp_dir();
    test::write_file(dir / "present.mtl", "newmtl brick\nKd 1 0 0\n");
    test::write_file(dir / "b.obj", "mtllib present.mtl\nmtllib absent.mtl\nvc 1 2 3\nv 0 0 0\nv 1 0 0\nv 0 1 0\n"
                                    "usemtl brik\nf 1 2 3\n");
    test::write_file(dir / "s.json", R"({"objects": [{"mesh": "b.obj"}, {"mesh": "./b.obj"}]})");
    const Scene scene = load_scene(dir / "s.json");
    const std::vector<std::string> texts = scene.warnings.texts();
    const auto count = [&](const std::string& part) {
        return std::count_if(texts.begin(), texts.end(), [&](const std::string& t) { return t.find(part) != std::string::npos; });
    };
    EXPECT_EQ(count("usemtl \"brik\": in none of the mtllib files found"), 1) << testing::PrintToString(texts);
    EXPECT_EQ(count("b.obj:7:"), 1) << testing::PrintToString(texts); // the usemtl's line
    EXPECT_EQ(count("vc: unknown statement"), 1) << testing::PrintToString(texts);
    EXPECT_EQ(count("absent.mtl"), 1) << testing::PrintToString(texts);
}

} // namespace
} // namespace clshade
