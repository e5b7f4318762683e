// Per-pixel shading of a G-buffer with the OpenCL kernel kernels/shade_pixels.cl.
//
// The host inspects the lights and materials once and builds the kernel variant that
// has only the terms the scene needs (see variant_options); it lists the chunks of
// pixels that anything covers (so empty pixels cost nothing), fills the others with the
// background, and, where lights have a finite range, gives each 16x16 tile the list of
// lights that can reach its depth bounds (tiled deferred shading).
#pragma once

#include "host/opencl/engine_layer.h"

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "host/raster/coverage.h"
#include "host/gbuffer/gbuffer.h"
#include "host/image/image.h"
#include "host/opencl/opencl_runtime.h"
#include "host/model/kernel_variant.h"
#include "host/model/shading_inputs.h"

namespace clshade {

// Side of the square tiles that get light lists (kernels/layout.h).
inline constexpr int kLightTile = CLS_TILE;

// What one shading call did and how long each part took.
struct ShadeStats {
    size_t pixels_covered = 0; // covered pixels with finite inputs, shaded
    size_t pixels_invalid = 0; // covered pixels with a non-finite input: background
    size_t chunks = 0;         // 16-pixel chunks the kernel shaded
    size_t light_pairs = 0;    // sum over tiles of lights in the tile's list
    bool light_lists = false;
    std::string variant;       // build options of the kernel
    int chunk_pixels = kChunk; // pixels per work-item
    double scan_ms = 0;        // host: coverage index (when not given), chunk list, background, tile bounds
    double prepare_ms = 0;     // host: scan_ms and the light lists
    double kernel_ms = 0;      // device time of the shading kernel (profiling events)
    // CPU time of every thread of the process during the launch: on a CPU device, the
    // work the kernel did, which a loaded machine inflates far less than kernel_ms.
    double kernel_cpu_ms = 0;
    double total_ms = 0; // wall time of the whole call
};

class PixelShader {
public:
    explicit PixelShader(OpenClRuntime& runtime) : runtime_(runtime) {}

    // Shades every covered pixel of `gbuffer` into `out` (resized to the G-buffer; RGBA8
    // or float per out.format). Pixels nothing covers, and covered pixels with a
    // non-finite position or normal, get the frame's background. `coverage` is the
    // G-buffer's coverage index (host/raster/coverage.h) when the caller has it, as after
    // rasterize(); it must describe `gbuffer` as it is now. Without it, shade() builds one
    // from the material plane.
    ShadeStats shade(const GBuffer& gbuffer, const ShadingInputs& inputs, Image& out,
                     const CoverageIndex* coverage = nullptr);

    // Forces per-tile light lists on or off (default: on when a light has a finite
    // effective range and there is more than one light). For benchmarks.
    void set_light_lists(int mode) { light_lists_mode_ = mode; }

    // Kernel shape knobs for benchmarks: the OpenCL local size (default 8) and the pixels
    // per work-item (16, or 32 where the rows are a multiple of it and light lists are
    // off; each part of 16 lanes is shaded in turn). Each new value builds a new variant.
    void set_local_size(int local) { local_size_ = local; }
    // false: build the full kernel (every term, per-pixel materials) whatever the scene
    // needs, for tests and benchmarks that compare it with the skipped-term variants.
    void set_skip_terms(bool skip) { skip_terms_ = skip; }
    void set_chunk_pixels(int pixels) { chunk_pixels_ = pixels; }

    // Device time (ms) of kernels/copy_gbuffer.cl, the memory-bound yardstick: it reads
    // the same G-buffer planes over the chunks of the last shade() call (same G-buffer)
    // and writes `out` in its format (as shade left it); no lighting.
    // *cpu_ms, when given, receives the CPU time the launch took (see kernel_cpu_ms).
    double copy_kernel_ms(const GBuffer& gbuffer, Image& out, int chunk_pixels = kChunk, double* cpu_ms = nullptr);

private:
    OpenClRuntime& runtime_;
    int light_lists_mode_ = -1; // -1 automatic, 0 off, 1 on
    int local_size_ = 8;
    int chunk_pixels_ = kChunk;
    bool skip_terms_ = true;
    std::map<std::string, cl::Kernel> kernels_; // by build options
    std::vector<uint32_t> chunks_;
    std::vector<std::vector<uint32_t>> band_chunks_; // per thread of the preparation pass
    std::vector<uint32_t> tile_offsets_, tile_lights_;
};

} // namespace clshade
