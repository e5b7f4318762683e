// clshade: the command line (README.md, "Command line").
//
//   clshade render SCENE.json -o OUT.png|OUT.exr [--size WxH] [--gbuffer-out GB.exr]
//                  [--mode pixel|vertex|compare] [--set KEY=VALUE]... COMMON
//   clshade shade  GB.exr SCENE.json -o OUT.png|OUT.exr [--set KEY=VALUE]... COMMON
//     COMMON: [--stats STATS.json|-] [--reference] [--device N] [--precision P]
//             [--max-memory M] [--compression fast|small] [--verbose] [--strict]
//   clshade info
//   clshade batch  JOBS.json -o OUTDIR [--shard I/N|slurm] [--jobs-from-stdin] [--reference]
//                  [--strict] [--device N] [--max-memory M] [--progress auto|bar|log]   (host/batch/batch.h)
//   clshade batch  JOBS.json -o OUTDIR --status   (host/batch/batch_status.h)
//   clshade [SUBCOMMAND] --version | --help
//
// Exit codes: 0 success; 1 internal error (a bug); 2 bad input: a usage error, a scene,
// mesh, texture or G-buffer that is wrong (batch: or any job failed); 3 OpenCL device
// problem; 4 batch --status: some job missing, not done or duplicated; 130 batch stopped by
// SIGINT/SIGTERM (rerun to resume).
#include <cstdio>
#include <exception>
#include <new>

#include <CLI/CLI.hpp>

#include "host/cli/commands.h"
#include "host/common/errors.h"
#include "host/common/process_clock.h"
#include "host/opencl/opencl_runtime.h"

