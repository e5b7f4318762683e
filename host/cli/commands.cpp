#include "host/cli/commands.h"

#include <charconv>
#include <chrono>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <cstdio>
#include <fstream>
#include <future>
#include <iostream>
#include <map>

#include <nlohmann/json.hpp>

#include "host/batch/batch.h"
#include "host/batch/batch_shard.h"
#include "host/batch/batch_status.h"
#include "host/cli/feedback.h"
#include "host/cli/version.h"
#include "host/common/errors.h"
#include "host/common/output_files.h"
#include "host/common/process_clock.h"
#include "host/image/image.h"
#include "host/image/image_encode.h"
#include "host/mesh/mesh.h"
#include "host/opencl/driver_cache.h"
#include "host/render/memory_budget.h"
#include "host/render/renderer.h"
#include "host/scene/scene_overrides.h"

namespace clshade {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point t) { return std::chrono::duration<double, std::milli>(Clock::now() - t).count(); }

// The process's wall time so far, from its start (before main) in ms.
double process_ms() { return process_clock().before_main_ms + ms_since(process_clock().main); }

// Runs `parse`, an option's parser outside the command line (a size, a file name), so that
// its InputError is reported as a usage error.
template <typename Parse>
void as_usage(Parse parse)
{
    try {
        parse();
    } catch (const UsageError&) {
        throw;
    } catch (const InputError& e) {
        throw UsageError(e.what());
    }
}

// The scene file with the command line's --set overrides applied.
Scene load_scene_with(const std::string& file, const std::vector<std::string>& assignments, SceneUse use)
{
    if (assignments.empty())
        return load_scene(file, use);
    // One at a time, in the order given: a later --set sees what an earlier one did.
    nlohmann::json document = read_scene_document(file);
    for (const std::string& a : assignments) {
        nlohmann::json set;
        as_usage([&] { set = parse_override(a, "--set"); });
        document = apply_overrides(document, set, file + ": --set");
    }
    return parse_scene(document, file + " (with --set)", fs::path(file).parent_path(), use);
}

// The scene's warnings, each once on standard error; with --strict, the error that
// refuses the scene (before any output is claimed).
void report_warnings(const Warnings& warnings, bool strict)
{
    if (strict && !warnings.empty())
        throw warnings.to_error();
    for (const Warning& w : warnings.list())
        std::fprintf(stderr, "clshade: warning: %s\n", w.text().c_str());
}

void apply_mode(Scene& scene, const std::string& mode)
{
    if (mode == "pixel")
        scene.shading.mode = ShadingMode::Pixel;
    else if (mode == "vertex")
        scene.shading.mode = ShadingMode::Vertex;
    else if (mode == "compare")
        scene.shading.mode = ShadingMode::Compare;
    else if (!mode.empty())
        throw usage_error("--mode: got \"", mode, "\", expected pixel, vertex or compare");
}

void apply_precision(Scene& scene, const std::string& precision)
{
    if (precision.empty())
        return;
    if (precision == "precise")
        scene.shading.precision = Precision::Precise;
    else if (precision == "fast")
        scene.shading.precision = Precision::Fast;
    else if (precision == "double")
        scene.shading.precision = Precision::Double;
    else
        throw usage_error("--precision: got \"", precision, "\", expected precise, fast or double");
}

size_t parse_memory(const std::string& text)
{
    char* end = nullptr;
    double value = std::strtod(text.c_str(), &end);
    std::string unit = end ? end : "";
    double scale = unit == "" || unit == "B" ? 1
                   : unit == "K"            ? 1024.0
                   : unit == "M"            ? 1024.0 * 1024
                   : unit == "G"            ? 1024.0 * 1024 * 1024
                                            : -1;
    if (!(value > 0) || scale < 0 || !std::isfinite(value * scale))
        throw usage_error("--max-memory: got \"", text, "\", expected a size such as 512M or 4G");
    return static_cast<size_t>(value * scale);
}

// A number as --stats writes it (JSON's shortest round-trip form; null when not finite).
std::string json_number(double v) { return std::isfinite(v) ? nlohmann::json(v).dump() : "null"; }

