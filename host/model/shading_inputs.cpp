#include "host/model/shading_inputs.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace clshade {
namespace {

void store(float* out, const glm::dvec4& v)
{
    for (int i = 0; i < 4; ++i)
        out[i] = static_cast<float>(v[i]);
}

} // namespace

ShadingInputs make_shading_inputs(const Scene& scene, const glm::dmat4& view)
{
    ShadingInputs in;
    const bool world = scene.shading.space == Space::World;
    const glm::dmat4 inverse_view = glm::inverse(view);
    glm::dvec4 ambient(0);
    for (const Light& l : scene.lights) {
        ClsLight cl{};
        glm::dvec4 p = l.position;
        // Bring the position (or direction) into the shading space.
        if (world && l.space == Space::View)
            p = inverse_view * p;
        else if (!world && l.space == Space::World)
            p = view * p;
        if (p.w == 0)
            p = glm::dvec4(glm::normalize(glm::dvec3(p)), 0);
        store(cl.position, p);
        store(cl.diffuse, l.diffuse);
        store(cl.specular, l.specular);
        store(cl.attenuation, glm::dvec4(l.attenuation, l.range));
        in.lights.push_back(cl);
        ambient += l.ambient;
    }
    for (const Material& m : scene.materials) {
        ClsMaterial cm{};
        store(cm.ke, m.ke);
        store(cm.ka, m.ka);
        store(cm.kd, m.kd);
        store(cm.ks, m.ks);
        cm.shininess = static_cast<float>(m.shininess);
        in.materials.push_back(cm);
    }
    store(in.frame.ambient_sum, ambient);
    store(in.frame.background, scene.image.background);
    glm::dvec4 eye = world ? inverse_view * glm::dvec4(0, 0, 0, 1) : glm::dvec4(0, 0, 0, 1);
    store(in.frame.eye, glm::dvec4(glm::dvec3(eye), 0));
    in.frame.light_count = static_cast<uint32_t>(in.lights.size());
    in.frame.material_count = static_cast<uint32_t>(in.materials.size());
    in.light_cutoff = scene.light_cutoff;
    in.precision = scene.shading.precision;
    in.power = scene.shading.power;
    return in;
}

std::vector<float> effective_ranges(const ShadingInputs& in)
{
    std::vector<float> ranges;
    for (const ClsLight& l : in.lights) {
        double range = l.attenuation[3];
        if (in.light_cutoff > 0 && l.position[3] != 0) {
            // The largest factor the light can be multiplied by: max over materials and
            // channels of Kd*Ld + Ks*Ls (N.L and the specular power are at most 1).
            double peak = 0;
            for (const ClsMaterial& m : in.materials)
                for (int c = 0; c < 4; ++c)
                    peak = std::max(peak, std::fabs(double(m.kd[c]) * l.diffuse[c]) +
                                              std::fabs(double(m.ks[c]) * l.specular[c]));
            // att(d) * peak <= cutoff  <=>  kc + kl*d + kq*d^2 >= peak / cutoff = t.
            double t = peak / in.light_cutoff;
            double kc = l.attenuation[0], kl = l.attenuation[1], kq = l.attenuation[2];
            double reach;
            if (kc >= t)
                reach = 0;
            else if (kq > 0)
                reach = (-kl + std::sqrt(kl * kl + 4 * kq * (t - kc))) / (2 * kq);
            else if (kl > 0)
                reach = (t - kc) / kl;
            else
                reach = std::numeric_limits<double>::infinity();
            range = std::min(range, reach);
        }
        ranges.push_back(static_cast<float>(range));
    }
    return ranges;
}

} // namespace clshade
