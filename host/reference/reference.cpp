#include "host/reference/reference.h"
#include "host/texture/sampling.h"

#include <algorithm>
#include <cmath>

#include <nlohmann/json.hpp>

#include "host/common/errors.h"
#include "host/common/parallel.h"
#include "host/reference/mapping_reference.h"
#include "host/texture/texture.h"
#include "kernels/shading_model.h"

namespace clshade {
namespace {

ClsSurfaceMaterial surface_material(const ClsMaterial& m)
{
    ClsSurfaceMaterial s;
    s.ke = {m.ke[0], m.ke[1], m.ke[2], m.ke[3]};
    s.ka = {m.ka[0], m.ka[1], m.ka[2], m.ka[3]};
    s.kd = {m.kd[0], m.kd[1], m.kd[2], m.kd[3]};
    s.ks = {m.ks[0], m.ks[1], m.ks[2], m.ks[3]};
    s.shininess = m.shininess;
    return s;
}

} // namespace

void reference_shade_point(const ShadingInputs& in, const double p[3], const double n[3],
                           uint32_t material, double rgba[4])
{
    CLS_CHECK_OP(material, <, in.materials.size());
    const ClsSurfaceMaterial m = surface_material(in.materials[material]);
    const ClsSurface s = cls_surface({p[0], p[1], p[2]}, {n[0], n[1], n[2]}, in.frame.eye);
    ClsColour lit = {0, 0, 0, 0};
    for (const ClsLight& light : in.lights)
        cls_add_light(&lit, &s, &m, &light);
    const ClsColour tex = {1, 1, 1, 1};
    const ClsColour c = cls_combine(&m, in.frame.ambient_sum, lit, tex);
    rgba[0] = c.r, rgba[1] = c.g, rgba[2] = c.b, rgba[3] = c.a;
}

void reference_shade_point(const ShadingInputs& in, const double p[3], const double n[3],
                           const double uv[2], uint32_t material, double rgba[4])
{
    // Textures: modulate is Ke + (Ka*La + lit) * T, replace is T alone (unlit).
    const SceneTextures* t = in.textures.get();
    if (!kernel_samples_textures(t) || (t->materials[material].base.flags & CLS_TEX_PRESENT) == 0) {
        reference_shade_point(in, p, n, material, rgba);
        return;
    }
    double tex[4];
    material_texture_colour(*t, material, uv[0], uv[1], tex);
    if (replaces_colour(*t, material)) {
        std::copy(tex, tex + 4, rgba);
        return;
    }
    const ClsSurfaceMaterial m = surface_material(in.materials[material]);
    const ClsSurface s = cls_surface({p[0], p[1], p[2]}, {n[0], n[1], n[2]}, in.frame.eye);
    ClsColour lit = {0, 0, 0, 0};
    for (const ClsLight& light : in.lights)
        cls_add_light(&lit, &s, &m, &light);
    const ClsColour c = cls_combine(&m, in.frame.ambient_sum, lit, {tex[0], tex[1], tex[2], tex[3]});
    rgba[0] = c.r, rgba[1] = c.g, rgba[2] = c.b, rgba[3] = c.a;
}

ReferenceImage reference_shade_pixels(const GBuffer& g, const ShadingInputs& in, int threads)
{
    ReferenceImage ref;
    ref.width = g.width, ref.height = g.height, ref.stride = g.stride;
    const size_t n = g.plane_size();
    ref.r.assign(n, in.frame.background[0]);
    ref.g.assign(n, in.frame.background[1]);
    ref.b.assign(n, in.frame.background[2]);
    ref.a.assign(n, in.frame.background[3]);
    ref.valid.assign(n, 0);
    if (threads <= 0)
        threads = worker_threads();
    const bool mapping = kernel_maps_surfaces(in.textures.get()) && g.has_tangents();
    const double eye[3] = {in.frame.eye[0], in.frame.eye[1], in.frame.eye[2]};
    auto work = [&](int t) {
        for (int y = t; y < g.height; y += threads)
            for (int x = 0; x < g.width; ++x) {
                size_t i = g.index(x, y);
                if (!g.covered(i))
                    continue;
                const double p[3] = {g.px[i], g.py[i], g.pz[i]};
                const double nn[3] = {g.nx[i], g.ny[i], g.nz[i]};
                bool finite = true;
                for (int k = 0; k < 3; ++k)
                    finite = finite && std::isfinite(p[k]) && std::isfinite(nn[k]);
                if (!finite)
                    continue;
                double c[4];
                const double uv[2] = {g.u[i], g.v[i]};
                if (mapping) {
                    // Surface mapping: the perturbed normal and the shifted coordinates.
                    const double tangent[4] = {g.tx[i], g.ty[i], g.tz[i], g.tw[i]};
                    const MappedSurface s = reference_map_surface(*in.textures, g.material[i], p, nn, tangent, eye, uv);
                    reference_shade_point(in, p, s.n, s.uv, g.material[i], c);
                } else {
                    reference_shade_point(in, p, nn, uv, g.material[i], c);
                }
                ref.r[i] = c[0], ref.g[i] = c[1], ref.b[i] = c[2], ref.a[i] = c[3];
                ref.valid[i] = 1;
            }
    };
    run_parallel(threads, work);
    return ref;
}

ErrorReport compare_to_reference(const Image& k, const ReferenceImage& ref, const GBuffer& g)
{
    CLS_CHECK(k.format == PixelFormat::Float && k.stride == ref.stride && k.height == ref.height);
    ErrorReport e;
    double sum2 = 0;
    for (int y = 0; y < ref.height; ++y)
        for (int x = 0; x < ref.width; ++x) {
            size_t i = static_cast<size_t>(y) * ref.stride + x;
            if (!ref.valid[i])
                continue;
            ++e.samples;
            const double kv[4] = {k.r[i], k.g[i], k.b[i], k.a[i]};
            const double rv[4] = {ref.r[i], ref.g[i], ref.b[i], ref.a[i]};
            bool finite = true;
            for (int c = 0; c < 4; ++c) {
                finite = finite && std::isfinite(kv[c]);
                double d = std::fabs(kv[c] - rv[c]);
                if (!std::isfinite(d))
                    d = std::numeric_limits<double>::infinity();
                sum2 += d * d;
                if (std::fabs(rv[c]) > 1e-3)
                    e.max_rel = std::max(e.max_rel, d / std::fabs(rv[c]));
                if (d > e.max_abs || e.worst_x < 0) {
                    e.max_abs = std::max(e.max_abs, d);
                    e.worst_x = x, e.worst_y = y, e.worst_channel = c;
                    e.worst_kernel = kv[c], e.worst_reference = rv[c];
                    e.worst_p[0] = g.px[i], e.worst_p[1] = g.py[i], e.worst_p[2] = g.pz[i];
                    e.worst_n[0] = g.nx[i], e.worst_n[1] = g.ny[i], e.worst_n[2] = g.nz[i];
                    e.worst_material = g.material[i];
                }
            }
            e.non_finite += !finite;
        }
    e.rmse = e.samples ? std::sqrt(sum2 / (4.0 * e.samples)) : 0;
    e.psnr_db = e.rmse > 0 ? 20 * std::log10(1.0 / e.rmse) : std::numeric_limits<double>::infinity();
    return e;
}

nlohmann::json to_json(const ErrorReport& e)
{
    auto finite_or_null = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); };
    static const char* const channels[] = {"r", "g", "b", "a"};
    nlohmann::json worst = nullptr;
    if (e.worst_x >= 0)
        worst = {{"x", e.worst_x},
                 {"y", e.worst_y},
                 {"channel", channels[e.worst_channel]},
                 {"kernel", finite_or_null(e.worst_kernel)},
                 {"reference", e.worst_reference},
                 {"P", {e.worst_p[0], e.worst_p[1], e.worst_p[2]}},
                 {"N", {e.worst_n[0], e.worst_n[1], e.worst_n[2]}},
                 {"material", e.worst_material}};
    return {{"samples", e.samples},       {"max_abs", finite_or_null(e.max_abs)},
            {"rmse", finite_or_null(e.rmse)}, {"psnr_db", finite_or_null(e.psnr_db)},
            {"max_rel", finite_or_null(e.max_rel)}, {"non_finite", e.non_finite},
            {"worst", worst}};
}

} // namespace clshade
