// What make_shading_inputs hands the kernels (host/model/shading_inputs.h), against values
// derived by hand: the ambient term is the sum over the lights (the model's
// Ka * sum(La), docs/architecture.md, "How it works"), and lights move into the shading space as OpenGL
// moves them: a point with the whole view matrix, a direction (w = 0) with its rotation only.
#include <cmath>

#include <glm/gtc/matrix_transform.hpp>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "host/model/shading_inputs.h"
#include "host/scene/scene.h"
#include "tests/test_support.h"

namespace clshade {
namespace {

using test::parse_scene_text;

TEST(ShadingInputs, AmbientIsTheSumOverTheLights)
{
    const Scene s = parse_scene_text(R"({"objects": [{"mesh": "a.obj"}],
        "lights": [{"position": [0, 0, 1, 0], "ambient": [0.1, 0.2, 0.3, 0]},
                   {"position": [1, 0, 0, 0], "ambient": [0.05, 0.05, 0.05, 1]},
                   {"position": [0, 1, 0, 0], "ambient": [0, 0, 0, 0]}]})");
    const ShadingInputs in = make_shading_inputs(s, glm::dmat4(1));
    // (0.1 + 0.05 + 0, 0.2 + 0.05 + 0, 0.3 + 0.05 + 0, 0 + 1 + 0), float-rounded.
    const float expected[4] = {0.15f, 0.25f, 0.35f, 1.0f};
    for (int c = 0; c < 4; ++c)
        EXPECT_NEAR(in.frame.ambient_sum[c], expected[c], 1e-6) << "channel " << c;
}

// view = T(3, 0, 0) R_y(90 deg): R_y(90) takes x to -z, so the world direction (1, 0, 0)
// is (0, 0, -1) in view space whatever the translation; the world point (1, 0, 0) is
// (0, 0, -1) + (3, 0, 0) = (3, 0, -1).
TEST(ShadingInputs, WorldSpaceDirectionsIgnoreTheViewTranslationAndPointsDoNot)
{
    const Scene s = parse_scene_text(R"({"objects": [{"mesh": "a.obj"}],
        "lights": [{"position": [1, 0, 0, 0], "space": "world"},
                   {"position": [1, 0, 0, 1], "space": "world"}]})");
    const glm::dmat4 view = glm::translate(glm::dmat4(1), glm::dvec3(3, 0, 0)) *
                            glm::rotate(glm::dmat4(1), std::acos(-1.0) / 2, glm::dvec3(0, 1, 0));
    const ShadingInputs in = make_shading_inputs(s, view);
    ASSERT_EQ(in.lights.size(), 2u);
    const float direction[4] = {0, 0, -1, 0}, point[4] = {3, 0, -1, 1};
    for (int c = 0; c < 4; ++c) {
        EXPECT_NEAR(in.lights[0].position[c], direction[c], 1e-6) << "direction component " << c;
        EXPECT_NEAR(in.lights[1].position[c], point[c], 1e-6) << "point component " << c;
    }
}

} // namespace
} // namespace clshade
