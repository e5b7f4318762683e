#include "host/shade/vertex_shader.h"
#include "host/texture/sampling.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "host/common/timing.h"
#include "host/image/rgba8.h"
#include "host/opencl/shade_pixels_launch.h"
#include "host/common/errors.h"
#include "host/common/parallel.h"
#include "host/texture/texture.h"

namespace clshade {
namespace {

size_t padded_global(size_t items) { return (items + kLocalSize - 1) / kLocalSize * kLocalSize; }


// The per-pixel kernels' variant options without the texture ones (the vertex kernel
// lights, the host applies textures per pixel), so that a textured scene reuses the build.
std::string lighting_options(const ShadingInputs& inputs)
{
    if (!inputs.textures)
        return variant_options(inputs, false, false);
    ShadingInputs untextured = inputs;
    untextured.textures.reset();
    return variant_options(untextured, false, false);
}

void fill_background(Image& out, const float* bg)
{
    if (out.format == PixelFormat::Rgba8) {
        std::fill(out.rgba8.begin(), out.rgba8.end(), pack_rgba8(bg[0], bg[1], bg[2], bg[3]));
    } else {
        std::fill(out.r.begin(), out.r.end(), bg[0]);
        std::fill(out.g.begin(), out.g.end(), bg[1]);
        std::fill(out.b.begin(), out.b.end(), bg[2]);
        std::fill(out.a.begin(), out.a.end(), bg[3]);
    }
}

} // namespace

ClsVertexObject make_vertex_object(const glm::dmat4& m, uint32_t first_vertex, uint32_t vertex_count,
                                   uint32_t material)
{
    ClsVertexObject o{};
    const glm::dmat3 normal_matrix = glm::transpose(glm::inverse(glm::dmat3(m)));
    for (int row = 0; row < 3; ++row) {
        for (int col = 0; col < 4; ++col)
            o.to_space[4 * row + col] = static_cast<float>(m[col][row]); // glm: m[column][row]
        for (int col = 0; col < 3; ++col)
            o.normal_matrix[4 * row + col] = static_cast<float>(normal_matrix[col][row]);
    }
    o.first_vertex = first_vertex;
    o.vertex_count = vertex_count;
    o.material = material;
    return o;
}

VertexShadeStats VertexShader::shade_vertices(const std::vector<VertexObject>& objects,
                                              const ShadingInputs& inputs, VertexColours& out)
{
    const auto start = Clock::now();
    CLS_CHECK(!inputs.materials.empty());
    VertexShadeStats stats;

    // The objects' vertices, concatenated in the rasterized mesh's order, as object-space
    // planes padded by one chunk so that the last chunk's vector loads stay inside.
    std::vector<ClsVertexObject> records;
    chunk_first_.clear();
    chunk_object_.clear();
    size_t total = 0;
    for (size_t k = 0; k < objects.size(); ++k) {
        const VertexObject& o = objects[k];
        CLS_CHECK(o.mesh != nullptr);
        CLS_CHECK_OP(o.first_vertex, ==, total);
        CLS_CHECK_OP(o.material, <, inputs.materials.size());
        const uint32_t count = static_cast<uint32_t>(o.mesh->positions.size());
        records.push_back(make_vertex_object(o.to_space, o.first_vertex, count, o.material));
        for (uint32_t v = 0; v < count; v += kChunk) {
            chunk_first_.push_back(o.first_vertex + v);
            chunk_object_.push_back(static_cast<uint32_t>(k));
        }
        total += count;
    }
    const size_t padded = total + kChunk;
    for (auto& plane : planes_)
        plane.assign(padded, 0.0f);
    for (const VertexObject& o : objects) {
        const Mesh& m = *o.mesh;
        for (size_t i = 0; i < m.positions.size(); ++i) {
            const size_t j = o.first_vertex + i;
            planes_[0][j] = m.positions[i].x, planes_[1][j] = m.positions[i].y;
            planes_[2][j] = m.positions[i].z;
            planes_[3][j] = m.normals[i].x, planes_[4][j] = m.normals[i].y;
            planes_[5][j] = m.normals[i].z;
        }
    }
    out.count = total;
    for (auto* plane : {&out.r, &out.g, &out.b, &out.a})
        plane->assign(padded, 0.0f);
    stats.vertices = total;
    stats.chunks = chunk_first_.size();

    // Kernel-side lights carry the effective range (own range shortened by the cutoff).
    std::vector<ClsLight> lights = inputs.lights;
    std::vector<float> ranges = effective_ranges(inputs);
    for (size_t i = 0; i < lights.size(); ++i)
        lights[i].attenuation[3] = ranges[i];
    if (lights.empty())
        lights.push_back(ClsLight{}); // OpenCL buffers may not be empty; light_count stays 0
    ClsFrame frame = inputs.frame;
    frame.light_count = static_cast<uint32_t>(inputs.lights.size());
    stats.prepare_ms = ms_since(start);

    // Only the lighting terms matter here: the texture, output and light-list options of
    // the per-pixel variants do not concern this kernel (textures are applied per pixel).
    stats.variant = lighting_options(inputs);
    if (inputs.precision == Precision::Double && !runtime_.device().fp64)
        throw input_error("precision \"double\": the device ", runtime_.device().name,
                          " has no cl_khr_fp64, expected a device with double precision");
    if (chunk_first_.empty()) {
        stats.total_ms = ms_since(start);
        return stats;
    }
    cl::Kernel kernel = runtime_.kernel("shade_vertices.cl", "shade_vertices", stats.variant);
    cl_call("running shade_vertices", [&] {
        cl::Context& ctx = runtime_.context();
        auto copy = [&](const void* data, size_t bytes) {
            return cl::Buffer(ctx, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, bytes, const_cast<void*>(data));
        };
        auto wrap = [&](const void* data, size_t bytes, cl_mem_flags flags) {
            return cl::Buffer(ctx, flags | CL_MEM_USE_HOST_PTR, bytes, const_cast<void*>(data));
        };
        cl::Buffer b_frame = copy(&frame, sizeof frame);
        cl::Buffer b_materials = copy(inputs.materials.data(), inputs.materials.size() * sizeof(ClsMaterial));
        cl::Buffer b_lights = copy(lights.data(), lights.size() * sizeof(ClsLight));
        cl::Buffer b_objects = copy(records.data(), records.size() * sizeof(ClsVertexObject));
        cl::Buffer b_first = copy(chunk_first_.data(), chunk_first_.size() * 4);
        cl::Buffer b_object = copy(chunk_object_.data(), chunk_object_.size() * 4);
        int arg = 0;
        kernel.setArg(arg++, b_frame);
        kernel.setArg(arg++, b_materials);
        kernel.setArg(arg++, b_lights);
        kernel.setArg(arg++, b_objects);
        kernel.setArg(arg++, b_first);
        kernel.setArg(arg++, b_object);
        kernel.setArg(arg++, static_cast<cl_uint>(chunk_first_.size()));
        std::vector<cl::Buffer> keep;
        for (auto& plane : planes_) {
            keep.push_back(runtime_.input_buffer(plane.data(), padded * 4));
            kernel.setArg(arg++, keep.back());
        }
        std::vector<cl::Buffer> outputs;
        for (auto* plane : {&out.r, &out.g, &out.b, &out.a}) {
            outputs.push_back(wrap(plane->data(), padded * 4, CL_MEM_WRITE_ONLY));
            kernel.setArg(arg++, outputs.back());
        }
        cl::Event done;
        runtime_.queue().enqueueNDRangeKernel(kernel, cl::NullRange,
                                              cl::NDRange(padded_global(chunk_first_.size())),
                                              cl::NDRange(kLocalSize), nullptr, &done);
        for (auto& b : outputs) {
            void* p = runtime_.queue().enqueueMapBuffer(b, CL_TRUE, CL_MAP_READ, 0, padded * 4);
            runtime_.queue().enqueueUnmapMemObject(b, p);
        }
        runtime_.queue().finish();
        stats.kernel_ms = event_ms(done);
        return 0;
    });
    stats.total_ms = ms_since(start);
    return stats;
}

InterpolateStats VertexShader::interpolate(const GBuffer& g, const RasterMesh& mesh,
                                           const VertexColours& colours, const ShadingInputs& inputs,
                                           Image& out, Interpolator where)
{
    const auto start = Clock::now();
    CLS_CHECK(g.has_barycentrics());
    CLS_CHECK_OP(colours.count, ==, mesh.positions.size());
    InterpolateStats stats;
    out.allocate(g.width, g.height, g.stride, out.format);
    // Textures are sampled on the host (the kernel does not take them).
    const SceneTextures* textures = kernel_samples_textures(inputs.textures.get()) ? inputs.textures.get() : nullptr;
    if (textures != nullptr)
        where = Interpolator::Host;
    stats.where = where;

    if (where == Interpolator::Host)
        stats.pixels_covered = interpolate_on_host(g, mesh, colours, inputs, textures, out);
    else
        interpolate_in_kernel(g, mesh, colours, inputs, out, stats);
    stats.total_ms = ms_since(start);
    return stats;
}

size_t VertexShader::interpolate_on_host(const GBuffer& g, const RasterMesh& mesh, const VertexColours& colours,
                                         const ShadingInputs& inputs, const SceneTextures* textures, Image& out)
{
    const float* bg = inputs.frame.background;
    const bool rgba8 = out.format == PixelFormat::Rgba8;
    // The colours interleaved (RGBA per vertex): a pixel's three gathers then touch
    // three cache lines instead of twelve.
    interleaved_.resize(4 * colours.count);
    for (size_t v = 0; v < colours.count; ++v) {
        interleaved_[4 * v] = colours.r[v], interleaved_[4 * v + 1] = colours.g[v];
        interleaved_[4 * v + 2] = colours.b[v], interleaved_[4 * v + 3] = colours.a[v];
    }
    const float* __restrict lit = interleaved_.data();
    const uint32_t* __restrict triangle = g.triangle.data();
    const uint32_t* __restrict material = g.material.data();
    const uint32_t* __restrict indices = mesh.indices.data();
    const float* __restrict b1 = g.b1.data();
    const float* __restrict b2 = g.b2.data();
    const ClsMaterial* __restrict materials = inputs.materials.data();
    uint32_t* __restrict out8 = rgba8 ? out.rgba8.data() : nullptr;
    float* __restrict planes[4] = {out.r.data(), out.g.data(), out.b.data(), out.a.data()};
    const uint32_t bg8 = pack_rgba8(bg[0], bg[1], bg[2], bg[3]);
    // Rows interleaved over the threads; each pixel written once.
    const int threads = worker_threads();
    std::vector<size_t> covered(threads, 0);
    run_parallel(threads, [&](int thread) {
        size_t count = 0;
        for (int y = thread; y < g.height; y += threads) {
            const size_t row = g.index(0, y);
            for (size_t i = row; i < row + static_cast<size_t>(g.stride); ++i) {
                const uint32_t tri = triangle[i];
                float c[4];
                if (tri == kNoMaterial) {
                    if (out8 != nullptr) {
                        out8[i] = bg8;
                    } else {
                        for (int k = 0; k < 4; ++k)
                            planes[k][i] = bg[k];
                    }
                    continue;
                }
                ++count;
                const uint32_t* idx = &indices[3 * static_cast<size_t>(tri)];
                const float* c0 = &lit[4 * static_cast<size_t>(idx[0])];
                const float* c1 = &lit[4 * static_cast<size_t>(idx[1])];
                const float* c2 = &lit[4 * static_cast<size_t>(idx[2])];
                const float w1 = b1[i], w2 = b2[i], w0 = 1.0f - w1 - w2;
                const float* ke = materials[material[i]].ke;
                for (int k = 0; k < 4; ++k)
                    c[k] = w0 * c0[k] + w1 * c1[k] + w2 * c2[k];
                if (textures == nullptr) {
                    for (int k = 0; k < 4; ++k)
                        c[k] += ke[k];
                } else {
                    // The classic per-vertex GLSL shader with a texture: the
                    // interpolated lit part times texture2D at the pixel's uv.
                    double tex[4];
                    material_texture_colour(*textures, material[i], g.u[i], g.v[i], tex);
                    const bool replace = replaces_colour(*textures, material[i]);
                    for (int k = 0; k < 4; ++k)
                        c[k] = replace ? static_cast<float>(tex[k]) : ke[k] + c[k] * static_cast<float>(tex[k]);
                }
                if (out8 != nullptr) {
                    out8[i] = pack_rgba8(c[0], c[1], c[2], c[3]);
                } else {
                    for (int k = 0; k < 4; ++k)
                        planes[k][i] = c[k];
                }
            }
        }
        covered[thread] = count;
    });
    size_t total = 0;
    for (size_t c : covered)
        total += c;
    return total;
}

void VertexShader::interpolate_in_kernel(const GBuffer& g, const RasterMesh& mesh, const VertexColours& colours,
                                         const ShadingInputs& inputs, Image& out, InterpolateStats& stats)
{
    const float* bg = inputs.frame.background;
    const bool rgba8 = out.format == PixelFormat::Rgba8;
    // The kernel: the host fills the background and lists the chunks with a covered pixel.
    fill_background(out, bg);
    pixel_chunks_.clear();
    for (size_t base = 0; base < g.plane_size(); base += kChunk) {
        bool any = false;
        for (int k = 0; k < kChunk; ++k)
            if (g.triangle[base + k] != kNoMaterial) {
                any = true;
                ++stats.pixels_covered;
            }
        if (any)
            pixel_chunks_.push_back(static_cast<uint32_t>(base));
    }
    if (pixel_chunks_.empty())
        return;
    std::string options = lighting_options(inputs) + (rgba8 ? "" : " -DCLS_OUTPUT_FLOAT");
    cl::Kernel kernel = runtime_.kernel("shade_vertices.cl", "interpolate_colours", options);
    cl_call("running interpolate_colours", [&] {
        cl::Context& ctx = runtime_.context();
        auto wrap = [&](const void* data, size_t bytes, cl_mem_flags flags) {
            return cl::Buffer(ctx, flags | CL_MEM_USE_HOST_PTR, bytes, const_cast<void*>(data));
        };
        const size_t plane = g.plane_size() * 4;
        std::vector<cl::Buffer> keep;
        int arg = 0;
        auto input = [&](const void* data, size_t bytes) {
            keep.push_back(runtime_.input_buffer(data, bytes));
            kernel.setArg(arg++, keep.back());
        };
        input(g.triangle.data(), plane);
        input(g.b1.data(), plane);
        input(g.b2.data(), plane);
        input(g.material.data(), plane);
        input(mesh.indices.data(), mesh.indices.size() * 4);
        for (const auto* c : {&colours.r, &colours.g, &colours.b, &colours.a})
            input(c->data(), c->size() * 4);
        input(inputs.materials.data(), inputs.materials.size() * sizeof(ClsMaterial));
        input(pixel_chunks_.data(), pixel_chunks_.size() * 4);
        const size_t pixels = pixel_chunks_.size() * kChunk;
        kernel.setArg(arg++, static_cast<cl_uint>(pixels));
        std::vector<cl::Buffer> outputs;
        if (rgba8) {
            outputs.push_back(wrap(out.rgba8.data(), plane, CL_MEM_READ_WRITE));
        } else {
            for (auto* p : {&out.r, &out.g, &out.b, &out.a})
                outputs.push_back(wrap(p->data(), plane, CL_MEM_READ_WRITE));
        }
        for (auto& b : outputs)
            kernel.setArg(arg++, b);
        // Work-items of one pixel each: a local size of a multiple of 16 keeps the lanes
        // of one chunk in one work-group.
        constexpr size_t kPixelLocal = 64;
        const size_t global = (pixels + kPixelLocal - 1) / kPixelLocal * kPixelLocal;
        cl::Event done;
        runtime_.queue().enqueueNDRangeKernel(kernel, cl::NullRange, cl::NDRange(global),
                                              cl::NDRange(kPixelLocal), nullptr, &done);
        for (auto& b : outputs) {
            void* p = runtime_.queue().enqueueMapBuffer(b, CL_TRUE, CL_MAP_READ, 0, plane);
            runtime_.queue().enqueueUnmapMemObject(b, p);
        }
        runtime_.queue().finish();
        stats.kernel_ms = event_ms(done);
        return 0;
    });
}

ReferenceVertexColours reference_shade_vertices(const std::vector<VertexObject>& objects,
                                                const ShadingInputs& inputs)
{
    ReferenceVertexColours ref;
    size_t total = 0;
    for (const VertexObject& o : objects)
        total = std::max(total, o.first_vertex + o.mesh->positions.size());
    for (auto* plane : {&ref.r, &ref.g, &ref.b, &ref.a})
        plane->assign(total, 0.0);
    for (const VertexObject& o : objects) {
        const glm::dmat3 normal_matrix = glm::transpose(glm::inverse(glm::dmat3(o.to_space)));
        const Mesh& m = *o.mesh;
        for (size_t i = 0; i < m.positions.size(); ++i) {
            const glm::dvec3 p = glm::dvec3(o.to_space * glm::dvec4(glm::dvec3(m.positions[i]), 1.0));
            const glm::dvec3 n = normal_matrix * glm::dvec3(m.normals[i]);
            const double pp[3] = {p.x, p.y, p.z}, nn[3] = {n.x, n.y, n.z};
            double c[4];
            reference_shade_point(inputs, pp, nn, o.material, c);
            // The lit part: the full colour less Ke (exact to double rounding).
            const float* ke = inputs.materials[o.material].ke;
            const size_t j = o.first_vertex + i;
            ref.r[j] = c[0] - ke[0], ref.g[j] = c[1] - ke[1];
            ref.b[j] = c[2] - ke[2], ref.a[j] = c[3] - ke[3];
        }
    }
    return ref;
}

ReferenceImage reference_interpolate(const GBuffer& g, const RasterMesh& mesh,
                                     const ReferenceVertexColours& colours, const ShadingInputs& inputs)
{
    CLS_CHECK(g.has_barycentrics());
    ReferenceImage ref;
    ref.width = g.width, ref.height = g.height, ref.stride = g.stride;
    const size_t n = g.plane_size();
    ref.r.assign(n, inputs.frame.background[0]);
    ref.g.assign(n, inputs.frame.background[1]);
    ref.b.assign(n, inputs.frame.background[2]);
    ref.a.assign(n, inputs.frame.background[3]);
    ref.valid.assign(n, 0);
    const SceneTextures* textures = kernel_samples_textures(inputs.textures.get()) ? inputs.textures.get() : nullptr;
    for (int y = 0; y < g.height; ++y)
        for (int x = 0; x < g.width; ++x) {
            const size_t i = g.index(x, y);
            const uint32_t tri = g.triangle[i];
            if (tri == kNoMaterial)
                continue;
            const uint32_t* idx = &mesh.indices[3 * static_cast<size_t>(tri)];
            const double w1 = g.b1[i], w2 = g.b2[i], w0 = 1.0 - w1 - w2;
            auto blend = [&](const std::vector<double>& c) {
                return w0 * c[idx[0]] + w1 * c[idx[1]] + w2 * c[idx[2]];
            };
            const double lit[4] = {blend(colours.r), blend(colours.g), blend(colours.b), blend(colours.a)};
            const uint32_t material = g.material[i];
            const float* ke = inputs.materials[material].ke;
            double t[4] = {1, 1, 1, 1};
            bool replace = false;
            if (textures != nullptr) {
                material_texture_colour(*textures, material, g.u[i], g.v[i], t);
                replace = replaces_colour(*textures, material);
            }
            double c[4];
            for (int k = 0; k < 4; ++k)
                c[k] = replace ? t[k] : ke[k] + lit[k] * t[k];
            ref.r[i] = c[0], ref.g[i] = c[1], ref.b[i] = c[2], ref.a[i] = c[3];
            ref.valid[i] = 1;
        }
    return ref;
}

} // namespace clshade
