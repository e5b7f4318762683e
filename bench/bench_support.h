// What clshade-bench is made of besides its cases: synthetic G-buffers and light sets
// whose coverage and light overlap are set exactly, a timer that keeps every sample, the
// error of a kernel image against the double reference on a pixel sample, and child
// processes (for cold starts with an empty PoCL cache and for peak resident memory).
#pragma once

#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "host/gbuffer.h"
#include "host/image.h"
#include "host/mesh.h"
#include "host/shading.h"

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

} // namespace clshade::bench
