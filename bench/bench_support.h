// What clshade-bench is made of besides its cases: synthetic G-buffers and light sets
// whose coverage and light overlap are set exactly, a timer that keeps every sample, the
// error of a kernel image against the double reference on a pixel sample, and child
// processes (for cold starts with an empty PoCL cache and for peak resident memory).
#pragma once

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "host/gbuffer/gbuffer.h"
#include "host/image/image.h"
#include "host/opencl/opencl_runtime.h"
#include "host/mesh/mesh.h"
#include "host/testing/shapes.h"
#include "host/render/renderer.h"
#include "host/scene/scene.h"
#include "host/shade/pixel_shader.h"

namespace clshade::bench {

// A bumpy surface in view space seen through a 45-degree camera, every pixel at depth 2.7
// to 3.3 with normals that vary over the frame (so that diffuse and specular both vary).
// Only pixels inside a centred disk whose area is `coverage` of the frame are covered
// (1: every pixel). `materials` > 1 assigns material (x / 64) % materials, so that most
// chunks have one material and some have two.
GBuffer make_surface_gbuffer(int width, int height, double coverage, int materials = 1);

// The frame's shading inputs: `lights` point lights (attenuation (1, 0.05, 0.01) unless
// `attenuation` is false) spread in front of the surface, the classic clay material
// (specular unless `specular` is false, emissive when `emissive`), `materials` copies of
// it with slightly different colours.
struct LightSetup {
    int lights = 1;
    bool attenuation = true;
    bool specular = true;
    bool emissive = false;
    // Kd.a = 1: the lights add to alpha; false: Kd.a = 0, as a scene file's default
    // material (alpha is then Ke.a + Ka.a sum(La.a), the kernel skips the lights' alpha).
    bool light_alpha = false;
    int materials = 1;
    double range = INFINITY; // every light's own range
    Precision precision = Precision::Precise;
};
ShadingInputs make_inputs(const LightSetup& setup);

// `count` point lights placed just in front of random covered surface points of `g`,
// each with range `range`; returns the inputs. Seeded: the same every run.
ShadingInputs make_ranged_lights(const GBuffer& g, int count, double range, Precision precision);

// The range at which `count` lights placed as make_ranged_lights does reach each covered
// pixel `overlap` times on average (from the surface's area in view space).
double range_for_overlap(const GBuffer& g, int count, double overlap);

// The mean number of lights within range of a covered pixel (over a sample of pixels).
double mean_lights_per_pixel(const GBuffer& g, const ShadingInputs& inputs);

// Error of a float kernel image against the double reference over every `step`-th
// covered pixel (all lights, their own ranges, no cutoff).
struct SampledError {
    double max_abs = 0, rmse = 0;
    size_t samples = 0;
};
SampledError sampled_error(const GBuffer& g, const ShadingInputs& inputs, const Image& kernel,
                           size_t step);

// A UV sphere of about `triangles` triangles (radius 1, unit normals), for the
// million-triangle case.
Mesh make_dense_sphere(size_t triangles);

// Median and minimum of samples (ms).
struct Timing {
    double median = 0, min = 0;
    int runs = 0;
};
Timing summarise(std::vector<double> samples);

// Peak resident set size of this process so far, in bytes (getrusage ru_maxrss).
size_t peak_rss_bytes();

// Runs `command` through the shell and returns its standard output (exit status in
// *status).
std::string capture(const std::string& command, int* status = nullptr);

// A fresh empty folder under the system temp folder.
std::string make_temp_dir(const std::string& prefix);

// ---- per-vertex against per-pixel (clshade-bench's vertex rows, clshade-bench-vertex) ----

// The tessellation sweep's scene: the sphere seen from z = 3, a white point light close to
// its front (a highlight that per-vertex lighting misses at coarse tessellations).
Scene vertex_sweep_scene(const std::filesystem::path& mesh, int width, int height);

// One scene through both paths: warm render times (raster + shading) and the difference
// of the Gouraud image from the per-pixel one (compare mode, colours as displayed).
struct PathComparison {
    std::string name;
    size_t triangles = 0, vertices = 0, pixels = 0;
    double rmse = 0, max_abs = 0, over1 = 0, over8 = 0;
    double pixel_ms = 0, vertex_ms = 0;             // raster + shading, median
    double pixel_min_ms = 0, vertex_min_ms = 0;     // raster + shading, fastest run
    double pixel_shade_ms = 0, vertex_shade_ms = 0; // shading alone, median
    double vertex_kernel_ms = 0, interpolate_ms = 0;
    double vertex_kernel_interp_ms = 0;             // vertex path, kernel interpolation
    double interpolate_kernel_ms = 0;
};

// Renders `scene` in pixel and vertex mode, taking turns run by run (one warm-up each), and
// once in compare mode for the difference; kernel_interpolation adds the vertex path with
// the interpolation done by the OpenCL kernel.
PathComparison compare_pixel_and_vertex(Renderer& renderer, Scene scene, const std::string& name, int runs,
                                        bool kernel_interpolation);

// kernels/copy_gbuffer.cl, the yardstick of the kernel rows: the shading kernel's
// G-buffer reads and output writes over the chunks with a covered pixel, no lighting.
class CopyKernel {
public:
    // Builds the kernel for out's format and `chunk_pixels`, and the chunk list of `g`
    // (which must outlive this object).
    CopyKernel(OpenClRuntime& runtime, const GBuffer& g, const Image& out, int chunk_pixels, size_t local_size);

    // One run into `out`; returns the device time in ms, and the process's CPU time
    // during it in *cpu_ms when given.
    double run(Image& out, double* cpu_ms = nullptr);

private:
    OpenClRuntime& runtime_;
    const GBuffer& g_;
    cl::Kernel kernel_;
    std::vector<uint32_t> chunks_;
    size_t local_size_;
};

} // namespace clshade::bench
