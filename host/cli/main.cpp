// clshade: the command line.
//
//   clshade render SCENE.json -o OUT.png|OUT.exr [--size WxH] [--gbuffer-out GB.exr]
//                  [--stats STATS.json] [--reference] [--device N] [--precision P]
//                  [--mode pixel|vertex|compare] [--compression fast|small]
//   clshade shade  GB.exr SCENE.json -o OUT.png|OUT.exr [--stats STATS.json] [--reference]
//                  [--compression fast|small]
//   clshade info
//   clshade batch  JOBS.json -o OUTDIR [--shard I/N|slurm] [--jobs-from-stdin] [--reference]
//                  [--device N] [--max-memory M] [--progress auto|bar|log]   (host/batch.h)
//   clshade batch  JOBS.json -o OUTDIR --status   (host/batch/batch_status.h)
//
// Exit codes: 0 success, 1 usage error, 2 bad input (batch: or any job failed), 3 OpenCL
// device problem, 4 batch --status: some job missing, not done or duplicated, 130 batch
// stopped by SIGINT/SIGTERM (rerun to resume).
#include <chrono>
#include <cstdio>
#include <fstream>
#include <future>
#include <map>
#include <iostream>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "host/batch/batch.h"
#include "host/batch/batch_shard.h"
#include "host/batch/batch_status.h"
#include "host/common/errors.h"
#include "host/common/file_names.h"
#include "host/common/process_clock.h"
#include "host/image/image.h"
#include "host/image/image_encode.h"
#include "host/mesh/mesh.h"
#include "host/opencl/driver_cache.h"
#include "host/render/memory_budget.h"
#include "host/render/renderer.h"

