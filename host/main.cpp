// clshade: the command line.
//
//   clshade render SCENE.json -o OUT.png|OUT.exr [--size WxH] [--gbuffer-out GB.exr]
//                  [--stats STATS.json] [--reference] [--device N] [--precision P]
//   clshade shade  GB.exr SCENE.json -o OUT.png|OUT.exr [--stats STATS.json] [--reference]
//   clshade info
//
// Exit codes: 0 success, 1 usage error, 2 bad input, 3 OpenCL device problem.
#include <cstdio>
#include <fstream>
#include <iostream>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "host/errors.h"
#include "host/image.h"
#include "host/renderer.h"

namespace clshade {
namespace {

struct CommonOptions {
    std::string output;
    std::string stats;
    bool reference = false;
    int device = -1;
    std::string precision;
    std::string max_memory = "8G";
};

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
                r.kernel_build_ms > 0 ? "cold: built in this run" : "warm: already built");
    if (r.pixels_invalid > 0)
        std::printf("clshade: %zu covered pixels had non-finite inputs and were written as the "
                    "background\n",
                    r.pixels_invalid);
    if (r.reference) {
        const auto& e = *r.reference;
        std::printf("clshade: error against the double reference: max_abs %s, rmse %s, psnr %s dB, "
                    "max_rel %s\n",
                    e["max_abs"].dump().c_str(), e["rmse"].dump().c_str(), e["psnr_db"].dump().c_str(),
                    e["max_rel"].dump().c_str());
    }
}

PixelFormat format_for(const std::string& output)
{
    std::string ext = std::filesystem::path(output).extension().string();
    for (char& c : ext)
        c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return ext == ".exr" ? PixelFormat::Float : PixelFormat::Rgba8;
}

int run_render(const std::string& scene_file, const std::string& size, const std::string& gbuffer_out,
               const CommonOptions& o)
{
    Scene scene = load_scene(scene_file);
    if (!size.empty())
        parse_size(size, scene.image.width, scene.image.height);
    apply_precision(scene, o.precision);
    check_output_path(o.output, "-o");
    if (!gbuffer_out.empty()) {
        check_output_path(gbuffer_out, "--gbuffer-out");
        if (std::filesystem::path(gbuffer_out).extension() != ".exr")
            throw input_error("--gbuffer-out: got \"", gbuffer_out, "\", expected a .exr file");
    }
    check_stats_path(o.stats);
    RenderRequest request;
    request.reference = o.reference;
    request.format = format_for(o.output);
    request.max_memory = parse_memory(o.max_memory);
    request.gbuffer_out = gbuffer_out;
    Renderer renderer(o.device);
    RenderReport report;
    Image image = renderer.render(scene, request, report);
    write_image(image, o.output);
    if (!o.stats.empty())
        write_json_file(report.to_json(), o.stats);
    print_summary(report);
    return 0;
}

int run_shade(const std::string& gbuffer_file, const std::string& scene_file, const CommonOptions& o)
{
    Scene scene = load_scene(scene_file);
    apply_precision(scene, o.precision);
    check_output_path(o.output, "-o");
    check_stats_path(o.stats);
    RenderRequest request;
    request.reference = o.reference;
    request.format = format_for(o.output);
    request.max_memory = parse_memory(o.max_memory);
    GBuffer gbuffer = read_gbuffer_exr(gbuffer_file, request.max_memory);
    scene.image.width = gbuffer.width;
    scene.image.height = gbuffer.height;
    Renderer renderer(o.device);
    RenderReport report;
    Image image = renderer.shade(gbuffer, scene, request, report);
    write_image(image, o.output);
    if (!o.stats.empty())
        write_json_file(report.to_json(), o.stats);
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

void add_common(CLI::App* cmd, CommonOptions& o)
{
    cmd->add_option("-o,--output", o.output, "Output image (.png: RGBA8, .exr: float RGBA)")->required();
    cmd->add_option("--stats", o.stats, "Write timings and counts as JSON to this file");
    cmd->add_flag("--reference", o.reference,
                  "Also shade in double precision on the host and report the kernel's error");
    cmd->add_option("--device", o.device, "OpenCL device number (see `clshade info`)");
    cmd->add_option("--precision", o.precision, "precise (default), fast or double");
    cmd->add_option("--max-memory", o.max_memory, "Refuse renders needing more memory (default 8G)");
}

} // namespace
} // namespace clshade

int main(int argc, char** argv)
{
    using namespace clshade;
    CLI::App app{"clshade: deferred shading with OpenCL kernels"};
    app.require_subcommand(1);
    CommonOptions render_options, shade_options;
    std::string scene_file, size, gbuffer_out, gbuffer_in, shade_scene;

    CLI::App* render = app.add_subcommand("render", "Rasterize a scene and shade it per pixel");
    render->add_option("scene", scene_file, "Scene file (JSON)")->required();
    render->add_option("--size", size, "Image size WxH (overrides the scene's image size)");
    render->add_option("--gbuffer-out", gbuffer_out, "Also write the G-buffer as OpenEXR");
    add_common(render, render_options);

    CLI::App* shade = app.add_subcommand("shade", "Shade a G-buffer read from OpenEXR");
    shade->add_option("gbuffer", gbuffer_in, "G-buffer (OpenEXR)")->required();
    shade->add_option("scene", shade_scene, "Scene file for lights and materials")->required();
    add_common(shade, shade_options);

    app.add_subcommand("info", "List OpenCL platforms and devices, and which one is used");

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
