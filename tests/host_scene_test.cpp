#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "host/common/errors.h"
#include "host/scene/scene.h"
#include "tests/test_support.h"

namespace clshade {
namespace {

using test::parse_scene_text;
std::string error_of(const std::string& text)
{
    try {
        parse_scene_text(text);
    } catch (const InputError& e) {
        return e.what();
    }
    return "(no error)";
}

TEST(SceneParser, OnlyObjectsGetsDocumentedDefaults)
{
    Scene s = parse_scene_text(R"({"objects": [{"mesh": "a.obj"}]})");
    EXPECT_EQ(s.image.width, 1280);
    EXPECT_EQ(s.image.height, 720);
    EXPECT_FALSE(s.camera.has_value());
    ASSERT_EQ(s.lights.size(), 1u);
    EXPECT_EQ(s.lights[0].position.w, 0.0);
    ASSERT_EQ(s.materials.size(), 1u);
    EXPECT_EQ(s.objects[0].mesh, std::filesystem::path("/scenes/a.obj"));
    EXPECT_EQ(s.objects[0].material, 0);
}

TEST(SceneParser, ErrorsNameTheFieldAndTheValue)
{
    EXPECT_NE(error_of(R"({"objects": [{"mesh": "a.obj"}], "colour": 1})").find("colour: unknown key"),
              std::string::npos);
    EXPECT_NE(error_of(R"({"objects": [{"mesh": "a.obj"}], "lights": [{"attenuation": [0, 0, 0]}]})")
                  .find("lights[0].attenuation: got [0,0,0]"),
              std::string::npos);
    EXPECT_NE(error_of(R"({"objects": [{"mesh": "a.obj"}], "lights": [{"attenuation": [1, -1, 0]}]})")
                  .find("lights[0].attenuation[1]: got -1"),
              std::string::npos);
    EXPECT_NE(error_of(R"({"objects": [{"mesh": "a.obj"}], "materials": [{"shininess": -2}]})")
                  .find("materials[0].shininess: got -2"),
              std::string::npos);
    EXPECT_NE(error_of(R"({"objects": [{"mesh": "a.obj", "material": "gold"}]})")
                  .find("no material named \"gold\""),
              std::string::npos);
    EXPECT_NE(error_of(R"({"objects": [{"mesh": "a.obj"}], "image": {"width": 0}})")
                  .find("image.width: got 0"),
              std::string::npos);
    EXPECT_NE(error_of(R"({"objects": [{"mesh": "a.obj"}], "image": {"width": "wide"}})")
                  .find("image.width: got \"wide\", expected a whole number"),
              std::string::npos);
    EXPECT_NE(error_of(R"({"objects": []})").find("objects: empty"), std::string::npos);
}

} // namespace
} // namespace clshade