namespace clshade {
namespace {

struct CommonOptions {
    std::string output;
    std::string stats;
    bool reference = false;
    int device = -1;
    std::string precision;
    std::string max_memory = "8G";
    std::string mode; // render only: pixel, vertex or compare (overrides the scene's shading.mode)
    std::string compression = "fast"; // host/image/image_encode.h
};

using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point t) { return std::chrono::duration<double, std::milli>(Clock::now() - t).count(); }

void apply_mode(Scene& scene, const std::string& mode)
{
    if (mode == "pixel")
        scene.shading.mode = ShadingMode::Pixel;
    else if (mode == "vertex")
        scene.shading.mode = ShadingMode::Vertex;
    else if (mode == "compare")
        scene.shading.mode = ShadingMode::Compare;
    else if (!mode.empty())
        throw input_error("--mode: got \"", mode, "\", expected pixel, vertex or compare");
}

// Compare mode's extra outputs beside OUT: "<stem>.vertex.<ext>" and "<stem>.diff.png".
std::filesystem::path sibling_output(const std::filesystem::path& out, const std::string& suffix)
{
    return out.parent_path() / (out.stem().string() + suffix);
}

// Writes every image to a temporary file beside its name first and renames them into
// place only when all are written: a failure leaves none of them (renames themselves do
// not fail between files of one folder in practice; each file is whole in any case).
void write_images(const std::vector<std::pair<const Image*, std::filesystem::path>>& images,
                  Compression compression, ImageWriteTimes& times)
{
    std::vector<std::filesystem::path> temporaries;
    try {
        for (const auto& [image, file] : images) {
            temporaries.push_back(temporary_path_for(file));
            ImageWriteTimes t;
            write_image(*image, temporaries.back(), compression, &t);
            times.encode_ms += t.encode_ms;
            times.write_ms += t.write_ms;
        }
    } catch (...) {
        std::error_code ec;
        for (const auto& t : temporaries)
            std::filesystem::remove(t, ec);
        throw;
    }
    for (size_t i = 0; i < images.size(); ++i) {
        try {
            commit_file(temporaries[i], images[i].second);
        } catch (...) {
            std::error_code ec;
            for (size_t j = i + 1; j < temporaries.size(); ++j)
                std::filesystem::remove(temporaries[j], ec);
            throw;
        }
    }
}

// A number as --stats writes it (JSON's shortest round-trip form; null when not finite).
std::string json_number(double v) { return std::isfinite(v) ? nlohmann::json(v).dump() : "null"; }

void print_compare(const RenderReport& r)
{
    if (r.vertex)
        std::printf("clshade: vertex path: %zu vertices, vertex kernel %.2f ms, interpolation %.2f ms "
                    "(%s), shade %.2f ms\n",
                    r.vertex->vertices, r.vertex->vertex_kernel_ms, r.vertex->interpolate_ms,
                    r.vertex->interpolator == Interpolator::Host ? "host" : "kernel", r.vertex->shade_ms);
    if (r.compare) {
        const ImageDiff& d = r.compare->diff;
        std::printf("clshade: per-pixel vs per-vertex: rmse %s, max_abs %s, psnr %s dB, > 1/255 on %s, "
                    "> 8/255 on %s of the covered pixels\n",
                    json_number(d.rmse).c_str(), json_number(d.max_abs).c_str(), json_number(d.psnr_db).c_str(),
                    json_number(d.frac_over_1_255).c_str(), json_number(d.frac_over_8_255).c_str());
    }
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
        throw input_error("--max-memory: got \"", text, "\", expected a size such as 512M or 4G");
    return static_cast<size_t>(value * scale);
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
        throw input_error("--precision: got \"", precision, "\", expected precise, fast or double");
}

void write_json_file(const nlohmann::json& j, const std::filesystem::path& file)
{
    std::filesystem::path temporary = temporary_path_for(file);
    {
        std::ofstream out(temporary);
        out << j.dump(2) << '\n';
        if (!out)
            throw input_error(file.string(), ": cannot write the statistics file");
    }
    commit_file(temporary, file);
}

void check_stats_path(const std::string& stats)
{
    if (stats.empty())
        return;
    std::filesystem::path dir = std::filesystem::path(stats).parent_path();
    std::error_code ec;
    if (!dir.empty() && !std::filesystem::is_directory(dir, ec))
        throw input_error("--stats: \"", stats, "\": the folder \"", dir.string(), "\" does not exist");
}

void print_summary(const RenderReport& r)
{
    std::printf("clshade: %dx%d, %zu triangles, %zu pixels shaded on %s: raster %.2f ms, shade %.2f ms "
                "(kernel %.2f ms), total %.2f ms, kernel build %.1f ms (%s)\n",
                r.width, r.height, r.triangles, r.pixels_covered, r.device.c_str(), r.raster_ms,
                r.shade_ms, r.kernel_ms, r.total_ms, r.kernel_build_ms,
                kernel_cache_words(r.kernel_cache));
    if (r.pixels_invalid > 0)
        std::printf("clshade: %zu covered pixels had non-finite inputs and were written as the "
                    "background\n",
                    r.pixels_invalid);
    if (r.reference) {
        const ErrorReport& e = *r.reference;
        std::printf("clshade: error against the double reference: max_abs %s, rmse %s, psnr %s dB, "
                    "max_rel %s\n",
                    json_number(e.max_abs).c_str(), json_number(e.rmse).c_str(), json_number(e.psnr_db).c_str(),
                    json_number(e.max_rel).c_str());
        // Where and why: the worst pixel with its G-buffer inputs.
        if (e.worst_x >= 0) {
            static const char* const channels[] = {"r", "g", "b", "a"};
            const auto vec3 = [](const float* v) { return nlohmann::json({v[0], v[1], v[2]}).dump(); };
            std::printf("clshade: worst pixel (%d, %d) channel %s: kernel %s, reference %s, P %s, N %s, "
                        "material %u\n",
                        e.worst_x, e.worst_y, channels[e.worst_channel], json_number(e.worst_kernel).c_str(),
                        json_number(e.worst_reference).c_str(), vec3(e.worst_p).c_str(), vec3(e.worst_n).c_str(),
                        e.worst_material);
        }
    }
}

// The time each stage of a run took, in ms, for --stats "stages" (README, --stats).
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

int run_render(const std::string& scene_file, const std::string& size, const std::string& gbuffer_out,
               const CommonOptions& o)
{
    const Compression compression = parse_compression(o.compression, "--compression");
    auto t = Clock::now();
    Scene scene = load_scene(scene_file);
    const double scene_ms = ms_since(t);
    if (!size.empty())
        parse_size(size, scene.image.width, scene.image.height);
    apply_precision(scene, o.precision);
    apply_mode(scene, o.mode);
    check_output_path(o.output, "-o");
    const bool comparing = scene.shading.mode == ShadingMode::Compare;
    const std::filesystem::path output = o.output;
    const std::filesystem::path vertex_output =
        sibling_output(output, ".vertex" + output.extension().string());
    const std::filesystem::path diff_output = sibling_output(output, ".diff.png");
    if (!gbuffer_out.empty()) {
        check_output_path(gbuffer_out, "--gbuffer-out");
        if (std::filesystem::path(gbuffer_out).extension() != ".exr")
            throw input_error("--gbuffer-out: got \"", gbuffer_out, "\", expected a .exr file");
    }
    check_stats_path(o.stats);
    RenderRequest request;
    request.reference = o.reference;
    request.format = output_format(o.output);
    request.max_memory = parse_memory(o.max_memory);
    request.gbuffer_out = gbuffer_out;
    check_memory({scene.image.width, scene.image.height, scene.shading.mode != ShadingMode::Pixel, request.format,
                  !gbuffer_out.empty(), request.reference,
                  scene_uses_mapping(scene) && scene.shading.mode != ShadingMode::Vertex},
                 request.max_memory, size.empty() ? scene_file + ": image" : "--size " + size);
    // The meshes load on a thread of their own while the OpenCL device opens (PoCL's
    // loading of LLVM is most of that). A device error is reported as before; a mesh that
    // fails to load here is left to render(), which loads it again and reports its error
    // in the order of before (textures first).
    std::future<std::pair<std::map<std::filesystem::path, Mesh>, double>> meshes =
        std::async(std::launch::async, [&scene, max = request.max_memory] {
            const auto start = Clock::now();
            std::map<std::filesystem::path, Mesh> loaded;
            for (const Object& object : scene.objects)
                if (!loaded.count(object.mesh))
                    loaded.emplace(object.mesh, load_mesh(object.mesh, max));
            return std::make_pair(std::move(loaded), ms_since(start));
        });
    t = Clock::now();
    Renderer renderer(o.device); // on a throw, the future's destructor waits for the loads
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
    Image image = renderer.render(scene, request, report, comparing ? &compare : nullptr);
    report.meshes_ms += mesh_ms; // loading (beside opencl_setup) and placing
    ImageWriteTimes written;
    if (comparing)
        write_images({{&image, output}, {&compare.vertex, vertex_output}, {&compare.diff, diff_output}},
                     compression, written);
    else
        write_image(image, o.output, compression, &written);
    if (!o.stats.empty()) {
        nlohmann::json j = report.to_json();
        j["stages"] = stages_json(scene_ms, setup_ms, report, written);
        j["compression"] = compression_name(compression);
        write_json_file(j, o.stats);
    }
    print_summary(report);
    print_compare(report);
    return 0;
}

int run_shade(const std::string& gbuffer_file, const std::string& scene_file, const CommonOptions& o)
{
    const Compression compression = parse_compression(o.compression, "--compression");
    auto t = Clock::now();
    Scene scene = load_scene(scene_file);
    const double scene_ms = ms_since(t);
    apply_precision(scene, o.precision);
    check_output_path(o.output, "-o");
    check_stats_path(o.stats);
    RenderRequest request;
    request.reference = o.reference;
    request.format = output_format(o.output);
    request.max_memory = parse_memory(o.max_memory);
    t = Clock::now();
    GBuffer gbuffer = read_gbuffer_exr(gbuffer_file, request.max_memory);
    const double gbuffer_ms = ms_since(t);
    scene.image.width = gbuffer.width;
    scene.image.height = gbuffer.height;
    check_memory({gbuffer.width, gbuffer.height, false, request.format, false, request.reference}, request.max_memory,
                 gbuffer_file);
    for (int y = 0; y < gbuffer.height; ++y)
        for (int x = 0; x < gbuffer.width; ++x) {
            const uint32_t m = gbuffer.material[gbuffer.index(x, y)];
            if (m != kNoMaterial && m >= scene.materials.size())
                throw input_error(gbuffer_file, ": pixel (", x, ", ", y, "): material ", m,
                                  ", expected an index below the ", scene.materials.size(),
                                  " materials of ", scene_file);
        }
    t = Clock::now();
    Renderer renderer(o.device);
    const double setup_ms = ms_since(t);
    RenderReport report;
    Image image = renderer.shade(gbuffer, scene, request, report);
    ImageWriteTimes written;
    write_image(image, o.output, compression, &written);
    if (!o.stats.empty()) {
        nlohmann::json j = report.to_json();
        j["stages"] = stages_json(scene_ms, setup_ms, report, written);
        j["stages"]["gbuffer_file"] = gbuffer_ms;
        j["compression"] = compression_name(compression);
        write_json_file(j, o.stats);
    }
    print_summary(report);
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
                    d.platform.c_str(), d.name.c_str(), d.type.c_str(), d.version.c_str(),
                    d.fp64 ? "yes" : "no");
    std::printf("clshade uses device %d by default (%s); choose another with --device N.\n", chosen,
                why.c_str());
    return 0;
}

