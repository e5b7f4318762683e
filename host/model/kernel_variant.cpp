#include "host/model/kernel_variant.h"

#include <cmath>
#include <limits>

#include "host/texture/texture.h"

namespace clshade {
namespace {

bool all_zero(const float* v, int n = 4)
{
    for (int i = 0; i < n; ++i)
        if (v[i] != 0)
            return false;
    return true;
}

// Whether a lit term of the model can reach the float range (then the kernels saturate,
// CLS_SATURATE, kernels/shading_model.h): a bound of Ka*La + sum of att*(Kd*Ld + Ks*Ls)
// over every material and channel, with N.L and the specular power at most 1 and each
// point light's attenuation at most 1/kc (unbounded when kc = 0: d -> 0), and 1/kc itself
// (the kernels form it in float; fast mode's reciprocal needs it normal). The texture
// and emissive steps always saturate, so they do not count here.
bool may_overflow(const ShadingInputs& in)
{
    const double limit = static_cast<double>(std::numeric_limits<float>::max()) / 16; // rounding margin
    for (const ClsMaterial& m : in.materials)
        for (int c = 0; c < 4; ++c) {
            double bound = std::fabs(double(m.ka[c]) * in.frame.ambient_sum[c]);
            for (const ClsLight& l : in.lights) {
                const bool unit =
                    l.position[3] == 0 || (l.attenuation[0] == 1 && l.attenuation[1] == 0 && l.attenuation[2] == 0);
                const double att = unit ? 1.0 : 1.0 / l.attenuation[0]; // inf when kc = 0
                if (!(att <= limit))
                    return true; // 1/kc beyond the float range (the kernels' attenuation)
                bound += att * (std::fabs(double(m.kd[c]) * l.diffuse[c]) + std::fabs(double(m.ks[c]) * l.specular[c]));
            }
            if (!(bound <= limit))
                return true;
        }
    return false;
}

} // namespace

std::string variant_options(const ShadingInputs& in, bool float_output, bool light_lists)
{
    bool emissive = false, specular_material = false, specular_light = false;
    bool attenuation = false, range = false, light_alpha = false;
    for (const ClsMaterial& m : in.materials) {
        emissive = emissive || !all_zero(m.ke);
        specular_material = specular_material || !all_zero(m.ks);
        for (const ClsLight& l : in.lights)
            light_alpha = light_alpha || double(m.kd[3]) * l.diffuse[3] != 0 || double(m.ks[3]) * l.specular[3] != 0;
    }
    std::vector<float> ranges = effective_ranges(in);
    for (size_t i = 0; i < in.lights.size(); ++i) {
        const ClsLight& l = in.lights[i];
        specular_light = specular_light || !all_zero(l.specular);
        if (l.position[3] != 0) {
            attenuation = attenuation || l.attenuation[0] != 1 || l.attenuation[1] != 0 || l.attenuation[2] != 0;
            range = range || std::isfinite(ranges[i]);
        }
    }
    std::string o = "-cl-std=CL1.2";
    if (in.precision == Precision::Double)
        o += " -DCLS_DOUBLE";
    // Fast: the cheaper formulations of CLS_FAST (rsqrt, shorter polynomials) and
    // contraction (-cl-mad-enable). Not -cl-unsafe-math-optimizations: its reassociation
    // folds the round-to-integer step of the kernels' exp2 ((t + 1.5 2^23) - 1.5 2^23) into
    // t, and not -cl-fast-relaxed-math: its finite-math-only drops the Inf handling, so
    // saturated terms come out Inf or NaN (README, "Accuracy", for the measurements).
    if (in.precision == Precision::Fast)
        o += " -DCLS_FAST -cl-mad-enable";
    if (in.power == PowerFormula::Naive)
        o += " -DCLS_POWER_NAIVE";
    if (may_overflow(in))
        o += " -DCLS_SATURATE";
    if (!emissive)
        o += " -DCLS_NO_EMISSIVE";
    if (!specular_material || !specular_light)
        o += " -DCLS_NO_SPECULAR";
    if (!attenuation)
        o += " -DCLS_NO_ATTENUATION";
    if (!range)
        o += " -DCLS_NO_RANGE";
    if (!light_alpha)
        o += " -DCLS_NO_LIGHT_ALPHA";
    if (in.materials.size() == 1)
        o += " -DCLS_SINGLE_MATERIAL";
    if (in.frame.eye[0] == 0 && in.frame.eye[1] == 0 && in.frame.eye[2] == 0)
        o += " -DCLS_EYE_ORIGIN";
    // Exact shortcuts the scene allows: no 0^0 case, and colours that cannot be negative.
    bool nonzero_shininess = true, nonnegative = !in.textures;
    const auto nonneg = [](const float* v, int n) {
        for (int i = 0; i < n; ++i)
            if (!(v[i] >= 0))
                return false;
        return true;
    };
    for (const ClsMaterial& m : in.materials) {
        nonzero_shininess = nonzero_shininess && m.shininess != 0;
        nonnegative = nonnegative && nonneg(m.ke, 4) && nonneg(m.ka, 4) && nonneg(m.kd, 4) && nonneg(m.ks, 4);
    }
    for (const ClsLight& l : in.lights)
        nonnegative = nonnegative && nonneg(l.diffuse, 4) && nonneg(l.specular, 4) && nonneg(l.attenuation, 3);
    nonnegative = nonnegative && nonneg(in.frame.ambient_sum, 4);
    if (nonzero_shininess)
        o += " -DCLS_NONZERO_SHININESS";
    if (nonnegative)
        o += " -DCLS_NONNEGATIVE";
    if (light_lists)
        o += " -DCLS_LIGHT_LISTS";
    if (float_output)
        o += " -DCLS_OUTPUT_FLOAT";
    o += texture_variant_options(in.textures.get()); // textures: host/texture.cpp
    return o;
}

} // namespace clshade
