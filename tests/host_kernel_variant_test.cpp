// The kernel variant's skipped terms (host/model/kernel_variant.h) against what each flag
// promises, worked out by hand from the scene: a flag that skips a term must be off
// whenever some material and light of the scene can produce that term. A wrongly set
// flag drops highlights or range cut-offs from the image; the variant tests that compare
// kernels with each other cannot see it when both sides take the same wrong choice.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "host/model/kernel_variant.h"
#include "host/scene/scene.h"

namespace clshade {
namespace {

KernelVariant variant_of(const std::string& text)
{
    const Scene s = parse_scene(nlohmann::json::parse(text), "scene.json", "/scenes");
    return choose_variant(make_shading_inputs(s, glm::dmat4(1)), false, false);
}

// CLS_NO_SPECULAR: "every Ks or every Ls is 0". Two materials, one of them specular, and a
// specular light: the highlight of the specular one must stay, whichever comes last.
TEST(KernelVariantFlags, SpecularKeptWhenAnyMaterialIsSpecular)
{
    const std::string light = R"("lights": [{"position": [0, 0, 1, 0], "specular": [1, 1, 1, 0]}])";
    EXPECT_FALSE(variant_of(R"({"objects": [{"mesh": "a.obj"}], )" + light + R"(,
        "materials": [{"name": "shiny", "Ks": [0.5, 0.5, 0.5, 0]}, {"name": "matte", "Ks": [0, 0, 0, 0]}]})")
                     .no_specular);
    EXPECT_FALSE(variant_of(R"({"objects": [{"mesh": "a.obj"}], )" + light + R"(,
        "materials": [{"name": "matte", "Ks": [0, 0, 0, 0]}, {"name": "shiny", "Ks": [0.5, 0.5, 0.5, 0]}]})")
                     .no_specular);
    // Every Ks 0: nothing to keep.
    EXPECT_TRUE(variant_of(R"({"objects": [{"mesh": "a.obj"}], )" + light + R"(,
        "materials": [{"name": "a", "Ks": [0, 0, 0, 0]}, {"name": "b", "Ks": [0, 0, 0, 0]}]})")
                    .no_specular);
}

// CLS_NO_RANGE: "no finite effective range". A point light without a range of its own but
// with light_cutoff 0.005: Kd Ld = 0.5 at most, so the light counts up to
// 1 / (1 + d^2) * 0.5 > 0.005, i.e. d < sqrt(99): a finite range the kernel must test.
// Without light_cutoff, no range at all.
TEST(KernelVariantFlags, LightCutoffGivesARangeTest)
{
    const std::string scene = R"({"objects": [{"mesh": "a.obj"}],
        "lights": [{"position": [0, 0, 1, 1], "attenuation": [1, 0, 1], "diffuse": [1, 1, 1, 0], "specular": [0, 0, 0, 0]}],
        "materials": [{"Kd": [0.5, 0.5, 0.5, 0], "Ks": [0, 0, 0, 0]}])";
    EXPECT_FALSE(variant_of(scene + R"(, "light_cutoff": 0.005})").no_range);
    EXPECT_TRUE(variant_of(scene + "}").no_range);
}

} // namespace
} // namespace clshade