struct BatchCommand {
    std::string jobs, out_dir, shard, max_memory = "8G", progress = "auto", compression = "fast";
    bool jobs_from_stdin = false, reference = false, status = false;
    int device = -1;
};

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
    if (!c.shard.empty())
        parse_shard_option(c.shard, options.shard_index, options.shard_count);
    options.jobs_from_stdin = c.jobs_from_stdin;
    options.reference = c.reference;
    options.device = c.device;
    options.max_memory = parse_memory(c.max_memory);
    options.progress = c.progress == "bar" ? 1 : c.progress == "log" ? 0 : -1;
    options.compression = parse_compression(c.compression, "--compression");
    const BatchSummary s = run_batch(options);
    std::printf("clshade batch: %zu jobs: %zu done, %zu already done, %zu failed%s; %zu G-buffers "
                "rasterized; %.2f s (%.2f renders/s); manifest %s\n",
                s.jobs, s.done, s.skipped, s.failed, s.interrupted ? ", stopped early (rerun to resume)" : "",
                s.rasterized, s.seconds, s.seconds > 0 ? s.done / s.seconds : 0.0, s.manifest.string().c_str());
    if (s.interrupted)
        return 130;
    return s.failed > 0 ? 2 : 0;
}

void add_common(CLI::App* cmd, CommonOptions& o)
{
    cmd->add_option("-o,--output", o.output, "Output image (.png: RGBA8, .exr: float RGBA)")->required();
    cmd->add_option("--stats", o.stats, "Write timings and counts as JSON to this file");
    cmd->add_flag("--reference", o.reference,
                  "Also shade in double precision on the host and report the kernel's error");
    cmd->add_option("--device", o.device, "OpenCL device number (see `clshade info`)");
    cmd->add_option("--precision", o.precision, "precise (default), fast or double");
    cmd->add_option("--max-memory", o.max_memory, "Refuse renders needing more memory (default 8G)");
    cmd->add_option("--compression", o.compression,
                    "fast (default: quick PNG/EXR encoding) or small (smallest files, several times slower)");
}

} // namespace
} // namespace clshade