// --stats: a file among the run's outputs, or "-": standard output once the outputs are
// written (the summary lines then go to standard error, so the JSON is alone).
class StatsOutput {
public:
    StatsOutput(OutputFiles& outputs, const std::string& stats)
        : file_(stats), wanted_(!stats.empty()), to_stdout_(stats == "-"),
          temporary_(!wanted_ || to_stdout_ ? fs::path() : outputs.add(stats, "--stats"))
    {
    }
    bool wanted() const { return wanted_; }
    // Where the summary lines go.
    FILE* summary() const { return to_stdout_ ? stderr : stdout; }
    // Writes the JSON to the temporary file (committed with the other outputs).
    void write(const nlohmann::json& j)
    {
        text_ = j.dump(2) + "\n";
        if (to_stdout_)
            return;
        std::ofstream out(temporary_, std::ios::binary);
        out << text_;
        if (!out.flush())
            throw input_error("--stats: \"", file_, "\": cannot write the statistics file");
    }
    // After the outputs are committed: the JSON on standard output, for "-".
    void print() const
    {
        if (to_stdout_ && (std::fputs(text_.c_str(), stdout) < 0 || std::fflush(stdout) != 0))
            throw input_error("--stats -: cannot write the statistics to the standard output (",
                              std::strerror(errno), ")");
    }

private:
    std::string file_;
    bool wanted_;
    bool to_stdout_;
    fs::path temporary_;
    std::string text_;
};

void print_compare(const RenderReport& r, FILE* out)
{
    if (r.vertex)
        std::fprintf(out,
                     "clshade: vertex path: %zu vertices, vertex kernel %.2f ms, interpolation %.2f ms "
                     "(%s), shade %.2f ms\n",
                     r.vertex->vertices, r.vertex->vertex_kernel_ms, r.vertex->interpolate_ms,
                     r.vertex->interpolator == Interpolator::Host ? "host" : "kernel", r.vertex->shade_ms);
    if (r.compare) {
        const ImageDiff& d = r.compare->diff;
        std::fprintf(out,
                     "clshade: per-pixel vs per-vertex: rmse %s, max_abs %s, psnr %s dB, > 1/255 on %s, "
                     "> 8/255 on %s of the covered pixels\n",
                     json_number(d.rmse).c_str(), json_number(d.max_abs).c_str(), json_number(d.psnr_db).c_str(),
                     json_number(d.frac_over_1_255).c_str(), json_number(d.frac_over_8_255).c_str());
    }
}

void print_summary(const RenderReport& r, double total_ms, FILE* out)
{
    std::fprintf(out,
                 "clshade: %dx%d, %zu triangles, %zu pixels shaded on %s: raster %.2f ms, shade %.2f ms "
                 "(kernel %.2f ms), total %.2f ms, kernel build %.1f ms (%s)\n",
                 r.width, r.height, r.triangles, r.pixels_covered, r.device.c_str(), r.raster_ms, r.shade_ms,
                 r.kernel_ms, total_ms, r.kernel_build_ms, kernel_cache_words(r.kernel_cache));
    if (r.pixels_invalid > 0)
        std::fprintf(out,
                     "clshade: %zu covered pixels had non-finite inputs and were written as the "
                     "background\n",
                     r.pixels_invalid);
    if (r.reference) {
        const ErrorReport& e = *r.reference;
        std::fprintf(out,
                     "clshade: error against the double reference: max_abs %s, rmse %s, psnr %s dB, "
                     "max_rel %s\n",
                     json_number(e.max_abs).c_str(), json_number(e.rmse).c_str(), json_number(e.psnr_db).c_str(),
                     json_number(e.max_rel).c_str());
        // Where and why: the worst pixel with its G-buffer inputs.
        if (e.worst_x >= 0) {
            static const char* const channels[] = {"r", "g", "b", "a"};
            const auto vec3 = [](const float* v) { return nlohmann::json({v[0], v[1], v[2]}).dump(); };
            std::fprintf(out,
                         "clshade: worst pixel (%d, %d) channel %s: kernel %s, reference %s, P %s, N %s, "
                         "material %u\n",
                         e.worst_x, e.worst_y, channels[e.worst_channel], json_number(e.worst_kernel).c_str(),
                         json_number(e.worst_reference).c_str(), vec3(e.worst_p).c_str(), vec3(e.worst_n).c_str(),
                         e.worst_material);
        }
    }
}

