// clshade-bench: run time against error of the shading kernels, the rasterizer and the
// whole render, in one run, with every ratio taken against a copy kernel timed in the
// same run.
//
//   clshade-bench [--out DIR] [--runs N] [--quick]
//
// Each kernel row: median and min of N warm runs of the kernel's device time (profiling
// events), Mpixel/s over the shaded pixels, effective GB/s (G-buffer bytes read plus output
// bytes written by the chunks the kernel runs over), the copy kernel's median over the
// same chunks and bytes (runs interleaved with the shading kernel's), the ratio of the two,
// the host's preparation time, and the error of the float colours against the double
// reference (every k-th covered pixel). Cold starts (empty PoCL cache, new process) and
// peak resident memory run in child processes (this executable with --child). Writes
// DIR/bench.json, DIR/bench.csv, DIR/pareto.png (gnuplot) and prints the table.
#include <cstdio>
#include <cstring>
#include <fstream>
#include <functional>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include <glm/gtc/matrix_transform.hpp>
#include <nlohmann/json.hpp>
#include <sys/resource.h>
#include <time.h>

#include "bench/bench_support.h"
#include "host/common/timing.h"
#include "host/common/errors.h"
#include "host/image/image_encode.h"
#include "host/raster/rasterizer.h"
#include "host/render/renderer.h"
#include "host/reference/reference.h"
#include "host/scene/scene.h"
#include "host/shade/pixel_shader.h"
#include "host/testing/mapping_assets.h"
#include "host/texture/texture.h"

namespace clshade::bench {
namespace {

// One line of the table.
struct Row {
    std::string group, name;
    int width = 0, height = 0;
    size_t pixels = 0; // covered pixels shaded
    int lights = 0;
    std::string precision = "precise", output = "rgba8";
    Timing time;            // the row's measured quantity (kernel device time unless noted)
    double copy_ms = NAN;   // copy kernel median, same run
    double ratio = NAN;     // time.median / copy_ms
    double copy_min_ms = NAN, ratio_min = NAN; // the same from the minimums (less load noise)
    // CPU time (all threads) of the kernel and of the copy, medians, and their ratio: on a
    // CPU device the work done, which a machine loaded by others inflates far less.
    double cpu_ms = NAN, copy_cpu_ms = NAN, cpu_ratio = NAN;
    double mpix_s = NAN, gb_s = NAN;
    double host_ms = NAN;   // host preparation (scan, background, light lists), median
    double shade_ms = NAN;  // whole PixelShader::shade call, wall, median
    double raster_ms = NAN; // rasterizer, wall, median (render rows)
    double max_abs = NAN, rmse = NAN;
    double peak_rss_mb = NAN;
    int light_lists = -1; // kernel rows: whether the shader used tile light lists (1, 0)
    std::string variant, note;
};

nlohmann::json num(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); }

nlohmann::json to_json(const Row& r)
{
    return {{"group", r.group},     {"name", r.name},         {"width", r.width},
            {"height", r.height},   {"pixels", r.pixels},     {"lights", r.lights},
            {"precision", r.precision}, {"output", r.output}, {"median_ms", num(r.time.median)},
            {"min_ms", num(r.time.min)}, {"runs", r.time.runs}, {"copy_ms", num(r.copy_ms)},
            {"ratio_to_copy", num(r.ratio)},
            {"copy_min_ms", num(r.copy_min_ms)}, {"ratio_min_to_copy_min", num(r.ratio_min)},
            {"cpu_ms", num(r.cpu_ms)}, {"copy_cpu_ms", num(r.copy_cpu_ms)}, {"cpu_ratio", num(r.cpu_ratio)}, {"mpixel_s", num(r.mpix_s)}, {"gb_s", num(r.gb_s)},
            {"host_ms", num(r.host_ms)}, {"shade_ms", num(r.shade_ms)},
            {"raster_ms", num(r.raster_ms)}, {"max_abs", num(r.max_abs)}, {"rmse", num(r.rmse)},
            {"peak_rss_mb", num(r.peak_rss_mb)},
            {"light_lists", r.light_lists < 0 ? nlohmann::json() : nlohmann::json(r.light_lists == 1)},
            {"variant", r.variant}, {"note", r.note}};
}

std::string fmt(double v, const char* f = "%.3g")
{
    if (!std::isfinite(v))
        return "-";
    char b[64];
    std::snprintf(b, sizeof b, f, v);
    return b;
}

struct KernelCase {
    KernelCase(std::string group_, std::string name_, const GBuffer* g_, ShadingInputs inputs_)
        : group(std::move(group_)), name(std::move(name_)), g(g_), inputs(std::move(inputs_))
    {
    }
    std::string group, name;
    const GBuffer* g = nullptr;
    ShadingInputs inputs;
    PixelFormat format = PixelFormat::Rgba8;
    int light_lists = -1, local = 8, chunk = 16;
    bool skip_terms = true;
    // true: the shader gets the G-buffer's coverage index, as after rasterize(); false: it
    // builds the index from the material plane (a G-buffer read from a file).
    bool given_index = true;
    size_t error_step = 7; // compare every k-th covered pixel with the reference
    // The error over every covered pixel against the full reference (reference_shade_pixels,
    // which evaluates surface mapping too) instead of every error_step-th.
    bool full_reference = false;
    std::string note;
};

class Bench {
public:
    Bench(int runs, std::string only) : runs_(runs), only_(std::move(only)), shader_(runtime_) {}

    // Whether rows of `group` run (--only GROUP runs one group).
    bool wanted(const std::string& group) const { return only_.empty() || only_ == group; }

    OpenClRuntime& runtime() { return runtime_; }
    std::vector<Row>& rows() { return rows_; }

