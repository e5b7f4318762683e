// Fields of the scene file that the parser must carry into the Scene, each read back from
// a scene that sets it (README, "Scene file"): a field parsed and then dropped would
// otherwise pass every error-message test.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "host/scene/scene.h"
#include "tests/test_support.h"

namespace clshade {
namespace {

using test::parse_scene_text;

TEST(SceneFields, CullIsCarriedPerObjectAndDefaultsToNone)
{
    const Scene s =
        parse_scene_text(R"({"objects": [{"mesh": "a.obj", "cull": "back"}, {"mesh": "b.obj", "cull": "none"},
                                          {"mesh": "c.obj"}]})");
    ASSERT_EQ(s.objects.size(), 3u);
    EXPECT_TRUE(s.objects[0].cull_back);
    EXPECT_FALSE(s.objects[1].cull_back);
    EXPECT_FALSE(s.objects[2].cull_back);
}

} // namespace
} // namespace clshade
