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

KernelVariant choose_variant(const ShadingInputs& in, bool float_output, bool light_lists)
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

    KernelVariant v;
    v.double_lanes = in.precision == Precision::Double;
    v.fast = in.precision == Precision::Fast;
    v.power_naive = in.power == PowerFormula::Naive;
    v.saturate = may_overflow(in);
    v.no_emissive = !emissive;
    v.no_specular = !specular_material || !specular_light;
    v.no_attenuation = !attenuation;
    v.no_range = !range;
    v.no_light_alpha = !light_alpha;
    v.single_material = in.materials.size() == 1;
    v.eye_origin = in.frame.eye[0] == 0 && in.frame.eye[1] == 0 && in.frame.eye[2] == 0;
    v.nonzero_shininess = nonzero_shininess;
    v.nonnegative = nonnegative;
    v.light_lists = light_lists;
    v.float_output = float_output;
    set_texture_flags(v, in.textures.get());
    return v;
}

void set_texture_flags(KernelVariant& v, const SceneTextures* t)
{
    v.textures = kernel_samples_textures(t);
    v.tex_rgba8 = v.textures && t->rgba8;
    v.tex_second = v.textures && t->any_second;
    const uint32_t used = t != nullptr ? t->techniques : 0u;
    v.map_normal = t != nullptr && t->any_normal_map;
    v.map_bump = (used & (1u << CLS_MAPPING_BUMP)) != 0;
    v.map_parallax = (used & (1u << CLS_MAPPING_PARALLAX)) != 0;
    v.map_occlusion = (used & (1u << CLS_MAPPING_OCCLUSION)) != 0;
    v.map_relief = (used & (1u << CLS_MAPPING_RELIEF)) != 0;
    // The texel buffer's type matters to the mapping code too.
    v.tex_rgba8 = (v.textures || v.maps_surfaces()) && t->rgba8;
}

void KernelVariant::keep_every_term()
{
    no_emissive = no_specular = no_attenuation = no_range = no_light_alpha = single_material = false;
}

bool KernelVariant::can_premultiply() const { return single_material && !saturate && !double_lanes; }

std::string build_options(const KernelVariant& v)
{
    std::string o = "-cl-std=CL1.2";
    const auto flag = [&o](bool on, const char* option) {
        if (on)
            o += option;
    };
    flag(v.double_lanes, " -DCLS_DOUBLE");
    // Fast: the cheaper formulations of CLS_FAST (rsqrt, shorter polynomials) and
    // contraction (-cl-mad-enable). Not -cl-unsafe-math-optimizations: its reassociation
    // folds the round-to-integer step of the kernels' exp2 ((t + 1.5 2^23) - 1.5 2^23) into
    // t, and not -cl-fast-relaxed-math: its finite-math-only drops the Inf handling, so
    // saturated terms come out Inf or NaN (docs/accuracy.md, for the measurements).
    flag(v.fast, " -DCLS_FAST -cl-mad-enable");
    flag(v.power_naive, " -DCLS_POWER_NAIVE");
    flag(v.saturate, " -DCLS_SATURATE");
    flag(v.no_emissive, " -DCLS_NO_EMISSIVE");
    flag(v.no_specular, " -DCLS_NO_SPECULAR");
    flag(v.no_attenuation, " -DCLS_NO_ATTENUATION");
    flag(v.no_range, " -DCLS_NO_RANGE");
    flag(v.no_light_alpha, " -DCLS_NO_LIGHT_ALPHA");
    flag(v.single_material, " -DCLS_SINGLE_MATERIAL");
    flag(v.eye_origin, " -DCLS_EYE_ORIGIN");
    flag(v.nonzero_shininess, " -DCLS_NONZERO_SHININESS");
    flag(v.nonnegative, " -DCLS_NONNEGATIVE");
    flag(v.light_lists, " -DCLS_LIGHT_LISTS");
    flag(v.float_output, " -DCLS_OUTPUT_FLOAT");
    flag(v.output_double, " -DCLS_OUTPUT_DOUBLE");
    flag(v.textures, " -DCLS_TEXTURES");
    flag(v.tex_rgba8, " -DCLS_TEX_RGBA8");
    flag(v.tex_second, " -DCLS_TEX_SECOND");
    flag(v.map_normal, " -DCLS_MAP_NORMAL");
    flag(v.map_bump, " -DCLS_MAP_BUMP");
    flag(v.map_parallax, " -DCLS_MAP_PARALLAX");
    flag(v.map_occlusion, " -DCLS_MAP_OCCLUSION");
    flag(v.map_relief, " -DCLS_MAP_RELIEF");
    if (v.chunk_pixels != CLS_CHUNK_PIXELS)
        o += " -DCLS_CHUNK=" + std::to_string(v.chunk_pixels);
    flag(v.premultiplied, " -DCLS_PREMULTIPLIED");
    flag(v.scale_255, " -DCLS_SCALE_255");
    return o;
}

std::string variant_options(const ShadingInputs& inputs, bool float_output, bool light_lists)
{
    return build_options(choose_variant(inputs, float_output, light_lists));
}

} // namespace clshade
