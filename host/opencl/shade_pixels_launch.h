// Typed launches of the pixel kernels: each owns its kernel's argument list, in the
// kernel's order, and is the only code that binds it.
//
//   kernels/shade_pixels.cl  shade_pixels   the lighting model over a list of chunks
//   kernels/copy_gbuffer.cl  copy_gbuffer   the same reads and writes without lighting
#pragma once

#include "host/opencl/engine_layer.h"

#include <cstdint>
#include <vector>

#include "host/gbuffer/gbuffer.h"
#include "host/image/image.h"
#include "host/opencl/opencl_runtime.h"
#include "kernels/shading_model.h"

namespace clshade {

struct SceneTextures; // host/texture/texture.h

// The OpenCL local size of clshade's kernels (the benchmarks try others). Fixed: with
// PoCL's work-group specialization on (POCL_WORK_GROUP_SPECIALIZATION=1, not clshade's
// default: apply_driver_settings), every new local size costs a compile at the first launch.
inline constexpr size_t kLocalSize = 8;

// What shade_pixels reads. Every pointer and reference must stay valid until the launch
// has finished; the G-buffer planes are used in place (zero-copy on a CPU device).
struct ShadePixelsInputs {
    const ClsFrame* frame = nullptr;
    const std::vector<ClsMaterial>* materials = nullptr;
    const std::vector<ClsLight>* lights = nullptr; // may be empty
    const GBuffer* gbuffer = nullptr;
    const std::vector<uint32_t>* chunks = nullptr; // first pixel of each chunk to shade
    // Per light tile, CSR: tile t's lights are tile_lights[tile_offsets[t] .. [t + 1]).
    // Empty without light lists.
    const std::vector<uint32_t>* tile_offsets = nullptr;
    const std::vector<uint32_t>* tile_lights = nullptr;
    // The materials' textures, bound when the variant samples them (CLS_TEXTURES).
    const SceneTextures* textures = nullptr;
};

// Output buffers over an image's pixels, in the kernels' argument order: one RGBA8 plane,
// or the four float planes r, g, b, a. Used in place.
std::vector<cl::Buffer> image_output_buffers(cl::Context& context, Image& out);

class ShadePixelsLaunch {
public:
    // Binds every argument of `kernel` (a build of shade_pixels): the inputs, a counter of
    // covered pixels with non-finite inputs, and `outputs` (image_output_buffers, or
    // device buffers of the variant's output type).
    ShadePixelsLaunch(OpenClRuntime& runtime, cl::Kernel& kernel, const ShadePixelsInputs& inputs,
                      std::vector<cl::Buffer> outputs);

    // Enqueues the kernel over the chunks; returns its profiling event.
    cl::Event enqueue(size_t local_size = kLocalSize);

    // After the queue has finished: the covered pixels the kernel found non-finite.
    uint32_t invalid_pixels();

    std::vector<cl::Buffer>& outputs() { return outputs_; }

private:
    OpenClRuntime& runtime_;
    cl::Kernel& kernel_;
    size_t chunk_count_ = 0;
    std::vector<cl::Buffer> keep_; // every input buffer, alive until the launch ends
    cl::Buffer invalid_;
    std::vector<cl::Buffer> outputs_;
};

// copy_gbuffer over `chunks` (built for out's format and chunk size): the memory-bound
// yardstick of the benchmarks. Waits for it; returns its device time in ms, and the
// process's CPU time during it in *cpu_ms when given.
double run_copy_gbuffer(OpenClRuntime& runtime, cl::Kernel& kernel, const GBuffer& gbuffer,
                        const std::vector<uint32_t>& chunks, Image& out, double* cpu_ms = nullptr,
                        size_t local_size = kLocalSize);

} // namespace clshade