    // Times one kernel configuration against the copy kernel and adds its row.
    Row& kernel(const KernelCase& c)
    {
        if (!wanted(c.group)) {
            skipped_ = Row{};
            skipped_.time.median = NAN;
            return skipped_;
        }
        ShadeOptions options;
        options.light_lists = c.light_lists;
        options.local_size = static_cast<size_t>(c.local);
        options.chunk_pixels = c.chunk;
        options.skip_terms = c.skip_terms;
        Image out;
        out.format = c.format;
        const CoverageIndex index = index_coverage(*c.g);
        const CoverageIndex* coverage = c.given_index ? &index : nullptr;
        ShadeStats first = shader_.shade(*c.g, c.inputs, out, coverage, options); // builds the variant
        CopyKernel copy(runtime_, *c.g, out, first.chunk_pixels, options.local_size);
        copy.run(out);
        std::vector<double> kernel_ms, copy_ms, host_ms, shade_ms, cpu_ms, copy_cpu_ms;
        for (int i = 0; i < runs_; ++i) {
            ShadeStats s = shader_.shade(*c.g, c.inputs, out, coverage, options);
            kernel_ms.push_back(s.kernel_ms);
            cpu_ms.push_back(s.kernel_cpu_ms);
            host_ms.push_back(s.prepare_ms);
            shade_ms.push_back(s.total_ms);
            double copy_cpu = 0;
            copy_ms.push_back(copy.run(out, &copy_cpu));
            copy_cpu_ms.push_back(copy_cpu);
            first = s;
        }
        Row r;
        r.group = c.group, r.name = c.name, r.note = c.note;
        r.light_lists = first.light_lists ? 1 : 0;
        r.width = c.g->width, r.height = c.g->height;
        r.pixels = first.pixels_covered;
        r.lights = static_cast<int>(c.inputs.lights.size());
        r.precision = c.inputs.precision == Precision::Fast     ? "fast"
                      : c.inputs.precision == Precision::Double ? "double"
                                                                : "precise";
        r.output = c.format == PixelFormat::Float ? "float" : "rgba8";
        r.variant = first.variant;
        r.time = summarise(kernel_ms);
        r.copy_ms = summarise(copy_ms).median;
        r.ratio = r.time.median / r.copy_ms;
        r.copy_min_ms = summarise(copy_ms).min;
        r.ratio_min = r.time.min / r.copy_min_ms;
        r.cpu_ms = summarise(cpu_ms).median;
        r.copy_cpu_ms = summarise(copy_cpu_ms).median;
        r.cpu_ratio = r.cpu_ms / r.copy_cpu_ms;
        r.host_ms = summarise(host_ms).median;
        r.shade_ms = summarise(shade_ms).median;
        const double bytes = static_cast<double>(first.chunks) * first.chunk_pixels *
                             (7 * 4 + (c.format == PixelFormat::Float ? 16 : 4));
        r.mpix_s = r.pixels / (r.time.median * 1e3);
        r.gb_s = bytes / (r.time.median * 1e6);
        if (c.full_reference) {
            Image f;
            f.format = PixelFormat::Float;
            shader_.shade(*c.g, c.inputs, f, nullptr, options);
            const ErrorReport e = compare_to_reference(f, reference_shade_pixels(*c.g, c.inputs), *c.g);
            r.max_abs = e.max_abs, r.rmse = e.rmse;
        } else if (c.error_step > 0) {
            Image f;
            f.format = PixelFormat::Float;
            shader_.shade(*c.g, c.inputs, f, nullptr, options);
            SampledError e = sampled_error(*c.g, c.inputs, f, c.error_step);
            r.max_abs = e.max_abs, r.rmse = e.rmse;
        }
        rows_.push_back(r);
        progress(rows_.back());
        return rows_.back();
    }

    Row& add(Row r)
    {
        rows_.push_back(std::move(r));
        progress(rows_.back());
        return rows_.back();
    }

    // The table, once every row and its note are final.
    void print_table() const
    {
        print_header();
        for (const Row& r : rows_)
            print_row(r);
    }

private:
    // One line on stderr as each row is measured (the table comes at the end).
    static void progress(const Row& r)
    {
        std::fprintf(stderr, "clshade-bench: %s, %s: %s ms\n", r.group.c_str(), r.name.c_str(),
                     fmt(r.time.median, "%.3f").c_str());
    }

    static void print_header()
    {
        std::printf("%-9s %-40s %8s %5s %-7s %-5s %9s %9s %6s %6s %8s %6s %6s %6s %7s %9s %9s  %s\n", "group",
                    "case", "pixels", "light", "prec", "out", "median_ms", "min_ms", "Mpix/s", "GB/s",
                    "copy_ms", "ratio", "r_min", "r_cpu", "host_ms", "max_abs", "rmse", "note");
    }

    // With more than one light, the note says whether the kernel used tile light lists
    // (forced in some rows, in others as the shader decided).
    static void print_row(const Row& r)
    {
        std::string note = r.note;
        if (r.lights > 1 && r.light_lists >= 0)
            note += std::string(note.empty() ? "" : "; ") + (r.light_lists ? "tile light lists" : "no light lists");
        std::printf("%-9s %-40s %8zu %5d %-7s %-5s %9s %9s %6s %6s %8s %6s %6s %6s %7s %9s %9s  %s\n",
                    r.group.c_str(), r.name.c_str(), r.pixels, r.lights, r.precision.c_str(),
                    r.output.c_str(), fmt(r.time.median, "%.3f").c_str(), fmt(r.time.min, "%.3f").c_str(),
                    fmt(r.mpix_s, "%.0f").c_str(), fmt(r.gb_s, "%.1f").c_str(),
                    fmt(r.copy_ms, "%.3f").c_str(), fmt(r.ratio, "%.2f").c_str(), fmt(r.ratio_min, "%.2f").c_str(),
                    fmt(r.cpu_ratio, "%.2f").c_str(),
                    fmt(r.host_ms, "%.2f").c_str(), fmt(r.max_abs, "%.2e").c_str(),
                    fmt(r.rmse, "%.2e").c_str(), note.c_str());
    }