// The time each stage of a run took, in ms, for --stats "stages" (docs/stats.md).
nlohmann::json stages_json(double scene_ms, double setup_ms, const RenderReport& r, const ImageWriteTimes& w)
{
    return {{"start_to_main", process_clock().before_main_ms},
            {"scene", scene_ms},
            {"opencl_setup", setup_ms},
            {"textures", r.textures_ms},
            {"meshes", r.meshes_ms},
            {"rasterization", r.raster_ms},
            {"kernel_program", r.kernel_build_ms},
            {"shading", r.shade_ms},
            {"encoding", w.encode_ms},
            {"writing", w.write_ms}};
}

// The run's statistics: the render's, its stages, and total_ms, the process's wall time
// from its start until its images were written (render_ms: the render call alone).
nlohmann::json stats_json(const RenderReport& report, const nlohmann::json& stages, Compression compression,
                          double total_ms, const Warnings& warnings)
{
    nlohmann::json j = report.to_json();
    j["render_ms"] = report.total_ms;
    j["total_ms"] = total_ms;
    j["stages"] = stages;
    j["compression"] = compression_name(compression);
    j["warnings"] = warnings.texts();
    return j;
}

// The end of a render or shade whose images are written to their temporaries: the
// statistics (total_ms now), every output renamed into place, then the JSON of `--stats -`
// and the summary lines.
void finish_run(OutputFiles& outputs, StatsOutput& stats, const RenderReport& report, const nlohmann::json& stages,
                Compression compression, const Warnings& warnings)
{
    const double total_ms = process_ms();
    if (stats.wanted())
        stats.write(stats_json(report, stages, compression, total_ms, warnings));
    outputs.commit();
    stats.print();
    print_summary(report, total_ms, stats.summary());
    print_compare(report, stats.summary());
}

// Connects a render's stages and kernel compiles to what the user sees.
void observe(Renderer& renderer, RenderRequest& request, Feedback& feedback)
{
    if (!feedback.on())
        return;
    request.on_stage = [&feedback](const char* stage) { feedback.stage(stage); };
    renderer.runtime().set_compile_observer(
        [&feedback](const std::string& file, double ms) { feedback.compile(file, ms); });
}

// What render and shade take from their common options, checked before any work.
struct CommonSettings {
    Compression compression{};
    RenderRequest request; // reference, format and memory limit
    int device = -1;
};

CommonSettings common_settings(const CommonOptions& o)
{
    CommonSettings s;
    as_usage([&] {
        s.compression = parse_compression(o.compression, "--compression");
        check_output_path(o.output, "-o");
    });
    s.request.reference = o.reference;
    s.request.format = output_format(o.output);
    s.request.max_memory = parse_memory(o.max_memory);
    s.device = parse_device(o.device, "--device");
    return s;
}

// The run's scene with its --set overrides and --precision, its warnings reported (or
// refused with --strict); `ms` is the time it took.
Scene load_run_scene(const std::string& file, const CommonOptions& o, SceneUse use, Feedback& feedback, double& ms)
{
    feedback.stage("scene");
    const auto t = Clock::now();
    Scene scene = load_scene_with(file, o.set, use);
    ms = ms_since(t);
    report_warnings(scene.warnings, o.strict);
    apply_precision(scene, o.precision);
    return scene;
}

} // namespace

int parse_device(const std::string& text, const char* option)
{
    if (text.empty())
        return -1;
    int device = -1;
    const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), device);
    if (ec != std::errc() || end != text.data() + text.size() || device < 0)
        throw usage_error(option, ": got \"", text, "\", expected a device number (0, 1, ...: see `clshade info`)");
    return device;
}

std::string version_text()
{
    std::string text = std::string("clshade ") + kVersion + " (" + kGitDescription + ")\n";
    const std::vector<std::string> platforms = list_platforms();
    if (platforms.empty())
        text += "OpenCL: no platform found\n";
    for (const std::string& p : platforms)
        text += "OpenCL platform: " + p + "\n";
    return text;
}

