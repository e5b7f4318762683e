#include "host/shading.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include "host/errors.h"

namespace clshade {
namespace {

double elapsed_ms(std::chrono::steady_clock::time_point since)
{
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - since).count();
}

void store(float* out, const glm::dvec4& v)
{
    for (int i = 0; i < 4; ++i)
        out[i] = static_cast<float>(v[i]);
}

bool all_zero(const float* v, int n = 4)
{
    for (int i = 0; i < n; ++i)
        if (v[i] != 0)
            return false;
    return true;
}

double event_ms(const cl::Event& e)
{
    cl_ulong start = e.getProfilingInfo<CL_PROFILING_COMMAND_START>();
    cl_ulong end = e.getProfilingInfo<CL_PROFILING_COMMAND_END>();
    return static_cast<double>(end - start) * 1e-6;
}

// Smallest distance from point c to the box [lo, hi].
float box_distance(const float* c, const float* lo, const float* hi)
{
    float d2 = 0;
    for (int k = 0; k < 3; ++k) {
        float d = std::max({lo[k] - c[k], 0.0f, c[k] - hi[k]});
        d2 += d * d;
    }
    return std::sqrt(d2);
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

std::string variant_options(const ShadingInputs& in, bool float_output, bool light_lists)
{
    bool emissive = false, specular_material = false, specular_light = false;
    bool attenuation = false, range = false;
    for (const ClsMaterial& m : in.materials) {
        emissive = emissive || !all_zero(m.ke);
        specular_material = specular_material || !all_zero(m.ks);
    }
    std::vector<float> ranges = effective_ranges(in);
    for (size_t i = 0; i < in.lights.size(); ++i) {
        const ClsLight& l = in.lights[i];
        specular_light = specular_light || !all_zero(l.specular);
        if (l.position[3] != 0) {
            attenuation = attenuation || l.attenuation[0] != 1 || l.attenuation[1] != 0 ||
                          l.attenuation[2] != 0;
            range = range || std::isfinite(ranges[i]);
        }
    }
    std::string o = "-cl-std=CL1.2";
    if (in.precision == Precision::Double)
        o += " -DCLS_DOUBLE";
    if (in.precision == Precision::Fast)
        o += " -DCLS_FAST -cl-mad-enable -cl-no-signed-zeros";
    if (in.power == PowerFormula::Naive)
        o += " -DCLS_POWER_NAIVE";
    if (!emissive)
        o += " -DCLS_NO_EMISSIVE";
    if (!specular_material || !specular_light)
        o += " -DCLS_NO_SPECULAR";
    if (!attenuation)
        o += " -DCLS_NO_ATTENUATION";
    if (!range)
        o += " -DCLS_NO_RANGE";
    if (in.materials.size() == 1)
        o += " -DCLS_SINGLE_MATERIAL";
    if (light_lists)
        o += " -DCLS_LIGHT_LISTS";
    if (float_output)
        o += " -DCLS_OUTPUT_FLOAT";
    return o;
}

ShadeStats PixelShader::shade(const GBuffer& g, const ShadingInputs& inputs, Image& out)
{
    const auto start = std::chrono::steady_clock::now();
    CLS_CHECK(!inputs.materials.empty());
    ShadeStats stats;
    ClsFrame frame = inputs.frame;
    frame.width = static_cast<uint32_t>(g.width);
    frame.height = static_cast<uint32_t>(g.height);
    frame.stride = static_cast<uint32_t>(g.stride);
    frame.tiles_x = static_cast<uint32_t>((g.stride + kLightTile - 1) / kLightTile);
    const uint32_t tiles_y = static_cast<uint32_t>((g.height + kLightTile - 1) / kLightTile);
    out.allocate(g.width, g.height, g.stride, out.format);

    // Kernel-side lights carry the effective range (own range shortened by the cutoff).
    std::vector<ClsLight> lights = inputs.lights;
    std::vector<float> ranges = effective_ranges(inputs);
    bool finite_range = false;
    for (size_t i = 0; i < lights.size(); ++i) {
        lights[i].attenuation[3] = ranges[i];
        finite_range = finite_range || (lights[i].position[3] != 0 && std::isfinite(ranges[i]));
    }
    const bool lists = light_lists_mode_ >= 0 ? light_lists_mode_ == 1
                                              : finite_range && lights.size() > 1;
    stats.light_lists = lists;

    // One pass over the G-buffer: list the chunks with a covered pixel, count covered and
    // invalid pixels, fill the other chunks with the background, and gather each light
    // tile's bounds of the positions it shades.
    const size_t tiles = static_cast<size_t>(frame.tiles_x) * tiles_y;
    std::vector<float> lo, hi;
    if (lists) {
        lo.assign(tiles * 3, std::numeric_limits<float>::infinity());
        hi.assign(tiles * 3, -std::numeric_limits<float>::infinity());
    }
    chunks_.clear();
    uint32_t background_rgba8 = 0;
    for (int c = 0; c < 4; ++c) {
        float v = std::fmin(std::fmax(frame.background[c], 0.0f), 1.0f);
        background_rgba8 |= static_cast<uint32_t>(std::nearbyint(v * 255.0f)) << (8 * c);
    }
    for (int y = 0; y < g.height; ++y) {
        for (int x0 = 0; x0 < g.stride; x0 += kChunk) {
            const size_t base = g.index(x0, y);
            bool any = false;
            for (int k = 0; k < kChunk; ++k) {
                const size_t i = base + k;
                if (!g.covered(i))
                    continue;
                if (g.material[i] >= inputs.materials.size())
                    throw input_error("G-buffer pixel (", x0 + k, ", ", y, "): material ", g.material[i],
                                      ", expected an index below the scene's ", inputs.materials.size(),
                                      " materials");
                if (!(std::isfinite(g.px[i]) && std::isfinite(g.py[i]) && std::isfinite(g.pz[i]) &&
                      std::isfinite(g.nx[i]) && std::isfinite(g.ny[i]) && std::isfinite(g.nz[i]))) {
                    ++stats.pixels_invalid;
                    continue;
                }
                ++stats.pixels_covered;
                any = true;
                if (lists) {
                    float* l = &lo[((y / kLightTile) * frame.tiles_x + (x0 + k) / kLightTile) * 3];
                    float* h = &hi[((y / kLightTile) * frame.tiles_x + (x0 + k) / kLightTile) * 3];
                    const float p[3] = {g.px[i], g.py[i], g.pz[i]};
                    for (int a = 0; a < 3; ++a) {
                        l[a] = std::min(l[a], p[a]);
                        h[a] = std::max(h[a], p[a]);
                    }
                }
            }
            if (any) {
                chunks_.push_back(static_cast<uint32_t>(base));
            } else if (out.format == PixelFormat::Rgba8) {
                std::fill_n(&out.rgba8[base], kChunk, background_rgba8);
            } else {
                std::fill_n(&out.r[base], kChunk, frame.background[0]);
                std::fill_n(&out.g[base], kChunk, frame.background[1]);
                std::fill_n(&out.b[base], kChunk, frame.background[2]);
                std::fill_n(&out.a[base], kChunk, frame.background[3]);
            }
        }
    }
    tile_offsets_.assign(1, 0);
    tile_lights_.clear();
    if (lists) {
        for (size_t t = 0; t < tiles; ++t) {
            if (lo[3 * t] <= hi[3 * t]) {
                for (uint32_t i = 0; i < lights.size(); ++i) {
                    const ClsLight& l = lights[i];
                    if (l.position[3] == 0 || !std::isfinite(l.attenuation[3]) ||
                        box_distance(l.position, &lo[3 * t], &hi[3 * t]) <= l.attenuation[3])
                        tile_lights_.push_back(i);
                }
            }
            tile_offsets_.push_back(static_cast<uint32_t>(tile_lights_.size()));
        }
    }
    stats.light_pairs = tile_lights_.size();
    if (tile_lights_.empty())
        tile_lights_.push_back(0); // OpenCL buffers may not be empty
    stats.chunks = chunks_.size();
    stats.prepare_ms = elapsed_ms(start);

    const bool float_output = out.format == PixelFormat::Float;
    stats.variant = variant_options(inputs, float_output, lists);
    if (inputs.precision == Precision::Double && !runtime_.device().fp64)
        throw input_error("precision \"double\": the device ", runtime_.device().name,
                          " has no cl_khr_fp64, expected a device with double precision");
    if (!chunks_.empty()) {
        cl::Kernel kernel = runtime_.kernel("shade_pixels.cl", "shade_pixels", stats.variant);
        cl_call("running shade_pixels", [&] {
            cl::Context& ctx = runtime_.context();
            const cl_mem_flags in_flags = CL_MEM_READ_ONLY | CL_MEM_USE_HOST_PTR;
            auto wrap = [&](const void* data, size_t bytes, cl_mem_flags flags) {
                return cl::Buffer(ctx, flags, bytes, const_cast<void*>(data));
            };
            const size_t plane = g.plane_size() * sizeof(float);
            cl::Buffer b_frame(ctx, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, sizeof frame, &frame);
            cl::Buffer b_materials(ctx, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR,
                                   inputs.materials.size() * sizeof(ClsMaterial),
                                   const_cast<ClsMaterial*>(inputs.materials.data()));
            std::vector<ClsLight> padded = lights;
            if (padded.empty())
                padded.push_back(ClsLight{});
            cl::Buffer b_lights(ctx, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR,
                                padded.size() * sizeof(ClsLight), padded.data());
            cl::Buffer b_chunks = wrap(chunks_.data(), chunks_.size() * 4, in_flags);
            cl::Buffer b_offsets = wrap(tile_offsets_.data(), tile_offsets_.size() * 4, in_flags);
            cl::Buffer b_tile_lights = wrap(tile_lights_.data(), tile_lights_.size() * 4, in_flags);
            int arg = 0;
            kernel.setArg(arg++, b_frame);
            kernel.setArg(arg++, b_materials);
            kernel.setArg(arg++, b_lights);
            std::vector<cl::Buffer> keep;
            for (const AlignedVector<float>* p : {&g.px, &g.py, &g.pz, &g.nx, &g.ny, &g.nz}) {
                keep.push_back(wrap(p->data(), plane, in_flags));
                kernel.setArg(arg++, keep.back());
            }
            keep.push_back(wrap(g.material.data(), plane, in_flags));
            kernel.setArg(arg++, keep.back());
            kernel.setArg(arg++, b_chunks);
            kernel.setArg(arg++, static_cast<cl_uint>(chunks_.size()));
            kernel.setArg(arg++, b_offsets);
            kernel.setArg(arg++, b_tile_lights);
            std::vector<cl::Buffer> outputs;
            const cl_mem_flags out_flags = CL_MEM_WRITE_ONLY | CL_MEM_USE_HOST_PTR;
            if (float_output) {
                for (AlignedVector<float>* p : {&out.r, &out.g, &out.b, &out.a})
                    outputs.push_back(wrap(p->data(), plane, out_flags));
            } else {
                outputs.push_back(wrap(out.rgba8.data(), plane, out_flags));
            }
            for (auto& b : outputs)
                kernel.setArg(arg++, b);
            // A fixed local size: every new local size costs PoCL a compile at first launch.
            constexpr size_t kLocal = 8;
            const size_t global = (chunks_.size() + kLocal - 1) / kLocal * kLocal;
            cl::Event done;
            runtime_.queue().enqueueNDRangeKernel(kernel, cl::NullRange, cl::NDRange(global),
                                                  cl::NDRange(kLocal), nullptr, &done);
            // Map and unmap to make the host copy current (zero-copy on PoCL).
            for (auto& b : outputs) {
                void* p = runtime_.queue().enqueueMapBuffer(b, CL_TRUE, CL_MAP_READ, 0, plane);
                runtime_.queue().enqueueUnmapMemObject(b, p);
            }
            runtime_.queue().finish();
            stats.kernel_ms = event_ms(done);
            return 0;
        });
    }
    stats.total_ms = elapsed_ms(start);
    return stats;
}

} // namespace clshade
