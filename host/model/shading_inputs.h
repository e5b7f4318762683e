// The shading model's inputs besides the G-buffer: the scene's lights and materials in
// the layout the kernels read (kernels/shading_model.h), in the shading space.
#pragma once

#include <memory>
#include <vector>

#include <glm/glm.hpp>

#include "host/scene/scene.h"
#include "kernels/shading_model.h"

namespace clshade {

struct SceneTextures; // host/texture/texture.h

static_assert(sizeof(ClsLight) == 64, "ClsLight must match the OpenCL layout");
static_assert(sizeof(ClsMaterial) == 80, "ClsMaterial must match the OpenCL layout");
static_assert(sizeof(ClsFrame) == 80, "ClsFrame must match the OpenCL layout");

// Everything the shading model needs besides the G-buffer, in the shading space.
struct ShadingInputs {
    std::vector<ClsLight> lights;       // range = the light's own range (the model's)
    std::vector<ClsMaterial> materials; // indexed by the G-buffer's material plane
    ClsFrame frame{};                   // width, height, stride filled in by the shader
    double light_cutoff = 0;            // skip lights where they cannot exceed this
    Precision precision = Precision::Precise;
    PowerFormula power = PowerFormula::Stable;
    // The materials' textures (host/texture.h, load_scene_textures); null without any.
    std::shared_ptr<const SceneTextures> textures;
};

// Builds the inputs from a scene: lights resolved into the shading space (`view` is the
// camera's view matrix; in world space the eye is the camera position), directional
// light directions normalised, ambient summed, materials converted to float.
ShadingInputs make_shading_inputs(const Scene& scene, const glm::dmat4& view);

// The effective range of each light for the kernel: its own range, shortened where the
// attenuated contribution (at most att(d) * max(Kd*Ld + Ks*Ls) over the materials) falls
// to light_cutoff or below. Equal to the lights' ranges when light_cutoff is 0.
std::vector<float> effective_ranges(const ShadingInputs& inputs);

} // namespace clshade