int run_render(const RenderCommand& c)
{
    const CommonOptions& o = c.common;
    int width = 0, height = 0;
    as_usage([&] {
        if (!c.size.empty())
            parse_size(c.size, width, height);
        if (!c.gbuffer_out.empty()) {
            check_output_path(c.gbuffer_out, "--gbuffer-out");
            if (fs::path(c.gbuffer_out).extension() != ".exr")
                throw usage_error("--gbuffer-out: got \"", c.gbuffer_out, "\", expected a .exr file");
        }
    });
    const CommonSettings settings = common_settings(o);
    const Compression compression = settings.compression;
    const int device = settings.device;
    RenderRequest request = settings.request;
    remove_temporaries_on_signal();
    Feedback feedback(Feedback::mode_for(o.verbose)); // before the renderer, which points at it
    double scene_ms = 0;
    Scene scene = load_run_scene(c.scene, o, SceneUse::Render, feedback, scene_ms);
    if (!c.size.empty())
        scene.image.width = width, scene.image.height = height;
    apply_mode(scene, o.mode);
    check_memory({scene.image.width, scene.image.height, scene.shading.mode != ShadingMode::Pixel, request.format,
                  !c.gbuffer_out.empty(), request.reference,
                  scene_uses_mapping(scene) && scene.shading.mode != ShadingMode::Vertex},
                 request.max_memory, c.size.empty() ? c.scene + ": image" : "--size " + c.size);

    // Every output is claimed before any work, and all are renamed into place at the end.
    OutputFiles outputs;
    const bool comparing = scene.shading.mode == ShadingMode::Compare;
    const RenderImageFiles image_files = claim_render_images(outputs, o.output, "-o", comparing);
    if (!c.gbuffer_out.empty())
        request.gbuffer_out = outputs.add(c.gbuffer_out, "--gbuffer-out");
    StatsOutput stats(outputs, o.stats);

    // The meshes load on a thread of their own while the OpenCL device opens (PoCL's
    // loading of LLVM is most of that). A device error is reported first; a mesh that fails
    // to load here is left to render(), which loads it again and reports its error after
    // the textures', in the order of the stages.
    feedback.stage("opencl setup and meshes");
    std::future<std::pair<std::map<fs::path, Mesh>, double>> meshes =
        std::async(std::launch::async, [&scene, max = request.max_memory] {
            const auto start = Clock::now();
            std::map<fs::path, Mesh> loaded;
            for (const Object& object : scene.objects)
                if (!loaded.count(object.mesh))
                    loaded.emplace(object.mesh, load_mesh(object.mesh, max));
            return std::make_pair(std::move(loaded), ms_since(start));
        });
    const auto t = Clock::now();
    Renderer renderer(device); // on a throw, the future's destructor waits for the loads
    const double setup_ms = ms_since(t);
    renderer.set_max_memory(request.max_memory);
    double mesh_ms = 0;
    try {
        auto [loaded, ms] = meshes.get();
        for (auto& [file, mesh] : loaded)
            renderer.adopt_mesh(file, std::move(mesh));
        mesh_ms = ms;
    } catch (...) {
    }
    RenderReport report;
    CompareImages compare;
    observe(renderer, request, feedback);
    Image image = renderer.render(scene, request, report, comparing ? &compare : nullptr);
    report.meshes_ms += mesh_ms; // loading (beside opencl_setup) and placing
    feedback.stage("encoding");
    const ImageWriteTimes written = write_render_images(outputs, image_files, image, &compare, compression);
    feedback.finish();
    finish_run(outputs, stats, report, stages_json(scene_ms, setup_ms, report, written), compression, scene.warnings);
    return 0;
}

