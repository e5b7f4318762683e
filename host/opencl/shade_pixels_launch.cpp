#include "host/opencl/shade_pixels_launch.h"

#include "host/common/errors.h"
#include "host/common/timing.h"
#include "host/texture/texture.h"

namespace clshade {
namespace {

// A read-only copy of a small array (at least one element: OpenCL buffers may not be empty).
template <typename T>
cl::Buffer copied(cl::Context& context, const std::vector<T>& v)
{
    std::vector<T> padded = v;
    if (padded.empty())
        padded.push_back(T{});
    return cl::Buffer(context, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, padded.size() * sizeof(T), padded.data());
}

// A list used in place (a per-frame list: no copy), or a padded copy when empty.
cl::Buffer in_place_or_padded(OpenClRuntime& runtime, const std::vector<uint32_t>& v)
{
    return v.empty() ? copied(runtime.context(), v) : runtime.input_buffer(v.data(), v.size() * sizeof(uint32_t));
}

// The G-buffer's position, normal and material planes, in the kernels' order.
void gbuffer_planes(OpenClRuntime& runtime, const GBuffer& g, std::vector<cl::Buffer>& out)
{
    const size_t plane = g.plane_size() * sizeof(float);
    for (const PlaneVector<float>* p : {&g.px, &g.py, &g.pz, &g.nx, &g.ny, &g.nz})
        out.push_back(runtime.input_buffer(p->data(), plane));
    out.push_back(runtime.input_buffer(g.material.data(), plane));
}

size_t global_size(size_t items, size_t local) { return (items + local - 1) / local * local; }

} // namespace

std::vector<cl::Buffer> image_output_buffers(cl::Context& context, Image& out)
{
    const cl_mem_flags flags = CL_MEM_WRITE_ONLY | CL_MEM_USE_HOST_PTR;
    const size_t plane = static_cast<size_t>(out.stride) * out.height * sizeof(float);
    std::vector<cl::Buffer> buffers;
    if (out.format == PixelFormat::Float) {
        for (PlaneVector<float>* p : {&out.r, &out.g, &out.b, &out.a})
            buffers.emplace_back(context, flags, plane, p->data());
    } else {
        buffers.emplace_back(context, flags, plane, out.rgba8.data());
    }
    return buffers;
}

ShadePixelsLaunch::ShadePixelsLaunch(OpenClRuntime& runtime, cl::Kernel& kernel, const ShadePixelsInputs& in,
                                     std::vector<cl::Buffer> outputs)
    : runtime_(runtime), kernel_(kernel), chunk_count_(in.chunks->size()), outputs_(std::move(outputs))
{
    cl::Context& ctx = runtime.context();
    const GBuffer& g = *in.gbuffer;
    keep_.push_back(cl::Buffer(ctx, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, sizeof(ClsFrame),
                               const_cast<ClsFrame*>(in.frame)));
    keep_.push_back(copied(ctx, *in.materials));
    keep_.push_back(copied(ctx, *in.lights));
    gbuffer_planes(runtime, g, keep_);
    keep_.push_back(in_place_or_padded(runtime, *in.chunks));
    int arg = 0;
    for (cl::Buffer& b : keep_)
        kernel.setArg(arg++, b);
    kernel.setArg(arg++, static_cast<cl_uint>(chunk_count_));
    keep_.push_back(in_place_or_padded(runtime, *in.tile_offsets));
    kernel.setArg(arg++, keep_.back());
    keep_.push_back(in_place_or_padded(runtime, *in.tile_lights));
    kernel.setArg(arg++, keep_.back());
    const cl_uint zero = 0;
    invalid_ = cl::Buffer(ctx, CL_MEM_READ_WRITE | CL_MEM_COPY_HOST_PTR, sizeof zero, const_cast<cl_uint*>(&zero));
    kernel.setArg(arg++, invalid_);
    for (cl::Buffer& b : outputs_)
        kernel.setArg(arg++, b);
    const size_t plane = g.plane_size() * sizeof(float);
    const bool mapping = kernel_maps_surfaces(in.textures);
    if (kernel_samples_textures(in.textures) || mapping) {
        // After the outputs: the G-buffer's u and v planes, the materials' bindings, the texels.
        const SceneTextures& t = *in.textures;
        keep_.push_back(runtime.input_buffer(g.u.data(), plane));
        kernel.setArg(arg++, keep_.back());
        keep_.push_back(runtime.input_buffer(g.v.data(), plane));
        kernel.setArg(arg++, keep_.back());
        keep_.push_back(copied(ctx, t.materials));
        kernel.setArg(arg++, keep_.back());
        const void* texels = t.rgba8 ? static_cast<const void*>(t.texels8.data()) : t.texels.data();
        keep_.push_back(runtime.input_buffer(texels, t.bytes()));
        kernel.setArg(arg++, keep_.back());
    }
    if (mapping) {
        // Surface mapping: the tangent planes and the materials' mappings.
        CLS_CHECK(g.has_tangents());
        for (const PlaneVector<float>* p : {&g.tx, &g.ty, &g.tz, &g.tw}) {
            keep_.push_back(runtime.input_buffer(p->data(), plane));
            kernel.setArg(arg++, keep_.back());
        }
        keep_.push_back(copied(ctx, in.textures->mappings));
        kernel.setArg(arg++, keep_.back());
    }
}

cl::Event ShadePixelsLaunch::enqueue(size_t local_size)
{
    cl::Event done;
    runtime_.queue().enqueueNDRangeKernel(kernel_, cl::NullRange, cl::NDRange(global_size(chunk_count_, local_size)),
                                          cl::NDRange(local_size), nullptr, &done);
    return done;
}

uint32_t ShadePixelsLaunch::invalid_pixels()
{
    cl_uint invalid = 0;
    runtime_.queue().enqueueReadBuffer(invalid_, CL_TRUE, 0, sizeof invalid, &invalid);
    return invalid;
}

double run_copy_gbuffer(OpenClRuntime& runtime, cl::Kernel& kernel, const GBuffer& g,
                        const std::vector<uint32_t>& chunks, Image& out, double* cpu_ms, size_t local_size)
{
    cl::Context& ctx = runtime.context();
    std::vector<cl::Buffer> keep;
    gbuffer_planes(runtime, g, keep);
    keep.push_back(runtime.input_buffer(chunks.data(), chunks.size() * sizeof(uint32_t)));
    int arg = 0;
    for (cl::Buffer& b : keep)
        kernel.setArg(arg++, b);
    kernel.setArg(arg++, static_cast<cl_uint>(chunks.size()));
    std::vector<cl::Buffer> outputs = image_output_buffers(ctx, out);
    for (cl::Buffer& b : outputs)
        kernel.setArg(arg++, b);
    cl::Event done;
    const double cpu_before = process_cpu_ms();
    runtime.queue().enqueueNDRangeKernel(kernel, cl::NullRange, cl::NDRange(global_size(chunks.size(), local_size)),
                                         cl::NDRange(local_size), nullptr, &done);
    runtime.queue().finish();
    if (cpu_ms != nullptr)
        *cpu_ms = process_cpu_ms() - cpu_before;
    return event_ms(done);
}

} // namespace clshade