    int runs_;
    std::string only_;
    Row skipped_;
    OpenClRuntime runtime_;
    PixelShader shader_;
    std::vector<Row> rows_;
};

ShadingInputs with_precision(ShadingInputs in, Precision p)
{
    in.precision = p;
    return in;
}

const char* name_of(Precision p)
{
    return p == Precision::Fast ? "fast" : p == Precision::Double ? "double" : "precise";
}

// ---- kernel cases -------------------------------------------------------------------------

void kernel_cases(Bench& b, bool quick)
{
    const GBuffer g1080 = make_surface_gbuffer(1920, 1080, 1.0);
    LightSetup one; // 1 point light with attenuation and specular, one material with Kd.a = 0
    const ShadingInputs in1 = make_inputs(one);

    // The headline rows: 1 point light, every pixel covered.
    for (Precision p : {Precision::Precise, Precision::Fast, Precision::Double})
        b.kernel({"kernel", std::string("1080p 1 light ") + name_of(p), &g1080, with_precision(in1, p)});
    {
        ShadingInputs naive = in1;
        naive.power = PowerFormula::Naive;
        b.kernel({"kernel", "1080p 1 light precise, naive pow", &g1080, naive});
    }
    for (Precision p : {Precision::Precise, Precision::Fast}) {
        KernelCase c{"kernel", std::string("1080p 1 light float out ") + name_of(p), &g1080,
                     with_precision(in1, p)};
        c.format = PixelFormat::Float;
        b.kernel(c);
    }
    {
        const GBuffer g720 = make_surface_gbuffer(1280, 720, 1.0);
        b.kernel({"kernel", "720p 1 light precise", &g720, in1});
    }
    if (!quick) {
        const GBuffer g4k = make_surface_gbuffer(3840, 2160, 1.0);
        for (Precision p : {Precision::Precise, Precision::Fast}) {
            KernelCase c{"kernel", std::string("4K 1 light ") + name_of(p), &g4k, with_precision(in1, p)};
            c.error_step = 29;
            b.kernel(c);
        }
    }

    // Kernel shapes: local size and pixels per work-item (precise, 1 light).
    for (int local : {4, 16, 32, 64}) {
        KernelCase c{"shape", "1080p local size " + std::to_string(local), &g1080, in1};
        c.local = local;
        c.error_step = 0;
        b.kernel(c);
    }
    {
        KernelCase c{"shape", "1080p 32 pixels per work-item", &g1080, in1};
        c.chunk = 32;
        c.error_step = 0;
        b.kernel(c);
    }

    // Skipped terms: each term absent from a scene, shaded by the variant that skips it
    // and by the full kernel (every term, per-pixel materials) on the same scene.
    {
        LightSetup all = one;
        all.emissive = true;
        all.light_alpha = true;
        all.materials = 2;
        all.range = 1e3; // finite: the range test stays in
        const GBuffer g2 = make_surface_gbuffer(1920, 1080, 1.0, 2);
        b.kernel({"skip", "all terms (Ke, Ks, att, range, alpha, 2 mat)", &g2, make_inputs(all)});
        auto skip = [&](const char* name, LightSetup s, const GBuffer& g) {
            KernelCase full{"skip", std::string(name) + ": full kernel", &g, make_inputs(s)};
            full.skip_terms = false;
            full.error_step = 0;
            const Row f = b.kernel(full);
            Row& r = b.kernel({"skip", std::string(name) + ": skipped", &g, make_inputs(s)});
            // CPU time first: on a shared machine the steadier of the two.
            r.note = "x" + fmt(r.cpu_ms / f.cpu_ms, "%.2f") + " of the full kernel on this scene (CPU time; median x" +
                     fmt(r.time.median / f.time.median, "%.2f") + ")";
        };
        LightSetup s = all;
        s.emissive = false;
        skip("Ke = 0", s, g2);
        s = all;
        s.range = INFINITY;
        skip("no range", s, g2);
        s = all;
        s.materials = 1;
        skip("one material", s, g1080);
        s = all;
        s.attenuation = false;
        skip("att = (1,0,0)", s, g2);
        s = all;
        s.light_alpha = false;
        skip("light alpha 0 (Kd.a = 0)", s, g2);
        s = all;
        s.specular = false;
        skip("Ks = 0", s, g2);
        s = {};
        s.attenuation = s.specular = false;
        skip("diffuse only", s, g1080);
        s = {};
        skip("1 light, Ke = 0, alpha unlit (the headline)", s, g1080);
    }

    // Coverage: pixels nothing covers cost nothing.
    double full_total = NAN, full_kernel = NAN;
    for (double cov : {1.0, 0.5, 0.1}) {
        const GBuffer g = cov == 1.0 ? GBuffer() : make_surface_gbuffer(1920, 1080, cov);
        const GBuffer& use = cov == 1.0 ? g1080 : g;
        Row& r = b.kernel({"coverage", "1080p " + fmt(cov * 100, "%.0f") + "% covered", &use, in1});
        if (cov == 1.0) {
            full_total = r.shade_ms, full_kernel = r.time.median;
        }
        r.note = "shade() " + fmt(r.shade_ms, "%.2f") + " ms = " + fmt(100 * r.shade_ms / full_total, "%.0f") +
                 "% of full; kernel " + fmt(100 * r.time.median / full_kernel, "%.0f") + "%";
        if (cov == 0.1) {
            // A G-buffer without the rasterizer's coverage index (read from a file): shade()
            // reads the material plane to build it.
            KernelCase c{"coverage", "1080p 10% covered, no coverage index", &use, in1};
            c.given_index = false;
            c.error_step = 0;
            Row& u = b.kernel(c);
            u.note = "shade() " + fmt(u.shade_ms, "%.2f") + " ms = " + fmt(100 * u.shade_ms / full_total, "%.0f") +
                     "% of full";
        }
    }

    // Many lights.
    double one_light = NAN;
    for (int n : {1, 8, 64}) {
        LightSetup s = one;
        s.lights = n;
        Row& r = b.kernel({"lights", "1080p " + std::to_string(n) + " lights, no range", &g1080, make_inputs(s)});
        if (n == 1)
            one_light = r.time.median;
        r.note = "x" + fmt(r.time.median / one_light, "%.1f") + " of 1 light";
    }
    for (int n : {64, 1024}) {
        const double range = range_for_overlap(g1080, n, 2.0);
        const ShadingInputs in = make_ranged_lights(g1080, n, range, Precision::Precise);
        const double overlap = mean_lights_per_pixel(g1080, in);
        for (int lists : {1, 0}) {
            if (n == 1024 && lists == 0)
                continue; // ~1000x one light: too slow to repeat
            KernelCase c{"lights", "1080p " + std::to_string(n) + " ranged lights, lists " + (lists ? "on" : "off"),
                         &g1080, in};
            c.light_lists = lists;
            c.error_step = n > 64 ? 97 : 13;
            Row& r = b.kernel(c);
            r.note = "x" + fmt(r.time.median / one_light, "%.2f") + " of 1 light; " + fmt(overlap, "%.2f") +
                     " lights/pixel";
        }
    }

    // The cutoff: a run-time-against-error knob (64 lights, no range of their own).
    {
        const double r0 = range_for_overlap(g1080, 64, 2.0);
        ShadingInputs in = make_ranged_lights(g1080, 64, r0, Precision::Precise);
        for (ClsLight& l : in.lights)
            l.attenuation[3] = INFINITY;
        for (double cutoff : {0.0, 1e-4, 1e-3, 1e-2, 3e-2, 1e-1}) {
            in.light_cutoff = cutoff;
            KernelCase c{"cutoff", "1080p 64 lights cutoff " + fmt(cutoff, "%g"), &g1080, in};
            c.error_step = 13;
            // light lists in automatic mode (the default), as a render would have them
            b.kernel(c);
        }
    }
}

// ---- render cases: rasterizer, llvmpipe, re-shading -----------------------------------------

// CPU time (user + system, ms) of this process's threads, and of its waited-for children.
double cpu_ms_self()
{
    timespec t{};
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
    return t.tv_sec * 1e3 + t.tv_nsec * 1e-6;
}

double cpu_ms_children()
{
    rusage u{};
    getrusage(RUSAGE_CHILDREN, &u);
    return (u.ru_utime.tv_sec + u.ru_stime.tv_sec) * 1e3 + (u.ru_utime.tv_usec + u.ru_stime.tv_usec) * 1e-3;
}

// The bunny scene of the render and encode groups (bench/glref/scenes/bunny.json) at
// 1920x1080; false, with a skipped row of `group`, when it cannot be read.
constexpr const char* kBunnyScene = "bench/glref/scenes/bunny.json";
bool bunny_1080p(Bench& b, const char* group, Scene& scene)
{
    try {
        scene = load_scene(std::filesystem::path(CLSHADE_SOURCE_DIR) / kBunnyScene);
    } catch (const InputError& e) {
        Row r;
        r.group = group, r.name = "bunny 1080p", r.note = std::string("skipped: ") + e.what();
        b.add(r);
        return false;
    }
    scene.image.width = 1920, scene.image.height = 1080;
    return true;
}

void render_cases(Bench& b, int runs)
{
    Scene scene;
    if (!bunny_1080p(b, "render", scene))
        return;
    const std::filesystem::path scene_file = std::filesystem::path(CLSHADE_SOURCE_DIR) / kBunnyScene;
    Renderer renderer;
    RenderRequest request;
    RenderReport report;
    renderer.render(scene, request, report); // loads the mesh, builds the kernel
    std::vector<double> raster, shade, total;
    for (int i = 0; i < runs; ++i) {
        RenderReport rep;
        renderer.render(scene, request, rep);
        raster.push_back(rep.raster_ms);
        shade.push_back(rep.shade_ms);
        total.push_back(rep.raster_ms + rep.shade_ms);
        report = rep;
    }
    Row r;
    r.group = "render", r.name = "bunny 1080p raster + shade (clshade)";
    r.width = 1920, r.height = 1080, r.pixels = report.pixels_covered, r.lights = 1;
    r.time = summarise(total);
    r.raster_ms = summarise(raster).median;
    r.shade_ms = summarise(shade).median;
    r.note = "raster " + fmt(r.raster_ms, "%.1f") + " ms + shade " + fmt(r.shade_ms, "%.1f") + " ms, " +
             std::to_string(report.triangles) + " triangles";
    const double clshade_ms = r.time.median;
    // CPU time per frame (all threads), which a machine loaded by others inflates less
    // than wall time: rasterize and shade on kept buffers.
    double clshade_cpu = NAN;
    {
        Geometry geo = renderer.geometry(scene);
        GBuffer gbuffer;
        gbuffer.allocate(1920, 1080, false, size_t(1) << 32);
        const ShadingInputs in = make_shading_inputs(scene, geo.view);
        PixelShader shader(renderer.runtime());
        Image out;
        rasterize(geo.mesh, geo.to_clip, gbuffer);
        shader.shade(gbuffer, in, out);
        std::vector<double> cpu;
        for (int i = 0; i < runs; ++i) {
            const double c0 = cpu_ms_self();
            rasterize(geo.mesh, geo.to_clip, gbuffer);
            shader.shade(gbuffer, in, out);
            cpu.push_back(cpu_ms_self() - c0);
        }
        clshade_cpu = summarise(cpu).median;
        r.cpu_ms = clshade_cpu;
        r.note += "; CPU " + fmt(clshade_cpu, "%.1f") + " ms per frame";
    }
    b.add(r);

#ifdef CLSHADE_GLREF_BINARY
    {
        // glref writes a PNG; give it a real temporary file. Its CPU time per frame is the
        // difference between a run of runs + 1 frames and a run of 1, over runs.
        const std::string dir = make_temp_dir("clshade-bench-glref");
        auto glref = [&](int frames, double* cpu) {
            const double c0 = cpu_ms_children();
            std::string text = capture(std::string(CLSHADE_GLREF_BINARY) + " " + scene_file.string() + " -o " +
                                       dir + "/gl.png --size 1920x1080 --repeat " + std::to_string(frames) +
                                       " 2>/dev/null");
            *cpu = cpu_ms_children() - c0;
            return text;
        };
        double cpu_one = 0, cpu_many = 0;
        glref(1, &cpu_one);
        std::string line = glref(runs + 1, &cpu_many);
        const double gl_cpu = (cpu_many - cpu_one) / runs;
        std::filesystem::remove_all(dir);
        Row g;
        g.group = "render", g.name = "bunny 1080p llvmpipe GLSL per pixel";
        g.width = 1920, g.height = 1080, g.lights = 1;
        try {
            nlohmann::json j = nlohmann::json::parse(line.substr(line.find('{')));
            g.time.median = j["median_ms"], g.time.min = j["min_ms"], g.time.runs = j["runs"];
            g.cpu_ms = gl_cpu;
            g.note = "clshade is x" + fmt(g.time.median / clshade_ms, "%.2f") + " faster in wall time (target >= 2); CPU " +
                     fmt(gl_cpu, "%.1f") + " ms per frame, x" + fmt(gl_cpu / clshade_cpu, "%.2f") + " clshade's";
        } catch (const std::exception&) {
            g.note = "clshade-glref gave no timing";
        }
        b.add(g);
    }
#endif

    // Re-shading: new lights and materials over the kept G-buffer cost the kernel alone.
    {
        GBuffer gbuffer;
        gbuffer.allocate(1920, 1080, false, size_t(1) << 32);
        Geometry geo = renderer.geometry(scene);
        rasterize(geo.mesh, geo.to_clip, gbuffer);
        Scene relit = scene;
        relit.lights.resize(8, scene.lights[0]);
        for (size_t k = 0; k < relit.lights.size(); ++k)
            relit.lights[k].position = glm::dvec4(std::cos(k * 0.8), std::sin(k * 0.8), 1.0, 1);
        relit.materials[0].kd = glm::dvec4(0.3, 0.6, 0.8, 0);
        ShadingInputs in = make_shading_inputs(relit, geo.view);
        PixelShader shader(renderer.runtime());
        Image out;
        shader.shade(gbuffer, in, out);
        std::vector<double> wall, kernel;
        for (int i = 0; i < runs; ++i) {
            ShadeStats s = shader.shade(gbuffer, in, out);
            wall.push_back(s.total_ms);
            kernel.push_back(s.kernel_ms);
        }
        Row s;
        s.group = "reshade", s.name = "bunny 1080p new 8 lights + material";
        s.width = 1920, s.height = 1080, s.pixels = report.pixels_covered, s.lights = 8;
        s.time = summarise(wall);
        s.shade_ms = s.time.median;
        s.note = "no raster: kernel " + fmt(summarise(kernel).median, "%.2f") + " ms of " +
                 fmt(s.time.median, "%.2f") + " ms (full render " + fmt(clshade_ms, "%.1f") + " ms)";
        b.add(s);
    }

    // A generated million-triangle mesh at 1080p.
    {
        Mesh sphere = make_dense_sphere(1000000);
        RasterMesh mesh;
        const glm::dmat4 view = glm::lookAt(glm::dvec3(0, 0, 2.6), glm::dvec3(0), glm::dvec3(0, 1, 0));
        for (size_t i = 0; i < sphere.positions.size(); ++i) {
            mesh.positions.emplace_back(glm::dvec3(view * glm::dvec4(glm::dvec3(sphere.positions[i]), 1)));
            mesh.normals.emplace_back(glm::dmat3(view) * glm::dvec3(sphere.normals[i]));
            mesh.uvs.push_back(sphere.uvs[i]);
        }
        mesh.indices = sphere.indices;
        mesh.triangle_material.assign(mesh.triangle_count(), 0);
        mesh.triangle_cull_back.assign(mesh.triangle_count(), 0);
        const glm::dmat4 projection = glm::perspective(glm::radians(45.0), 1920.0 / 1080.0, 0.1, 100.0);
        GBuffer gbuffer;
        gbuffer.allocate(1920, 1080, false, size_t(1) << 32);
        rasterize(mesh, projection, gbuffer);
        std::vector<double> times;
        RasterStats stats;
        for (int i = 0; i < runs; ++i) {
            const auto t = Clock::now();
            stats = rasterize(mesh, projection, gbuffer);
            times.push_back(ms_since(t));
        }
        Row m;
        m.group = "render", m.name = "sphere 1M triangles 1080p raster";
        m.width = 1920, m.height = 1080, m.pixels = stats.pixels_covered;
        m.time = summarise(times);
        m.raster_ms = m.time.median;
        m.note = std::to_string(mesh.triangle_count()) + " triangles";
        b.add(m);
    }
}

// The encoders on the bunny's 1080p frame, in this process (warm: the frame rendered
// first): PNG from the RGBA8 image and EXR from the float one, each compression, median
// wall time and CPU time (all threads) of the encoding alone, and the file's size.
void encode_cases(Bench& b, int runs)
{
    Scene scene;
    if (!bunny_1080p(b, "encode", scene))
        return;
    Renderer renderer;
    RenderRequest request;
    RenderReport report;
    const Image rgba8 = renderer.render(scene, request, report);
    request.format = PixelFormat::Float;
    const Image rgba_float = renderer.render(scene, request, report);
    for (const bool exr : {false, true})
        for (const Compression c : {Compression::Fast, Compression::Small}) {
            std::vector<double> wall, cpu;
            size_t bytes = 0;
            for (int i = 0; i <= runs; ++i) {
                const double cpu_before = cpu_ms_self();
                const auto start = std::chrono::steady_clock::now();
                const EncodedFile file = exr ? encode_exr(rgba_float, c) : encode_png(rgba8, c);
                const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
                if (i == 0)
                    continue; // the first run touches the encoder's buffers
                wall.push_back(ms);
                cpu.push_back(cpu_ms_self() - cpu_before);
                bytes = file.size;
            }
            Row r;
            r.group = "encode";
            r.name = std::string(exr ? "1080p float RGBA -> EXR " : "1080p RGBA8 -> PNG ") + compression_name(c);
            r.width = 1920, r.height = 1080, r.lights = 1;
            r.output = exr ? "float" : "rgba8";
            r.time = summarise(wall);
            r.cpu_ms = summarise(cpu).median;
            r.note = std::to_string(bytes) + " bytes, CPU " + fmt(r.cpu_ms, "%.1f") + " ms";
            b.add(r);
        }
}

// ---- per-pixel against per-vertex: the tessellation sweep --------------------------------

// The UV sphere of vertex_sweep_scene at rising tessellation, 1024x1024: per level a row for
// each path (warm raster + shading); the per-vertex row's error is its difference from the
// per-pixel image (whose own error against the double reference is about 3e-7), what
// Gouraud shading loses. clshade-bench-vertex has the full sweep and real meshes.
void vertex_cases(Bench& b, int runs, bool quick)
{
    const std::string dir = make_temp_dir("clshade-bench-vertex");
    Renderer renderer;
    for (int rings = 8; rings <= (quick ? 32 : 128); rings *= 4) {
        const std::string name = "sphere " + std::to_string(rings) + "x" + std::to_string(2 * rings);
        const auto mesh = write_obj(make_uv_sphere(rings, 2 * rings), std::filesystem::path(dir) / (name + ".obj"));
        const PathComparison c =
            compare_pixel_and_vertex(renderer, vertex_sweep_scene(mesh, 1024, 1024), name, runs, false);
        for (int vertex = 0; vertex < 2; ++vertex) {
            Row r;
            r.group = "vertex";
            r.name = name + (vertex ? " per-vertex" : " per-pixel");
            r.width = r.height = 1024;
            r.pixels = c.pixels;
            r.lights = 1;
            r.time.median = vertex ? c.vertex_ms : c.pixel_ms;
            r.time.min = vertex ? c.vertex_min_ms : c.pixel_min_ms;
            r.time.runs = runs;
            r.shade_ms = vertex ? c.vertex_shade_ms : c.pixel_shade_ms;
            r.mpix_s = r.pixels / (r.time.median * 1e3);
            if (vertex) {
                r.max_abs = c.max_abs, r.rmse = c.rmse;
                r.note = std::to_string(c.triangles) + " triangles; x" + fmt(c.vertex_ms / c.pixel_ms, "%.2f") +
                         " the per-pixel time; " + fmt(100 * c.over1, "%.1f") + "% of pixels off by > 1/255";
            } else {
                r.note = "raster + shade; error: the per-vertex row against this image";
            }
            b.add(r);
        }
    }
    std::filesystem::remove_all(dir);
}

// ---- textures: the same textured mesh with and without its texture -------------------------

void texture_cases(Bench& b, int runs)
{
    const std::filesystem::path meshes = std::filesystem::path(CLSHADE_SOURCE_DIR) / "meshes";
    if (!std::filesystem::exists(meshes / "spot.obj") || !std::filesystem::exists(meshes / "spot_texture.png")) {
        Row t;
        t.group = "textures", t.name = "spot 1080p textures on/off", t.note = "skipped: no meshes/spot.obj";
        b.add(t);
        return;
    }
    double untextured = NAN;
    for (bool textured : {false, true}) {
        nlohmann::json material = {{"name", "spot"}};
        if (textured)
            material["base_map"] = (meshes / "spot_texture.png").string();
        nlohmann::json doc = {{"image", {{"width", 1920}, {"height", 1080}}},
                              {"materials", {material}},
                              {"objects", {{{"mesh", (meshes / "spot.obj").string()}, {"material", "spot"}}}}};
        const Scene scene = parse_scene(doc, "bench:spot.json", meshes);
        Renderer renderer;
        RenderRequest request;
        RenderReport report;
        renderer.render(scene, request, report); // loads, builds
        std::vector<double> kernel, shade;
        for (int i = 0; i < runs; ++i) {
            renderer.render(scene, request, report);
            kernel.push_back(report.kernel_ms);
            shade.push_back(report.shade_ms);
        }
        Row r;
        r.group = "textures";
        r.name = std::string("spot 1080p texture ") + (textured ? "on" : "off");
        r.width = 1920, r.height = 1080, r.pixels = report.pixels_covered, r.lights = 1;
        r.time = summarise(kernel);
        r.shade_ms = summarise(shade).median;
        r.variant = report.variant;
        if (!textured)
            untextured = r.time.median;
        else
            r.note = "x" + fmt(r.time.median / untextured, "%.2f") + " the untextured kernel";
        b.add(r);
    }
}

// ---- mapping: the surface-mapping techniques on one brick wall ----------------------------

// A brick-mapped grid (host/testing/mapping_assets.h, 6 x 6 units, 6 x 6 brick tiles) seen at
// a grazing angle so that parallax matters, filling most of the 1080p frame (the scene of
// README's mapping picture, tools/make_mapping_assets.cpp), one point light; the
// material's maps are generated and bound in memory (no files but the grid's OBJ).
// `fields`: the technique's material fields.
Scene mapping_scene(const std::filesystem::path& grid, const nlohmann::json& fields)
{
    nlohmann::json material = {{"name", "wall"},         {"Ke", {0, 0, 0, 1}},       {"Ka", {1, 1, 1, 0}},
                               {"Kd", {0.8, 0.8, 0.8, 0}}, {"Ks", {0.4, 0.4, 0.4, 0}}, {"shininess", 24},
                               {"base_map", "bricks_colour.png"}};
    material.update(fields);
    const nlohmann::json doc = {
        {"image", {{"width", 1920}, {"height", 1080}, {"background", {0, 0, 0, 1}}}},
        {"camera", {{"eye", {0, -2.4, 0.8}}, {"target", {0, -0.6, 0}}, {"up", {0, 0, 1}}, {"fovy_deg", 50}}},
        {"lights", {{{"position", {1.0, -1.6, 1.0, 1}}, {"space", "world"}, {"ambient", {0.15, 0.15, 0.15, 0}},
                     {"diffuse", {1, 0.95, 0.9, 0}}, {"specular", {0.7, 0.7, 0.7, 0}}, {"attenuation", {1, 0, 0}}}}},
        {"materials", {material}},
        {"objects", {{{"mesh", grid.string()}, {"material", "wall"}, {"transform", {{"scale", {3, 3, 1}}}}}}}};
    return parse_scene(doc, "bench:mapping.json", grid.parent_path());
}

void mapping_cases(Bench& b)
{
    const std::filesystem::path dir = make_temp_dir("clshade-bench-mapping");
    const std::filesystem::path grid = dir / "grid.obj";
    std::ofstream(grid) << grid_obj_text(32, 6, false);
    const FloatImage height = brick_height_image(256);
    const std::vector<std::pair<std::filesystem::path, TextureImage>> images = {
        {dir / "bricks_colour.png", to_texture(brick_colour_image(256), true)},
        {dir / "bricks_normal.png", to_texture(normal_map_from_height(height, 0.02), true)},
        {dir / "bricks_height.png", to_texture(height, true)}};
    const nlohmann::json normal = {{"normal_map", "bricks_normal.png"}, {"mapping", "normal"}};
    const nlohmann::json heights = {{"height_map", "bricks_height.png"}, {"height_scale", 0.05}};
    auto with = [&](nlohmann::json j, const char* mapping) {
        j["mapping"] = mapping;
        return j;
    };
    nlohmann::json bump = with(heights, "bump"), occlusion = with(heights, "occlusion"),
                   relief = with(heights, "relief");
    bump["bump_multiplier"] = 0.02;
    occlusion["layers"] = 32;
    relief["layers"] = 32, relief["refinement"] = 5;
    const std::vector<std::pair<std::string, nlohmann::json>> techniques = {
        {"textured (base map only)", nlohmann::json::object()},
        {"normal", normal},
        {"bump", bump},
        {"parallax", with(heights, "parallax")},
        {"occlusion 32 layers", occlusion},
        {"relief 32 layers, 5 refinements", relief}};
    Renderer renderer;
    double textured_ms = NAN, textured_cpu = NAN;
    for (const auto& [name, fields] : techniques) {
        const Scene scene = mapping_scene(grid, fields);
        const Geometry geo = renderer.geometry(scene);
        GBuffer g;
        g.allocate(1920, 1080, false, size_t(1) << 32, !geo.mesh.tangents.empty());
        rasterize(geo.mesh, geo.to_clip, g);
        ShadingInputs in = make_shading_inputs(scene, geo.view);
        in.textures = bind_scene_textures(scene, images);
        KernelCase c("mapping", "bricks " + name, &g, in);
        c.full_reference = true;
        Row& r = b.kernel(c);
        r.note = "CPU " + fmt(r.cpu_ms, "%.0f") + " ms";
        if (std::isnan(textured_ms)) // the first row is the yardstick
            textured_ms = r.time.median, textured_cpu = r.cpu_ms;
        else
            r.note += "; x" + fmt(r.time.median / textured_ms, "%.2f") + " the textured kernel, CPU x" +
                      fmt(r.cpu_ms / textured_cpu, "%.2f");
    }
    std::filesystem::remove_all(dir);
}

// ---- child processes: cold starts and peak memory -----------------------------------------

// The bunny of the shared meshes (beside the repository, as bench/glref/scenes names it).
std::filesystem::path bunny_mesh()
{
    return std::filesystem::path(CLSHADE_SOURCE_DIR) / "../shared/meshes/stanford-bunny.obj";
}

// In a child: one 1080p precise frame, timing the runtime, the first shade (kernel build
// and first launch) and a second one.
int child_cold()
{
    const auto t0 = Clock::now();
    OpenClRuntime runtime;
    const double open_ms = ms_since(t0);
    const GBuffer g = make_surface_gbuffer(1920, 1080, 1.0);
    const ShadingInputs in = make_inputs(LightSetup{});
    PixelShader shader(runtime);
    Image out;
    const auto t1 = Clock::now();
    ShadeStats first = shader.shade(g, in, out);
    const double first_ms = ms_since(t1);
    ShadeStats second = shader.shade(g, in, out);
    nlohmann::json j = {{"open_ms", open_ms}, {"first_shade_ms", first_ms}, {"first_kernel_ms", first.kernel_ms},
                        {"build_ms", runtime.build_ms()}, {"second_shade_ms", second.total_ms},
                        {"second_kernel_ms", second.kernel_ms}};
    std::printf("%s\n", j.dump().c_str());
    return 0;
}

// In a child: rasterize and shade one frame of `mesh` ("bunny", "sphere1m" or "none") at
// width x height and report the peak resident memory and what the frame holds.
int child_memory(const std::string& which, int width, int height)
{
    OpenClRuntime runtime;
    PixelShader shader(runtime);
    const size_t after_runtime = peak_rss_bytes();
    RasterMesh mesh;
    glm::dmat4 projection = glm::perspective(glm::radians(45.0), double(width) / height, 0.05, 100.0);
    size_t mesh_bytes = 0;
    if (which != "none") {
        Mesh m;
        glm::dmat4 view;
        if (which == "bunny") {
            m = load_mesh(bunny_mesh());
            view = glm::lookAt(glm::dvec3(-0.0168, 0.1102, 0.25), glm::dvec3(-0.0168, 0.1102, -0.0015),
                               glm::dvec3(0, 1, 0));
        } else {
            m = make_dense_sphere(1000000);
            view = glm::lookAt(glm::dvec3(0, 0, 2.6), glm::dvec3(0), glm::dvec3(0, 1, 0));
        }
        for (size_t i = 0; i < m.positions.size(); ++i) {
            mesh.positions.emplace_back(glm::dvec3(view * glm::dvec4(glm::dvec3(m.positions[i]), 1)));
            mesh.normals.emplace_back(glm::dmat3(view) * glm::dvec3(m.normals[i]));
            mesh.uvs.push_back(m.uvs[i]);
        }
        mesh.indices = m.indices;
        mesh.triangle_material.assign(mesh.triangle_count(), 0);
        mesh.triangle_cull_back.assign(mesh.triangle_count(), 0);
        mesh_bytes = mesh.positions.size() * 32 + mesh.indices.size() * 4 + mesh.triangle_count() * 5;
    }
    const size_t after_mesh = peak_rss_bytes();
    GBuffer g;
    g.allocate(width, height, false, size_t(1) << 34);
    const size_t after_gbuffer = peak_rss_bytes();
    if (mesh.triangle_count() > 0)
        rasterize(mesh, projection, g);
    const size_t after_raster = peak_rss_bytes();
    const ShadingInputs in = make_inputs(LightSetup{});
    Image out;
    shader.shade(g, in, out);
    shader.shade(g, in, out);
    nlohmann::json j = {{"peak_rss", peak_rss_bytes()},     {"after_runtime", after_runtime},
                        {"after_mesh", after_mesh},          {"after_raster", after_raster},
                        {"after_gbuffer", after_gbuffer},
                        {"gbuffer_bytes", GBuffer::bytes_for(width, height, false)},
                        {"image_bytes", out.rgba8.size() * 4}, {"mesh_bytes", mesh_bytes},
                        {"pixels", static_cast<size_t>(width) * height}};
    std::printf("%s\n", j.dump().c_str());
    return 0;
}

// In a child: rasterize the bunny at 1080p `runs` times (for profiling the rasterizer).
int child_raster(int runs)
{
    Renderer renderer;
    Scene scene = load_scene(std::filesystem::path(CLSHADE_SOURCE_DIR) / "bench/glref/scenes/bunny.json");
    scene.image.width = 1920, scene.image.height = 1080;
    Geometry geo = renderer.geometry(scene);
    GBuffer g;
    g.allocate(1920, 1080, false, size_t(1) << 32);
    std::vector<double> times;
    for (int i = 0; i < runs; ++i) {
        const auto t = Clock::now();
        rasterize(geo.mesh, geo.to_clip, g);
        times.push_back(ms_since(t));
    }
    const Timing t = summarise(times);
    std::printf("{\"median_ms\": %.3f, \"min_ms\": %.3f}\n", t.median, t.min);
    // Then shade the G-buffer `runs` times: the host's parts against the kernel.
    ShadingInputs in = make_shading_inputs(scene, geo.view);
    PixelShader shader(renderer.runtime());
    Image out;
    shader.shade(g, in, out);
    std::vector<double> scan, prepare, kernel, total;
    for (int i = 0; i < runs; ++i) {
        ShadeStats st = shader.shade(g, in, out);
        scan.push_back(st.scan_ms), prepare.push_back(st.prepare_ms);
        kernel.push_back(st.kernel_ms), total.push_back(st.total_ms);
    }
    std::printf("{\"scan_ms\": %.3f, \"prepare_ms\": %.3f, \"kernel_ms\": %.3f, \"shade_ms\": %.3f}\n",
                summarise(scan).median, summarise(prepare).median, summarise(kernel).median,
                summarise(total).median);
    return 0;
}

nlohmann::json run_child(const std::string& self, const std::string& args, const std::string& env = "")
{
    int status = 0;
    std::string out = capture(env + " " + self + " --child " + args + " 2>&1", &status);
    const size_t brace = out.rfind("\n{") == std::string::npos ? out.find('{') : out.rfind("\n{") + 1;
    if (status != 0 || brace == std::string::npos)
        throw InputError("clshade-bench --child " + args + " failed: " + out);
    return nlohmann::json::parse(out.substr(brace));
}

void process_cases(Bench& b, const std::string& self)
{
    // Cold: a new process with empty caches (PoCL's kernel cache and clshade's program
    // cache), then new processes with PoCL's cache filled, without and with clshade's; the
    // in-process warm time is the kernel rows'.
    const std::string cache = make_temp_dir("clshade-bench-pocl");
    const std::string programs = make_temp_dir("clshade-bench-programs");
    const std::string pocl_env = "POCL_CACHE_DIR=" + cache;
    const std::pair<const char*, std::string> cold_cases[] = {
        {"cold (new process, empty caches)", pocl_env + " CLSHADE_CACHE_DIR=" + programs},
        {"new process, PoCL cache filled, no program cache", pocl_env + " CLSHADE_CACHE_DIR=off"},
        {"new process, both caches filled", pocl_env + " CLSHADE_CACHE_DIR=" + programs}};
    for (const auto& [which, env] : cold_cases) {
        nlohmann::json j = run_child(self, "cold", env);
        Row r;
        r.group = "cold", r.name = which, r.width = 1920, r.height = 1080, r.lights = 1;
        r.time.median = r.time.min = j["first_shade_ms"].get<double>();
        r.time.runs = 1;
        r.note = "OpenCL open " + fmt(j["open_ms"].get<double>(), "%.0f") + " ms, build " +
                 fmt(j["build_ms"].get<double>(), "%.0f") + " ms, first kernel " +
                 fmt(j["first_kernel_ms"].get<double>(), "%.1f") + " ms; then warm shade " +
                 fmt(j["second_shade_ms"].get<double>(), "%.1f") + " ms";
        b.add(r);
    }
    std::filesystem::remove_all(cache);
    std::filesystem::remove_all(programs);

    // Memory: one child per case, so each peak is its own.
    struct MemCase {
        const char* mesh;
        int w, h;
    };
    std::vector<std::pair<MemCase, nlohmann::json>> results;
    const bool bunny = std::filesystem::exists(bunny_mesh());
    std::vector<MemCase> cases = {{"none", 1920, 1080}, {"none", 3840, 2160}};
    if (bunny) {
        cases.push_back({"bunny", 1280, 720});
        cases.push_back({"bunny", 1920, 1080});
        cases.push_back({"bunny", 3840, 2160});
    }
    cases.push_back({"sphere1m", 1920, 1080});
    cases.push_back({"none", 16, 16});
    for (const MemCase& c : cases) {
        nlohmann::json j = run_child(self, std::string("memory ") + c.mesh + " " + std::to_string(c.w) + " " +
                                               std::to_string(c.h));
        results.emplace_back(c, j);
    }
    const double fixed = results.back().second["peak_rss"].get<double>();
    // Bytes per pixel from the synthetic frames at 1080p and 4K (the slope), and the fixed
    // overhead as the peak of a 16x16 frame.
    const double p1 = results[0].second["pixels"], p4 = results[1].second["pixels"];
    const double m1 = results[0].second["peak_rss"], m4 = results[1].second["peak_rss"];
    const double per_pixel = (m4 - m1) / (p4 - p1);
    for (auto& [c, j] : results) {
        Row r;
        r.group = "memory";
        r.name = std::string(c.mesh) + " " + std::to_string(c.w) + "x" + std::to_string(c.h);
        r.width = c.w, r.height = c.h;
        r.peak_rss_mb = j["peak_rss"].get<double>() / (1 << 20);
        const double px = j["pixels"];
        r.note = "peak " + fmt(r.peak_rss_mb, "%.0f") + " MiB = fixed " + fmt(fixed / (1 << 20), "%.0f") +
                 " MiB + " + fmt((j["peak_rss"].get<double>() - fixed) / px, "%.1f") +
                 " B/pixel (G-buffer " + fmt(j["gbuffer_bytes"].get<double>() / px, "%.0f") + " + image " +
                 fmt(j["image_bytes"].get<double>() / px, "%.0f") + " B/pixel)";
        if (j["mesh_bytes"].get<double>() > 0)
            r.note += "; mesh arrays " + fmt(j["mesh_bytes"].get<double>() / (1 << 20), "%.0f") +
                      " MiB, rasterizer's own peak " +
                      fmt((j["after_raster"].get<double>() - j["after_gbuffer"].get<double>()) / (1 << 20), "%.0f") +
                      " MiB";
        b.add(r);
    }
    Row s;
    s.group = "memory", s.name = "slope 1080p -> 4K (synthetic)";
    s.note = fmt(per_pixel, "%.1f") + " B/pixel; 4K/1080p peak ratio " + fmt(m4 / m1, "%.2f") +
             ", above the fixed overhead " + fmt((m4 - fixed) / (m1 - fixed), "%.2f");
    b.add(s);
}

// ---- output ---------------------------------------------------------------------------------

std::string machine_description()
{
    std::ifstream cpu("/proc/cpuinfo");
    std::string line, model;
    int cores = 0;
    while (std::getline(cpu, line)) {
        if (line.rfind("model name", 0) == 0) {
            ++cores;
            model = line.substr(line.find(':') + 2);
        }
    }
    return model + ", " + std::to_string(cores) + " logical CPUs";
}

void write_outputs(const std::vector<Row>& rows, const std::string& dir, const std::string& device,
                   const std::string& command)
{
    std::filesystem::create_directories(dir);
    nlohmann::json j;
    j["machine"] = machine_description();
    j["device"] = device;
    j["command"] = command;
    for (const Row& r : rows)
        j["rows"].push_back(to_json(r));
    std::ofstream(dir + "/bench.json") << j.dump(2) << "\n";

    std::ofstream csv(dir + "/bench.csv");
    bool header = true;
    for (const Row& r : rows) {
        nlohmann::json o = to_json(r);
        if (header) {
            bool first = true;
            for (auto& [k, v] : o.items())
                csv << (first ? "" : ",") << k, first = false;
            csv << "\n";
            header = false;
        }
        bool first = true;
        for (auto& [k, v] : o.items()) {
            csv << (first ? "" : ",");
            first = false;
            if (v.is_string())
                csv << '"' << v.get<std::string>() << '"'; // no quotes inside our strings
            else if (!v.is_null())
                csv << v.dump();
        }
        csv << "\n";
    }

    // The run-time-against-error plot, two families of variants at 1080p, each with its
    // Pareto front (no other variant of the family is both faster and more accurate): the
    // one-light frame (precision modes, power formula, output format) and the 64-light
    // frame (the cutoff knob, light lists).
    struct Family {
        const char* file;
        const char* title;
        std::function<bool(const Row&)> member;
    };
    const Family families[] = {
        {"one_light", "1 light, every pixel",
         [](const Row& r) { return r.group == "kernel" && r.width == 1920; }},
        {"many_lights", "64 lights: the cutoff knob", [](const Row& r) { return r.group == "cutoff"; }},
    };
    size_t plotted = 0;
    for (const Family& f : families) {
        std::vector<const Row*> points;
        for (const Row& r : rows)
            if (f.member(r) && std::isfinite(r.rmse) && r.rmse > 0 && std::isfinite(r.time.median))
                points.push_back(&r);
        std::sort(points.begin(), points.end(), [](auto a, auto b) { return a->time.median < b->time.median; });
        plotted += points.size();
        std::ofstream all(dir + "/" + f.file + "_points.dat"), front(dir + "/" + f.file + "_front.dat");
        double best = INFINITY;
        for (const Row* r : points) {
            all << r->time.median << " " << r->rmse << " \"" << r->name << "\"\n";
            if (r->rmse < best) {
                best = r->rmse;
                front << r->time.median << " " << r->rmse << " \"" << r->name << "\"\n";
            }
        }
    }
    std::ofstream gp(dir + "/pareto.gp");
    gp << "set terminal png size 1200,800\n"
          "set output '" << dir << "/pareto.png'\n"
          "set title 'clshade shading kernels at 1920x1080: run time against error (" << device << ")'\n"
          "set xlabel 'kernel time, median of warm runs (ms, log)'\n"
          "set ylabel 'RMSE against the double reference (log)'\n"
          "set logscale xy\nset grid\nset bmargin 7\nset key outside below center horizontal box\n"
          "plot '" << dir << "/one_light_points.dat' using 1:2 with points pt 7 ps 1.3 lc 1 title '1 light: variants', \\\n"
          "     '" << dir << "/one_light_front.dat' using 1:2 with linespoints lw 2 pt 6 ps 2.2 lc 1 title '1 light: Pareto front', \\\n"
          "     '" << dir << "/one_light_front.dat' using 1:2:3 with labels offset 1,-1 left font ',8' notitle, \\\n"
          "     '" << dir << "/many_lights_points.dat' using 1:2 with points pt 5 ps 1.3 lc 2 title '64 lights, cutoff 0 to 0.1', \\\n"
          "     '" << dir << "/many_lights_front.dat' using 1:2 with linespoints lw 2 pt 4 ps 2.2 lc 2 title '64 lights: Pareto front of the cutoffs', \\\n"
          "     '" << dir << "/many_lights_front.dat' using 1:2:3 with labels offset 1,1 left font ',8' notitle\n";
    gp.close();
    if (plotted == 0) {
        std::printf("note: no kernel rows with an error in this run: no pareto.png\n");
        return;
    }
    int status = 0;
    capture("gnuplot " + dir + "/pareto.gp 2>&1", &status);
    if (status != 0)
        std::printf("note: gnuplot failed or is missing (apt-get install gnuplot-nox): no pareto.png\n");
}

int run(int argc, char** argv)
{
    std::string out = "bench/results";
    int runs = 9;
    bool quick = false;
    std::string only;
    std::string command = "clshade-bench";
    for (int i = 1; i < argc; ++i) {
        const std::string a = argv[i];
        command += " " + a;
        if (a == "--out" && i + 1 < argc)
            out = argv[++i], command += std::string(" ") + out;
        else if (a == "--runs" && i + 1 < argc)
            runs = std::max(1, std::atoi(argv[++i])), command += std::string(" ") + argv[i];
        else if (a == "--quick")
            quick = true;
        else if (a == "--only" && i + 1 < argc)
            only = argv[++i], command += std::string(" ") + only;
        else if (a == "--child" && i + 1 < argc) {
            const std::string what = argv[++i];
            if (what == "cold")
                return child_cold();
            if (what == "raster" && i + 1 < argc)
                return child_raster(std::atoi(argv[i + 1]));
            if (what == "memory" && i + 3 < argc)
                return child_memory(argv[i + 1], std::atoi(argv[i + 2]), std::atoi(argv[i + 3]));
            throw InputError("--child: unknown case " + what);
        } else {
            std::fprintf(stderr, "usage: clshade-bench [--out DIR] [--runs N] [--quick] [--only GROUP]\n");
            return 1;
        }
    }
    if (quick)
        runs = std::min(runs, 3);
    Bench b(runs, only);
    std::printf("clshade-bench: %s; OpenCL device %s; %d warm runs per row\n", machine_description().c_str(),
                b.runtime().device().name.c_str(), runs);
    kernel_cases(b, quick);
    if (b.wanted("render"))
        render_cases(b, runs);
    if (b.wanted("encode"))
        encode_cases(b, runs);
    if (b.wanted("textures"))
        texture_cases(b, runs);
    if (b.wanted("vertex"))
        vertex_cases(b, runs, quick);
    if (b.wanted("mapping"))
        mapping_cases(b);
    const std::string self = std::filesystem::canonical("/proc/self/exe").string();
    if (b.wanted("cold") || b.wanted("memory"))
        process_cases(b, self);
    b.print_table();
    write_outputs(b.rows(), out, b.runtime().device().name, command);
    std::printf("wrote %s/bench.json, bench.csv, pareto.png\n", out.c_str());
    return 0;
}

} // namespace
} // namespace clshade::bench

int main(int argc, char** argv)
{
    try {
        return clshade::bench::run(argc, argv);
    } catch (const std::exception& e) {
        std::fprintf(stderr, "clshade-bench: error: %s\n", e.what());
        return 2;
    }
}
