#include "bench/bench_support.h"

#include "host/opencl/shade_pixels_launch.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <random>
#include <thread>

#include <sys/resource.h>
#include <unistd.h>

#include "host/common/errors.h"
#include "host/reference/reference.h"

namespace clshade::bench {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kTanHalfFov = 0.41421356237309503; // tan(22.5 degrees)

void store4(float* out, double a, double b, double c, double d)
{
    out[0] = static_cast<float>(a), out[1] = static_cast<float>(b);
    out[2] = static_cast<float>(c), out[3] = static_cast<float>(d);
}

} // namespace

GBuffer make_surface_gbuffer(int width, int height, double coverage, int materials)
{
    GBuffer g;
    g.allocate(width, height, false, size_t(1) << 34);
    const double aspect = static_cast<double>(width) / height;
    const double cx = width * 0.5, cy = height * 0.5;
    const double r2 = coverage >= 1 ? INFINITY : coverage * width * height / kPi;
    auto rows = [&](int t, int threads) {
        for (int y = t; y < height; y += threads)
            for (int x = 0; x < width; ++x) {
                const size_t i = g.index(x, y);
                const double dx = x + 0.5 - cx, dy = y + 0.5 - cy;
                if (dx * dx + dy * dy > r2)
                    continue;
                const double u = (x + 0.5) / width * 2 - 1, v = 1 - (y + 0.5) / height * 2;
                const double depth = 3 + 0.3 * std::sin(5 * u) * std::cos(4 * v);
                g.px[i] = static_cast<float>(u * kTanHalfFov * aspect * depth);
                g.py[i] = static_cast<float>(v * kTanHalfFov * depth);
                g.pz[i] = static_cast<float>(-depth);
                g.nx[i] = static_cast<float>(0.6 * std::sin(7 * u + 1));
                g.ny[i] = static_cast<float>(0.6 * std::cos(5 * v));
                g.nz[i] = 1.0f;
                g.material[i] = materials > 1 ? static_cast<uint32_t>((x / 64) % materials) : 0;
            }
    };
    std::thread other(rows, 1, 2);
    rows(0, 2);
    other.join();
    return g;
}

ShadingInputs make_inputs(const LightSetup& s)
{
    ShadingInputs in;
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> spread(-1.5, 1.5);
    double ambient = 0;
    for (int k = 0; k < s.lights; ++k) {
        ClsLight l{};
        const double x = k == 0 ? 2 : spread(rng), y = k == 0 ? 2 : spread(rng);
        store4(l.position, x, y, k == 0 ? 2 : spread(rng) * 0.5, 1);
        const double scale = 1.0 / std::sqrt(static_cast<double>(s.lights));
        store4(l.diffuse, scale, scale, scale, 1);
        const double sp = s.specular ? scale : 0;
        store4(l.specular, sp, sp, sp, 1);
        if (s.attenuation)
            store4(l.attenuation, 1, 0.05, 0.01, s.range);
        else
            store4(l.attenuation, 1, 0, 0, s.range);
        in.lights.push_back(l);
        ambient += 0.1 / s.lights;
    }
    for (int m = 0; m < s.materials; ++m) {
        ClsMaterial cm{};
        const double e = s.emissive ? 0.05 : 0;
        store4(cm.ke, e, e, e, 0);
        store4(cm.ka, 0.2, 0.2, 0.2, 0);
        store4(cm.kd, 0.8 - 0.1 * m, 0.5, 0.3 + 0.1 * m, s.light_alpha ? 1 : 0);
        const double ks = s.specular ? 0.5 : 0;
        store4(cm.ks, ks, ks, ks, 0);
        cm.shininess = 32;
        in.materials.push_back(cm);
    }
    store4(in.frame.ambient_sum, ambient, ambient, ambient, 1);
    store4(in.frame.background, 0.05, 0.05, 0.08, 1);
    store4(in.frame.eye, 0, 0, 0, 0);
    in.frame.light_count = static_cast<uint32_t>(in.lights.size());
    in.frame.material_count = static_cast<uint32_t>(in.materials.size());
    in.precision = s.precision;
    return in;
}

