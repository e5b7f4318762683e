// A second implementation of the lighting model, for tests that need an expected value
// that does not come from the code under test. Written from README's formula and rules
// ("Scene file", "How it works"), not from kernels/shading_model.h or host/reference/reference.h,
// which it must not include: a mistake shared by the kernels and the host reference
// passes every comparison between those two, and fails against this one.
//
//   colour = Ke + sum over lights [ Ka*La + att * (Kd*Ld*max(N.L, 0) + Ks*Ls*max(R.V, 0)^n) ]
//   att    = 1 / (kc + kl*d + kq*d^2)
//
// in the shading space (view space: the eye at the origin), component-wise on RGBA, with
// R = 2 (N.L) N - L. README's rules: a directional light (w = 0) has att = 1 and
// L = its normalised direction; a point light's attenuated terms are zero beyond its
// range (d > range), its ambient term stays; shininess 0 gives a power of exactly 1
// everywhere; a zero or non-finite normal, a light exactly on the surface (d = 0) and a
// point at the eye give no diffuse and no specular from that light. Plain double
// arithmetic, no saturation (the tests keep every term far inside the float range).
#pragma once

#include <cmath>
#include <limits>
#include <vector>

#include <glm/glm.hpp>

namespace clshade::oracle {

struct Light {
    glm::dvec4 position{0, 0, 1, 0}; // in the shading space; w = 0: direction towards the light
    glm::dvec4 ambient{0, 0, 0, 1};
    glm::dvec4 diffuse{1, 1, 1, 1};
    glm::dvec4 specular{1, 1, 1, 1};
    glm::dvec3 attenuation{1, 0, 0}; // kc, kl, kq
    double range = std::numeric_limits<double>::infinity();
};

struct Material {
    glm::dvec4 ke{0, 0, 0, 1};
    glm::dvec4 ka{0.2, 0.2, 0.2, 0};
    glm::dvec4 kd{0.8, 0.8, 0.8, 0};
    glm::dvec4 ks{0.5, 0.5, 0.5, 0};
    double shininess = 32;
};

// One light's attenuated term att * (Kd*Ld*max(N.L, 0) + Ks*Ls*max(R.V, 0)^n) at a
// surface point p with unit normal n (zero: degenerate) seen from `eye`; zero where the
// rules above say so.
inline glm::dvec4 attenuated_term(const Light& l, const Material& m, const glm::dvec3& p, const glm::dvec3& n,
                                  const glm::dvec3& eye)
{
    const glm::dvec4 zero(0);
    const double n_len = glm::length(n);
    const glm::dvec3 to_eye = eye - p;
    if (!(n_len > 0) || !std::isfinite(n_len) || glm::length(to_eye) == 0)
        return zero;
    const glm::dvec3 N = n / n_len, V = glm::normalize(to_eye);
    glm::dvec3 L;
    double att = 1;
    if (l.position.w == 0) {
        L = glm::normalize(glm::dvec3(l.position));
    } else {
        const glm::dvec3 to_light = glm::dvec3(l.position) - p;
        const double d = glm::length(to_light);
        if (d == 0 || d > l.range)
            return zero;
        L = to_light / d;
        att = 1 / (l.attenuation.x + l.attenuation.y * d + l.attenuation.z * d * d);
    }
    const double n_dot_l = glm::dot(N, L);
    const glm::dvec3 R = 2 * n_dot_l * N - L;
    const double r_dot_v = glm::dot(R, V);
    const double power = m.shininess == 0 ? 1.0 : std::pow(std::max(r_dot_v, 0.0), m.shininess);
    return att * (m.kd * l.diffuse * std::max(n_dot_l, 0.0) + m.ks * l.specular * power);
}

// The colour at p with normal n (not necessarily unit) under `lights`, before any
// clamping (the float EXR output's value).
inline glm::dvec4 shade(const std::vector<Light>& lights, const Material& m, const glm::dvec3& p,
                        const glm::dvec3& n, const glm::dvec3& eye = glm::dvec3(0))
{
    glm::dvec4 c = m.ke;
    const double len = glm::length(n);
    const glm::dvec3 unit = len > 0 && std::isfinite(len) ? n / len : glm::dvec3(0);
    for (const Light& l : lights)
        c += m.ka * l.ambient + attenuated_term(l, m, p, unit, eye);
    return c;
}

// The RGBA8 value README documents for PNG output: round(clamp(c, 0, 1) * 255).
inline int to_byte(double c) { return static_cast<int>(std::lround(std::fmin(std::fmax(c, 0.0), 1.0) * 255)); }

} // namespace clshade::oracle