int main(int argc, char** argv)
{
    using namespace clshade;
    process_clock(); // main()'s start, for --stats "stages"
    apply_driver_settings(); // before the threads that may read the environment
    CLI::App app{"clshade: deferred shading with OpenCL kernels"};
    app.require_subcommand(1);
    CommonOptions render_options, shade_options;
    std::string scene_file, size, gbuffer_out, gbuffer_in, shade_scene;

    CLI::App* render = app.add_subcommand("render", "Rasterize a scene and shade it per pixel");
    render->add_option("scene", scene_file, "Scene file (JSON)")->required();
    render->add_option("--size", size, "Image size WxH (overrides the scene's image size)");
    render->add_option("--gbuffer-out", gbuffer_out, "Also write the G-buffer as OpenEXR");
    render->add_option("--mode", render_options.mode,
                       "pixel (per-pixel), vertex (Gouraud) or compare (both, OUT-stem.vertex.EXT and "
                       "OUT-stem.diff.png); overrides the scene's shading.mode")
        ->check(CLI::IsMember({"pixel", "vertex", "compare"}));
    add_common(render, render_options);

    CLI::App* shade = app.add_subcommand("shade", "Shade a G-buffer read from OpenEXR");
    shade->add_option("gbuffer", gbuffer_in, "G-buffer (OpenEXR)")->required();
    shade->add_option("scene", shade_scene, "Scene file for lights and materials")->required();
    add_common(shade, shade_options);

    app.add_subcommand("info", "List OpenCL platforms and devices, and which one is used");

    BatchCommand batch_options;
    CLI::App* batch = app.add_subcommand("batch", "Render the jobs of a job file (variations of a scene)");
    batch->add_option("jobs", batch_options.jobs, "Job file (JSON, see host/batch.h)")->required();
    batch->add_option("-o,--output", batch_options.out_dir, "Output folder (images and manifest)")->required();
    CLI::Option* shard_option = batch->add_option(
        "--shard", batch_options.shard,
        "Run every N-th job starting at I (I/N, 0 <= I < N), or `slurm`: I and N from the Slurm job "
        "array's task id, first id, step and task count");
    batch->add_flag("--status", batch_options.status,
                    "Render nothing: report the jobs that OUTDIR's manifests (all shards) lack, record as "
                    "failed or list twice; exit 0 when every job ran once, 4 otherwise")
        ->excludes(shard_option);
    batch->add_flag("--jobs-from-stdin", batch_options.jobs_from_stdin,
                    "Also read jobs from standard input, one JSON object a line");
    batch->add_flag("--reference", batch_options.reference,
                    "Also shade in double precision and record each job's error");
    batch->add_option("--device", batch_options.device, "OpenCL device number (see `clshade info`)");
    batch->add_option("--max-memory", batch_options.max_memory,
                      "Refuse jobs and meshes needing more memory (default 8G)");
    batch->add_option("--progress", batch_options.progress, "auto (bar on a terminal), bar or log")
        ->check(CLI::IsMember({"auto", "bar", "log"}));
    batch->add_option("--compression", batch_options.compression,
                      "fast (default) or small: the images' encoding, as for render");

    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        return app.exit(e) == 0 ? 0 : 1;
    }
    try {
        if (render->parsed())
            return run_render(scene_file, size, gbuffer_out, render_options);
        if (shade->parsed())
            return run_shade(gbuffer_in, shade_scene, shade_options);
        if (batch->parsed())
            return run_batch_command(batch_options);
        return run_info();
    } catch (const InputError& e) {
        std::fprintf(stderr, "clshade: error: %s\n", e.what());
        return 2;
    } catch (const DeviceError& e) {
        std::fprintf(stderr, "clshade: device error: %s\n", e.what());
        return 3;
    } catch (const std::bad_alloc&) {
        std::fprintf(stderr, "clshade: error: out of memory (try a smaller --size or --max-memory)\n");
        return 2;
    }
}