ShadingInputs make_ranged_lights(const GBuffer& g, int count, double range, Precision precision)
{
    LightSetup s;
    s.lights = 1;
    s.precision = precision;
    ShadingInputs in = make_inputs(s);
    in.lights.clear();
    std::vector<size_t> covered;
    for (size_t i = 0; i < g.plane_size(); ++i)
        if (g.covered(i))
            covered.push_back(i);
    CLS_CHECK(!covered.empty());
    std::mt19937 rng(11);
    std::uniform_int_distribution<size_t> pick(0, covered.size() - 1);
    for (int k = 0; k < count; ++k) {
        const size_t i = covered[pick(rng)];
        ClsLight l{};
        // Just in front of the surface (towards the eye), so it lights a disk around it.
        const double f = 1 - 0.1 * range / std::max(1e-6, double(-g.pz[i]));
        store4(l.position, g.px[i] * f, g.py[i] * f, g.pz[i] * f, 1);
        store4(l.diffuse, 0.5, 0.45, 0.4, 1);
        store4(l.specular, 0.3, 0.3, 0.3, 1);
        store4(l.attenuation, 1, 0.5 / range, 1 / (range * range), range);
        in.lights.push_back(l);
    }
    in.frame.light_count = static_cast<uint32_t>(in.lights.size());
    return in;
}

double range_for_overlap(const GBuffer& g, int count, double overlap)
{
    // Surface area seen by the covered pixels: each pixel's footprint at its depth.
    const double pixel_size = 2 * kTanHalfFov / g.height; // per unit depth
    double area = 0;
    for (int y = 0; y < g.height; y += 4)
        for (int x = 0; x < g.width; x += 4) {
            const size_t i = g.index(x, y);
            if (g.covered(i)) {
                const double s = pixel_size * -g.pz[i];
                area += 16 * s * s;
            }
        }
    return std::sqrt(overlap * area / (count * kPi));
}

double mean_lights_per_pixel(const GBuffer& g, const ShadingInputs& in)
{
    size_t pixels = 0, pairs = 0;
    for (size_t i = 0; i < g.plane_size(); i += 101) {
        if (!g.covered(i))
            continue;
        ++pixels;
        for (const ClsLight& l : in.lights) {
            const double dx = l.position[0] - g.px[i], dy = l.position[1] - g.py[i],
                         dz = l.position[2] - g.pz[i];
            pairs += std::sqrt(dx * dx + dy * dy + dz * dz) <= l.attenuation[3];
        }
    }
    return pixels ? static_cast<double>(pairs) / pixels : 0;
}

SampledError sampled_error(const GBuffer& g, const ShadingInputs& in, const Image& kernel,
                           size_t step)
{
    CLS_CHECK(kernel.format == PixelFormat::Float && kernel.stride == g.stride);
    SampledError e;
    double sum2 = 0;
    for (size_t i = 0; i < g.plane_size(); i += step) {
        if (!g.covered(i))
            continue;
        const double p[3] = {g.px[i], g.py[i], g.pz[i]}, n[3] = {g.nx[i], g.ny[i], g.nz[i]};
        double ref[4];
        reference_shade_point(in, p, n, g.material[i], ref);
        const float got[4] = {kernel.r[i], kernel.g[i], kernel.b[i], kernel.a[i]};
        for (int c = 0; c < 4; ++c) {
            const double d = std::fabs(got[c] - ref[c]);
            e.max_abs = std::max(e.max_abs, d);
            sum2 += d * d;
        }
        ++e.samples;
    }
    e.rmse = e.samples ? std::sqrt(sum2 / (4.0 * e.samples)) : 0;
    return e;
}

Mesh make_dense_sphere(size_t triangles)
{
    // rings x segments quads, two triangles each (one at each pole).
    const int rings = static_cast<int>(std::sqrt(triangles / 4.0));
    return make_uv_sphere(rings, 2 * rings);
}

Timing summarise(std::vector<double> samples)
{
    Timing t;
    t.runs = static_cast<int>(samples.size());
    if (samples.empty())
        return t;
    std::sort(samples.begin(), samples.end());
    t.min = samples.front();
    const size_t n = samples.size();
    t.median = n % 2 ? samples[n / 2] : 0.5 * (samples[n / 2 - 1] + samples[n / 2]);
    return t;
}

size_t peak_rss_bytes()
{
    rusage usage{};
    getrusage(RUSAGE_SELF, &usage);
    return static_cast<size_t>(usage.ru_maxrss) * 1024; // kilobytes on Linux
}

std::string capture(const std::string& command, int* status)
{
    std::string out;
    FILE* pipe = popen(command.c_str(), "r");
    if (pipe == nullptr)
        throw input_error("cannot run \"", command, "\"");
    char buffer[4096];
    size_t n;
    while ((n = std::fread(buffer, 1, sizeof buffer, pipe)) > 0)
        out.append(buffer, n);
    const int rc = pclose(pipe);
    if (status)
        *status = rc;
    return out;
}

std::string make_temp_dir(const std::string& prefix)
{
    std::string pattern = (std::filesystem::temp_directory_path() / (prefix + "-XXXXXX")).string();
    if (mkdtemp(pattern.data()) == nullptr)
        throw input_error("cannot create a temporary folder like ", pattern);
    return pattern;
}

