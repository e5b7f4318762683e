// The double-precision reference: the same model (kernels/shading_model.h compiled as
// C++ with double lanes) evaluated on the host on the same float inputs, and the error of
// a kernel's float colours against it.
#pragma once

#include <cstdint>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "host/gbuffer/gbuffer.h"
#include "host/image/image.h"
#include "host/model/shading_inputs.h"

namespace clshade {

// Reference colours, four planes with the G-buffer's stride; `valid` marks the pixels the
// reference shades (covered, finite inputs); others hold the background.
struct ReferenceImage {
    int width = 0, height = 0, stride = 0;
    std::vector<double> r, g, b, a;
    std::vector<uint8_t> valid;
};

// Shades every covered pixel of `gbuffer` in double (all terms, the lights' own ranges,
// no cutoff). `threads` 0 means all cores.
ReferenceImage reference_shade_pixels(const GBuffer& gbuffer, const ShadingInputs& inputs,
                                      int threads = 0);

// Evaluates one surface point in double: the per-pixel model at position p with normal n
// and material index `material`, without textures (texture colour 1). Used by the vertex
// reference and by tests.
void reference_shade_point(const ShadingInputs& inputs, const double p[3], const double n[3],
                           uint32_t material, double rgba[4]);

// The same with the material's textures sampled at texture coordinates uv (modulate or
// replace, see host/texture/texture.h); equal to the above for materials without a base_map.
void reference_shade_point(const ShadingInputs& inputs, const double p[3], const double n[3],
                           const double uv[2], uint32_t material, double rgba[4]);

struct ErrorReport {
    size_t samples = 0;    // pixels compared (each with 4 channels)
    double max_abs = 0;    // largest |kernel - reference| over channels
    double rmse = 0;       // over all channels of all compared pixels
    double psnr_db = 0;    // 20 log10(1 / rmse), infinite when rmse is 0
    double max_rel = 0;    // largest |kernel - reference| / |reference| where |reference| > 1e-3
    int worst_x = -1, worst_y = -1, worst_channel = -1;
    double worst_kernel = 0, worst_reference = 0;
    float worst_p[3] = {0, 0, 0}, worst_n[3] = {0, 0, 0};
    uint32_t worst_material = 0;
    size_t non_finite = 0; // compared pixels where the kernel's colour is not finite
};

// Compares a float image from the kernel with the reference over the reference's valid
// pixels, recording the worst pixel's G-buffer inputs.
ErrorReport compare_to_reference(const Image& kernel, const ReferenceImage& reference,
                                 const GBuffer& gbuffer);

nlohmann::json to_json(const ErrorReport& report);

} // namespace clshade
