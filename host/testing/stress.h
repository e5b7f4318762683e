// The stress suite: G-buffers and shading parameters at the edges of the float range, and
// the measure of a kernel's error on them against the double-precision reference.
//
// Each StressCase is a G-buffer of `samples` pixels (rows of up to 1024) together with
// the lights and materials that put one part of the model at an edge: grazing angles,
// R.V within a few ulp of 1 at shininess up to 1e4, the light on the surface, positions
// at 1e20 and 1e-20, normals of length 0, 1e-30 and 1e30, attenuation coefficients from
// 1e-10 to 1e10, denormals, colours of 0 and 1e30, non-finite inputs, and random
// well-conditioned pixels. Every case carries the bound the precise kernel must meet on
// it (docs/accuracy.md); evaluate() measures a kernel's float colours against it.
//
// The generator is deterministic for a given seed and sample count. It is used by the
// tests (small counts), bench/stress_bench (full size) and tools/make_edge_gbuffer.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "host/gbuffer/gbuffer.h"
#include "host/image/image.h"
#include "host/opencl/opencl_runtime.h"
#include "host/reference/reference.h"
#include "host/shade/pixel_shader.h"

namespace clshade::stress {

// How a case's error is measured, channel by channel, with k the kernel's colour and r
// the reference's (both clamped to the float range, see below):
//   Absolute: |k - r|
//   Relative: |k - r| / max(|r|, floor * S), S the largest value the channel's terms
//             could reach at the pixel, |Ke| + |Ka La| + sum att(d) (|Kd Ld| + |Ks Ls|):
//             relative to the colour, or to floor * S where the colour is smaller
// Where |r| exceeds the largest float the expected float colour is +-FLT_MAX (the model
// saturates, see docs/accuracy.md), and k is compared with that.
enum class BoundKind { Absolute, Relative };

struct Bound {
    BoundKind kind = BoundKind::Absolute;
    double value = 1e-5; // the largest error allowed in precise mode
    double floor = 1e-3; // Relative only: the fraction of S below which the error is absolute
};

struct StressCase {
    std::string name;        // short, for tables: "grazing", "rv_near_one", ...
    std::string description; // one line: what is at the edge
    GBuffer gbuffer;         // `samples` covered pixels, then uncovered padding
    ShadingInputs inputs;    // lights and materials of the case (view space, eye at 0)
    Bound bound;
    size_t samples = 0;
    // Pixels with a non-finite input (NaN or Inf in P or N): they must be counted invalid
    // and written as the background; the case's other pixels are finite.
    size_t non_finite_inputs = 0;
};

// Every stress case. `samples` is the pixel count of each edge case; the well-conditioned
// case gets `random_samples` (the million at full size). Deterministic in `seed`.
std::vector<StressCase> make_stress_cases(uint64_t seed, size_t samples, size_t random_samples);

// One case by name (as in make_stress_cases); throws InputError for an unknown name.
StressCase make_stress_case(const std::string& name, uint64_t seed, size_t samples);

// The names of the cases, in make_stress_cases' order.
std::vector<std::string> stress_case_names();

// The error of a float image of a case against the double reference.
struct StressResult {
    size_t samples = 0;      // valid pixels compared
    size_t non_finite = 0;   // valid pixels where the kernel's colour is not finite
    size_t wrong_invalid = 0; // invalid pixels not written exactly as the background
    double max_error = 0;    // by the case's bound kind
    double max_abs = 0;      // |k - r| over every channel, for reference
    double max_rel = 0;      // |k - r| / |r| over channels with |r| > 1e-3
    size_t worst_pixel = 0;  // index into the G-buffer planes
    int worst_channel = 0;
    double worst_kernel = 0, worst_reference = 0;
    bool passed(const Bound& b) const { return non_finite == 0 && wrong_invalid == 0 && max_error <= b.value; }
};

// Compares `kernel` with the reference of the case over every pixel: valid pixels by the
// bound, invalid ones (non-finite inputs) against the background. Float colours (a float
// Image, or planes from KernelOutput::Float) are compared with the reference saturated to
// the float range (float_range), the double mode's double colours with it as it is.
StressResult evaluate(const StressCase& c, const Image& kernel, const ReferenceImage& reference);
StressResult evaluate(const StressCase& c, const ReferenceImage& kernel, const ReferenceImage& reference,
                      bool float_range);

// Shades a case with the ordinary kernel path (PixelShader, float output) in `precision`
// (Precise or Fast) with the power formula `power`, or, for Precision::Double, with
// shade_device_double, and measures it against `reference` (reference_shade_pixels of
// the case). `stats` (optional) receives the shader's statistics.
StressResult run_stress_case(OpenClRuntime& runtime, const StressCase& c, Precision precision,
                             PowerFormula power, const ReferenceImage& reference,
                             ShadeStats* stats = nullptr);

// One line describing the worst pixel's inputs: P, N, its material and the case's lights.
std::string describe_pixel(const StressCase& c, size_t pixel);

// Every case in one: the pixels of all `cases` stacked in one G-buffer (rows of 1024),
// their materials concatenated (material indices renumbered), every case's lights and
// the sum of their ambient terms. Each pixel is then lit by all the lights, so the
// combined case has its own bound: relative 1e-4 with a floor of 0.1 (docs/accuracy.md).
StressCase combine_cases(const std::vector<StressCase>& cases);

// Writes a case as the files `clshade shade GB.exr SCENE.json` reads: DIR/STEM.exr (its
// G-buffer, host/gbuffer/gbuffer.h write_gbuffer_exr) and DIR/STEM.json (its lights in view
// space and its materials; one placeholder object, DIR/unused.obj, which shade ignores).
// Returns the two paths. Throws InputError when a file cannot be written.
std::pair<std::filesystem::path, std::filesystem::path>
write_case_files(const StressCase& c, const std::filesystem::path& dir, const std::string& stem);

// ---------------------------------------------------------------------------------------
// Test scenes of the precision modes.

// An analytic sphere (centre (0, 0, -3), radius 1) seen from the eye at the origin
// looking down -Z with a vertical field of view of fovy_deg: positions and normals are
// ray-traced in double and stored in float, the normals scaled by `normal_scale` (an
// interpolated normal is not unit). With fovy_deg <= 18 the sphere covers every pixel.
GBuffer make_sphere_gbuffer(int width, int height, double fovy_deg = 18, double normal_scale = 1);

// One point light placed (at distance 2 from the surface) where the mirror reflection of
// the eye at pixel (x, y) of `gbuffer` points, so the highlight's centre is that pixel,
// with attenuation (1, 0.05, 0.02); one material with the given shininess (Ka 0.2,
// Kd (0.8, 0.5, 0.3, 0.6), Ks 0.5). The colours stay below about 1.3.
ShadingInputs make_highlight_inputs(const GBuffer& gbuffer, int x, int y, double shininess);

// ---------------------------------------------------------------------------------------
// The shading kernel launched directly, for what the ordinary path (PixelShader) does not
// expose: double output planes (the double mode's 1e-12 check; the ordinary path stores
// float colours) and extra build options (benchmarks of formulations).

enum class KernelOutput { Rgba8, Float, Double };

struct KernelRun {
    ReferenceImage colours;         // the colours (RGBA8 as value / 255); background where not shaded
    std::vector<double> kernel_ms;  // device time of each launch (profiling events)
    double cpu_ms = 0;              // process CPU time per launch (all threads), less load-sensitive
    std::string options;            // the build options used
};

// Launches kernels/shade_pixels.cl over every chunk of `gbuffer` that holds a covered pixel
// with finite inputs, built with variant_options(inputs) plus `extra_options` (and
// CLS_OUTPUT_FLOAT / CLS_OUTPUT_DOUBLE per `output`; Double needs inputs.precision ==
// Precision::Double). No light lists. The kernel is launched `runs` times back to back on
// the same buffers (for timings; the program is built before the first). Throws
// DeviceError without fp64 where needed.
KernelRun shade_with_options(OpenClRuntime& runtime, const GBuffer& gbuffer, const ShadingInputs& inputs,
                             const std::string& extra_options, KernelOutput output, int runs = 1);

// The double mode with double output planes: shade_with_options in Precision::Double.
ReferenceImage shade_device_double(OpenClRuntime& runtime, const GBuffer& gbuffer,
                                   const ShadingInputs& inputs);

} // namespace clshade::stress
