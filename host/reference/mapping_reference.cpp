#include "host/reference/mapping_reference.h"

#include <algorithm>
#include <cmath>

#include <glm/glm.hpp>

#include "host/texture/sampling.h"

namespace clshade {
namespace {

// One material's mapping with its maps, for the technique functions.
struct Maps {
    const SceneTextures& textures;
    const ClsMaterialMapping& m;

    // h(u, v): the height map's red channel.
    double height(double u, double v) const
    {
        double c[4];
        sample_texture(textures, m.height, u, v, c);
        return c[0];
    }
    double depth(const glm::dvec2& uv) const { return 1.0 - height(uv.x, uv.y); }
};

// n = max(1, round(mix(layers, ceil(layers / 4), |V_ts.z|))), round half away from zero.
double search_layers(const ClsMaterialMapping& m, double vz)
{
    const double layers = m.layers, quarter = std::ceil(layers / 4);
    return std::max(1.0, std::round(layers + (quarter - layers) * std::fabs(vz)));
}

glm::dvec2 occlusion(const Maps& maps, const glm::dvec2& uv, const glm::dvec2& P, double n)
{
    const glm::dvec2 delta = P / n;
    const double step = 1.0 / n;
    glm::dvec2 uv_c = uv, uv_prev = uv;
    double layer = 0;
    int i = 0;
    while (i < n && maps.depth(uv_c) > layer) {
        uv_prev = uv_c;
        uv_c -= delta;
        layer += step;
        ++i;
    }
    if (i == 0)
        return uv;
    const double after = maps.depth(uv_c) - layer;
    const double before = maps.depth(uv_prev) - (layer - step);
    const double w = after - before == 0 ? 0 : after / (after - before);
    return uv_prev * w + uv_c * (1 - w);
}

glm::dvec2 relief(const Maps& maps, const glm::dvec2& uv, const glm::dvec2& P, double n, int refinement)
{
    const auto at = [&](double s) { return uv - s * P; };
    int found = 0;
    for (int i = 1; i <= n && found == 0; ++i)
        if (maps.depth(at(i / n)) <= i / n)
            found = i;
    if (found == 0)
        return at(1);
    double lo = (found - 1) / n, hi = found / n;
    for (int j = 0; j < refinement; ++j) {
        const double mid = (lo + hi) / 2;
        if (maps.depth(at(mid)) <= mid)
            hi = mid;
        else
            lo = mid;
    }
    return at(hi);
}

// normalize(x T + y B + z N), or N where that has zero length.
glm::dvec3 tangent_to_space(const glm::dvec3& ts, const glm::dvec3& T, const glm::dvec3& B, const glm::dvec3& N)
{
    const glm::dvec3 v = ts.x * T + ts.y * B + ts.z * N;
    const double len = glm::length(v);
    return len > 0 && std::isfinite(len) ? v / len : N;
}

} // namespace

MappedSurface reference_map_surface(const SceneTextures& textures, uint32_t material, const double p[3],
                                    const double n[3], const double t[4], const double eye[3], const double uv[2])
{
    MappedSurface out;
    std::copy(n, n + 3, out.n);
    std::copy(uv, uv + 2, out.uv);
    const ClsMaterialMapping& m = textures.mappings.at(material);
    if (m.technique == CLS_MAPPING_NONE)
        return out;
    // The frame (N, T, B) and the view direction in tangent space.
    const glm::dvec3 nn(n[0], n[1], n[2]), tt(t[0], t[1], t[2]);
    const double n_len = glm::length(nn);
    if (!(n_len > 0) || !std::isfinite(n_len))
        return out;
    const glm::dvec3 N = nn / n_len;
    const glm::dvec3 tp = tt - N * glm::dot(N, tt);
    const double t_len = glm::length(tp);
    const glm::dvec3 to_eye = glm::dvec3(eye[0], eye[1], eye[2]) - glm::dvec3(p[0], p[1], p[2]);
    const double v_len = glm::length(to_eye);
    if (!(t_len > 0) || !std::isfinite(t_len) || !(v_len > 0) || !std::isfinite(v_len))
        return out;
    const glm::dvec3 T = tp / t_len;
    const glm::dvec3 B = (t[3] < 0 ? -1.0 : 1.0) * glm::cross(N, T);
    const glm::dvec3 V = to_eye / v_len;
    const glm::dvec3 v_ts(glm::dot(V, T), glm::dot(V, B), glm::dot(V, N));
    out.mapped = true;

    const Maps maps{textures, m};
    glm::dvec2 uv_m(uv[0], uv[1]);
    const glm::dvec2 P = glm::dvec2(v_ts.x, v_ts.y) / std::max(v_ts.z, 1e-3) * double(m.height_scale);
    if (m.technique == CLS_MAPPING_PARALLAX)
        uv_m += double(m.height_scale) * (maps.height(uv_m.x, uv_m.y) - 0.5) * glm::dvec2(v_ts.x, v_ts.y);
    else if (m.technique == CLS_MAPPING_OCCLUSION)
        uv_m = occlusion(maps, uv_m, P, search_layers(m, v_ts.z));
    else if (m.technique == CLS_MAPPING_RELIEF)
        uv_m = relief(maps, uv_m, P, search_layers(m, v_ts.z), static_cast<int>(m.refinement));

    glm::dvec3 result = N;
    const bool normal_map = (m.normal.flags & CLS_TEX_PRESENT) != 0;
    if (m.technique == CLS_MAPPING_NORMAL || (m.technique >= CLS_MAPPING_PARALLAX && normal_map)) {
        double c[4];
        sample_texture(textures, m.normal, uv_m.x, uv_m.y, c);
        glm::dvec3 ts(2 * c[0] - 1, 2 * c[1] - 1, 2 * c[2] - 1);
        if (m.flags & CLS_MAPPING_FLIP_Y)
            ts.y = -ts.y;
        result = tangent_to_space(ts, T, B, N);
    } else if (m.technique == CLS_MAPPING_BUMP) {
        const double du = 1.0 / std::max(m.height.width, 1u), dv = 1.0 / std::max(m.height.height, 1u);
        const double hu = (maps.height(uv_m.x + du, uv_m.y) - maps.height(uv_m.x - du, uv_m.y)) / (2 * du);
        const double hv = (maps.height(uv_m.x, uv_m.y + dv) - maps.height(uv_m.x, uv_m.y - dv)) / (2 * dv);
        const double bm = m.bump_multiplier;
        result = tangent_to_space({-bm * hu, -bm * hv, 1.0}, T, B, N);
    }
    out.n[0] = result.x, out.n[1] = result.y, out.n[2] = result.z;
    out.uv[0] = uv_m.x, out.uv[1] = uv_m.y;
    return out;
}

} // namespace clshade