Scene vertex_sweep_scene(const std::filesystem::path& mesh, int width, int height)
{
    Scene s;
    s.file = "vertex_sweep";
    s.image.width = width;
    s.image.height = height;
    s.camera = Camera{};
    Light l;
    l.position = {0.6, 0.8, 1.6, 1};
    l.ambient = {0.1, 0.1, 0.1, 1};
    s.lights = {l};
    Material m;
    m.kd = {0.7, 0.45, 0.3, 0};
    m.ks = {0.6, 0.6, 0.6, 0};
    m.shininess = 40;
    s.materials = {m};
    Object o;
    o.mesh = mesh;
    s.objects = {o};
    return s;
}


PathComparison compare_pixel_and_vertex(Renderer& renderer, Scene scene, const std::string& name, int runs,
                                        bool kernel_interpolation)
{
    PathComparison row;
    row.name = name;
    RenderRequest request;
    // The paths take turns run by run, so that a change in the machine's load (it is
    // shared) hits both alike. Run 0 of each is a warm-up: kernel builds and PoCL's first
    // launch of a local size.
    struct Samples {
        std::vector<double> total, shade, vertex_kernel, interpolate;
    };
    struct Path {
        ShadingMode mode;
        Interpolator where;
    };
    std::vector<Path> paths = {{ShadingMode::Pixel, Interpolator::Host}, {ShadingMode::Vertex, Interpolator::Host}};
    if (kernel_interpolation)
        paths.push_back({ShadingMode::Vertex, Interpolator::Kernel});
    std::vector<Samples> samples(paths.size());
    for (int k = 0; k <= runs; ++k)
        for (size_t p = 0; p < paths.size(); ++p) {
            scene.shading.mode = paths[p].mode;
            request.interpolator = paths[p].where;
            RenderReport r;
            renderer.render(scene, request, r);
            row.triangles = r.triangles;
            if (k == 0)
                continue;
            samples[p].total.push_back(r.raster_ms + r.shade_ms);
            samples[p].shade.push_back(r.shade_ms);
            if (r.vertex) {
                samples[p].vertex_kernel.push_back(r.vertex->vertex_kernel_ms);
                samples[p].interpolate.push_back(r.vertex->interpolate_ms);
            }
        }
    row.pixel_ms = summarise(samples[0].total).median;
    row.pixel_min_ms = summarise(samples[0].total).min;
    row.pixel_shade_ms = summarise(samples[0].shade).median;
    row.vertex_ms = summarise(samples[1].total).median;
    row.vertex_min_ms = summarise(samples[1].total).min;
    row.vertex_shade_ms = summarise(samples[1].shade).median;
    row.vertex_kernel_ms = summarise(samples[1].vertex_kernel).median;
    row.interpolate_ms = summarise(samples[1].interpolate).median;
    if (kernel_interpolation) {
        row.vertex_kernel_interp_ms = summarise(samples[2].total).median;
        row.interpolate_kernel_ms = summarise(samples[2].interpolate).median;
    }

    scene.shading.mode = ShadingMode::Compare;
    request.interpolator = Interpolator::Host;
    RenderReport r;
    CompareImages images;
    renderer.render(scene, request, r, &images);
    const ImageDiff& d = r.compare->diff;
    row.pixels = d.pixels;
    row.rmse = d.rmse;
    row.max_abs = d.max_abs;
    row.over1 = d.frac_over_1_255;
    row.over8 = d.frac_over_8_255;
    row.vertices = r.vertex->vertices;
    return row;
}

CopyKernel::CopyKernel(OpenClRuntime& runtime, const GBuffer& g, const Image& out, int chunk_pixels,
                       size_t local_size)
    : runtime_(runtime), g_(g), local_size_(local_size)
{
    std::string options = "-cl-std=CL1.2";
    if (out.format == PixelFormat::Float)
        options += " -DCLS_OUTPUT_FLOAT";
    if (chunk_pixels != kChunk)
        options += " -DCLS_CHUNK=" + std::to_string(chunk_pixels);
    kernel_ = runtime.kernel("copy_gbuffer.cl", "copy_gbuffer", options);
    for (int y = 0; y < g.height; ++y)
        for (int x = 0; x < g.stride; x += chunk_pixels) {
            const size_t base = g.index(x, y);
            bool covered = false;
            for (int k = 0; k < chunk_pixels && !covered; ++k)
                covered = g.covered(base + k);
            if (covered)
                chunks_.push_back(static_cast<uint32_t>(base));
        }
}

double CopyKernel::run(Image& out, double* cpu_ms)
{
    if (chunks_.empty())
        return 0;
    return cl_call("running copy_gbuffer",
                   [&] { return run_copy_gbuffer(runtime_, kernel_, g_, chunks_, out, cpu_ms, local_size_); });
}

} // namespace clshade::bench
