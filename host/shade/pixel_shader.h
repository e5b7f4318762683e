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
#include "host/opencl/shade_pixels_launch.h"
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

// How shade() runs the kernel. The defaults are the product's; the benchmarks and tests
// vary them to compare kernel shapes and variants.
struct ShadeOptions {
    int light_lists = -1; // per-tile light lists: -1 automatic, 0 off, 1 on
    // Pixels per work-item: 16, or 32 where the rows are a multiple of it and light lists
    // are off (each part of 16 lanes is shaded in turn).
    int chunk_pixels = kChunk;
    size_t local_size = kLocalSize; // the OpenCL local size
    // false: the full kernel (every term, per-pixel materials) whatever the scene needs.
    bool skip_terms = true;
};

class PixelShader {
public:
    explicit PixelShader(OpenClRuntime& runtime) : runtime_(runtime) {}

    // Shades every covered pixel of `gbuffer` into `out` (resized to the G-buffer; RGBA8
    // or float per out.format). Pixels nothing covers, and covered pixels with a
    // non-finite position or normal, get the frame's background. `coverage` is the
    // G-buffer's coverage index (host/raster/coverage.h) when the caller has it, as after
    // rasterize(); it must describe `gbuffer` as it is now. Without it, shade() builds one
    // from the material plane. Each new variant or option builds a kernel, kept.
    ShadeStats shade(const GBuffer& gbuffer, const ShadingInputs& inputs, Image& out,
                     const CoverageIndex* coverage = nullptr, const ShadeOptions& options = {});

    // Builds the kernel that shade() will run for `inputs` into an image of `format`, as
    // far as it can tell before the G-buffer exists (light lists that turn out not to pay
    // change the variant, and shade() then builds that one). For building the program on
    // a thread while the G-buffer is rasterized: the caller must not call shade() on this
    // PixelShader until prebuild() has returned.
    void prebuild(const ShadingInputs& inputs, PixelFormat format, const ShadeOptions& options = {});

private:
    // Lists the chunks to shade and fills the others with the background; with lists,
    // also gathers each light tile's position bounds into lo and hi.
    void list_chunks(const GBuffer& g, const CoverageIndex& coverage, const ClsFrame& frame, int chunk,
                     std::vector<float>* lo, std::vector<float>* hi, Image& out);
    // Builds the per-tile light lists from the tile bounds; false when, in automatic mode,
    // they would cull almost nothing (then none are kept).
    bool make_light_lists(const std::vector<ClsLight>& lights, const std::vector<float>& lo,
                          const std::vector<float>& hi, uint32_t tiles_x, bool automatic);
    // The kernel built with these options (built and kept on first use).
    cl::Kernel& kernel_for(const std::string& options);
    // Runs the kernel built with stats.variant over the chunk list.
    void launch(const ShadeOptions& options, const ClsFrame& frame,
                const std::vector<ClsMaterial>& materials, const std::vector<ClsLight>& lights,
                const GBuffer& g, const ShadingInputs& inputs, Image& out, ShadeStats& stats);

    OpenClRuntime& runtime_;
    std::map<std::string, cl::Kernel> kernels_; // by build options
    std::vector<uint32_t> chunks_;
    std::vector<std::vector<uint32_t>> band_chunks_; // per thread of the preparation pass
    std::vector<uint32_t> tile_offsets_, tile_lights_;
};

// Folds the single material's Kd, Ks and Ka into the lights' colours and the ambient sum,
// and with scale_255 the RGBA8 conversion's 255 too (with Ke): CLS_PREMULTIPLIED.
void premultiply(ClsMaterial& material, std::vector<ClsLight>& lights, ClsFrame& frame, bool scale_255);

} // namespace clshade