int run_shade(const ShadeCommand& c)
{
    const CommonOptions& o = c.common;
    const CommonSettings settings = common_settings(o);
    const Compression compression = settings.compression;
    const int device = settings.device;
    RenderRequest request = settings.request;
    remove_temporaries_on_signal();
    Feedback feedback(Feedback::mode_for(o.verbose)); // before the renderer, which points at it
    double scene_ms = 0;
    Scene scene = load_run_scene(c.scene, o, SceneUse::Shade, feedback, scene_ms);
    feedback.stage("G-buffer file");
    auto t = Clock::now();
    GBuffer gbuffer = read_gbuffer_exr(c.gbuffer, request.max_memory);
    const double gbuffer_ms = ms_since(t);
    scene.image.width = gbuffer.width;
    scene.image.height = gbuffer.height;
    check_memory({gbuffer.width, gbuffer.height, false, request.format, false, request.reference}, request.max_memory,
                 c.gbuffer);
    for (int y = 0; y < gbuffer.height; ++y)
        for (int x = 0; x < gbuffer.width; ++x) {
            const uint32_t m = gbuffer.material[gbuffer.index(x, y)];
            if (m != kNoMaterial && m >= scene.materials.size())
                throw input_error(c.gbuffer, ": pixel (", x, ", ", y, "): material ", m,
                                  ", expected an index below the ", scene.materials.size(), " materials of ",
                                  c.scene);
        }
    OutputFiles outputs;
    const RenderImageFiles image_files = claim_render_images(outputs, o.output, "-o", false);
    StatsOutput stats(outputs, o.stats);
    feedback.stage("opencl setup");
    t = Clock::now();
    Renderer renderer(device);
    const double setup_ms = ms_since(t);
    RenderReport report;
    observe(renderer, request, feedback);
    Image image = renderer.shade(gbuffer, scene, request, report);
    feedback.stage("encoding");
    const ImageWriteTimes written = write_render_images(outputs, image_files, image, nullptr, compression);
    feedback.finish();
    nlohmann::json stages = stages_json(scene_ms, setup_ms, report, written);
    stages["gbuffer_file"] = gbuffer_ms;
    finish_run(outputs, stats, report, stages, compression, scene.warnings);
    return 0;
}

int run_info()
{
    std::vector<DeviceInfo> devices = list_devices();
    if (devices.empty()) {
        std::printf("No OpenCL platform found. Install one, e.g. `apt-get install pocl-opencl-icd`.\n");
        return 3;
    }
    std::string why;
    int chosen = default_device(devices, &why);
    for (const auto& d : devices)
        std::printf("%s[%d] %s | %s | %s | %s | fp64: %s\n", d.index == chosen ? "* " : "  ", d.index,
                    d.platform.c_str(), d.name.c_str(), d.type.c_str(), d.version.c_str(), d.fp64 ? "yes" : "no");
    std::printf("clshade uses device %d by default (%s); choose another with --device N.\n", chosen, why.c_str());
    return 0;
}

int run_batch_command(const BatchCommand& c)
{
    if (c.status) {
        const JobFile jobs = load_job_file(c.jobs, c.jobs_from_stdin ? &std::cin : nullptr);
        const BatchStatus status = batch_status(jobs, c.out_dir);
        std::fputs(format_batch_status(status, jobs).c_str(), stdout);
        return status.complete() ? 0 : 4;
    }
    BatchOptions options;
    options.jobs_file = c.jobs;
    options.out_dir = c.out_dir;
    if (c.progress != "auto" && c.progress != "bar" && c.progress != "log")
        throw usage_error("--progress: got \"", c.progress, "\", expected auto, bar or log");
    if (!c.shard.empty())
        as_usage([&] { parse_shard_option(c.shard, options.shard_index, options.shard_count); });
    options.jobs_from_stdin = c.jobs_from_stdin;
    options.reference = c.reference;
    options.strict = c.strict;
    options.device = parse_device(c.device, "--device");
    options.max_memory = parse_memory(c.max_memory);
    options.progress = c.progress == "bar" ? 1 : c.progress == "log" ? 0 : -1;
    as_usage([&] { options.compression = parse_compression(c.compression, "--compression"); });
    const BatchSummary s = run_batch(options);
    std::printf("clshade batch: %zu jobs: %zu done, %zu already done, %zu failed%s; %zu G-buffers "
                "rasterized; %.2f s (%.2f renders/s); manifest %s\n",
                s.jobs, s.done, s.skipped, s.failed, s.interrupted ? ", stopped early (rerun to resume)" : "",
                s.rasterized, s.seconds, s.seconds > 0 ? s.done / s.seconds : 0.0, s.manifest.string().c_str());
    if (s.interrupted)
        return 130;
    return s.failed > 0 ? 2 : 0;
}

} // namespace clshade