namespace clshade {
namespace {

// --version, on every subcommand: parsing stops and main prints the version.
struct VersionAsked {};

void add_version(CLI::App* app)
{
    app->add_flag_callback("--version", [] { throw VersionAsked{}; }, "Print the version and the OpenCL platforms, then exit");
}

void add_common(CLI::App* cmd, CommonOptions& o)
{
    cmd->add_option("-o,--output", o.output, "Output image (.png: RGBA8, .exr: float RGBA)")->required();
    cmd->add_option("--stats", o.stats, "Write timings and counts as JSON to this file (-: standard output)");
    cmd->add_flag("--reference", o.reference, "Also shade in double precision on the host and report the kernel's error");
    cmd->add_option("--device", o.device, "OpenCL device number (see `clshade info`)");
    cmd->add_option("--precision", o.precision, "precise (default), fast or double");
    cmd->add_option("--max-memory", o.max_memory, "Refuse renders needing more memory (default 8G)");
    cmd->add_option("--compression", o.compression,
                    "fast (default: quick PNG/EXR encoding) or small (smallest files, several times slower)");
    cmd->add_option("-D,--set", o.set,
                    "Override a scene field: KEY=VALUE, KEY a JSON pointer (/image/width) or dotted path "
                    "(lights.0.position), VALUE JSON (a word stands for a string); repeatable");
    cmd->add_flag("--verbose", o.verbose, "Progress on standard error even when it is not a terminal");
    cmd->add_flag("--strict", o.strict,
                  "Refuse the scene when its OBJ or MTL files give warnings (unknown statements, missing files)");
    add_version(cmd);
}

// The subcommand a usage error belongs to, for its --help hint.
std::string help_hint(const CLI::App& app)
{
    for (const CLI::App* sub : app.get_subcommands())
        return "run `clshade " + sub->get_name() + " --help` for its options";
    return "run `clshade --help` for the subcommands";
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
    add_version(&app);

    RenderCommand render_command;
    CLI::App* render = app.add_subcommand("render", "Rasterize a scene and shade it per pixel");
    render->add_option("scene", render_command.scene, "Scene file (JSON)")->required();
    render->add_option("--size", render_command.size, "Image size WxH (overrides the scene's image size)");
    render->add_option("--gbuffer-out", render_command.gbuffer_out, "Also write the G-buffer as OpenEXR");
    render->add_option("--mode", render_command.common.mode,
                       "pixel (per-pixel), vertex (Gouraud) or compare (both, OUT-stem.vertex.EXT and "
                       "OUT-stem.diff.png); overrides the scene's shading.mode");
    add_common(render, render_command.common);

    ShadeCommand shade_command;
    CLI::App* shade = app.add_subcommand("shade", "Shade a G-buffer read from OpenEXR");
    shade->add_option("gbuffer", shade_command.gbuffer, "G-buffer (OpenEXR)")->required();
    shade->add_option("scene", shade_command.scene, "Scene file for lights and materials")->required();
    add_common(shade, shade_command.common);

    CLI::App* info = app.add_subcommand("info", "List OpenCL platforms and devices, and which one is used");
    add_version(info);

    BatchCommand batch_command;
    CLI::App* batch = app.add_subcommand("batch", "Render the jobs of a job file (variations of a scene)");
    batch->add_option("jobs", batch_command.jobs, "Job file (JSON, see host/batch/batch.h)")->required();
    batch->add_option("-o,--output", batch_command.out_dir, "Output folder (images and manifest)")->required();
    CLI::Option* shard_option = batch->add_option(
        "--shard", batch_command.shard,
        "Run every N-th job starting at I (I/N, 0 <= I < N), or `slurm`: I and N from the Slurm job "
        "array's task id, first id, step and task count");
    batch->add_flag("--status", batch_command.status,
                    "Render nothing: report the jobs that OUTDIR's manifests (all shards) lack, record as "
                    "failed or list twice; exit 0 when every job ran once, 4 otherwise")
        ->excludes(shard_option);
    batch->add_flag("--jobs-from-stdin", batch_command.jobs_from_stdin,
                    "Also read jobs from standard input, one JSON object a line");
    batch->add_flag("--reference", batch_command.reference, "Also shade in double precision and record each job's error");
    batch->add_flag("--strict", batch_command.strict,
                    "Fail the jobs whose scene's OBJ or MTL files give warnings (unknown statements, missing files)");
    batch->add_option("--device", batch_command.device, "OpenCL device number (see `clshade info`)");
    batch->add_option("--max-memory", batch_command.max_memory, "Refuse jobs and meshes needing more memory (default 8G)");
    batch->add_option("--progress", batch_command.progress, "auto (bar on a terminal), bar or log");
    batch->add_option("--compression", batch_command.compression,
                      "fast (default) or small: the images' encoding, as for render");
    add_version(batch);

    try {
        app.parse(argc, argv);
    } catch (const VersionAsked&) {
        std::fputs(version_text().c_str(), stdout);
        return 0;
    } catch (const CLI::Success& e) { // --help
        return app.exit(e);
    } catch (const CLI::ParseError& e) {
        // A first word that names no subcommand reads better than CLI11's "A subcommand is
        // required".
        std::string what = e.what();
        if (argc > 1 && argv[1][0] != '-' && app.get_subcommands().empty())
            what = std::string("unknown subcommand \"") + argv[1] + "\", expected render, shade, info or batch";
        std::fprintf(stderr, "clshade: error: %s; %s\n", what.c_str(), help_hint(app).c_str());
        return 2;
    }
    try {
        if (render->parsed())
            return run_render(render_command);
        if (shade->parsed())
            return run_shade(shade_command);
        if (batch->parsed())
            return run_batch_command(batch_command);
        return run_info();
    } catch (const UsageError& e) {
        std::fprintf(stderr, "clshade: error: %s; %s\n", e.what(), help_hint(app).c_str());
        return 2;
    } catch (const InputError& e) {
        std::fprintf(stderr, "clshade: error: %s\n", e.what());
        return 2;
    } catch (const DeviceError& e) {
        std::fprintf(stderr, "clshade: device error: %s\n", e.what());
        return 3;
    } catch (const std::bad_alloc&) {
        std::fprintf(stderr, "clshade: error: out of memory (try a smaller --size or --max-memory)\n");
        return 2;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "clshade: internal error: %s\n", e.what());
        return 1;
    }
}
