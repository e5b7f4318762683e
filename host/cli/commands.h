// clshade's subcommands, as the command line (host/cli/main.cpp) gives them their options.
// Each returns the process's exit code and throws InputError (exit 2) or DeviceError (3).
#pragma once

#include <string>
#include <vector>

namespace clshade {

// The options render and shade share.
struct CommonOptions {
    std::string output;      // -o: .png or .exr
    std::string stats;       // --stats: a JSON file, or "-" for standard output
    bool reference = false;  // --reference
    std::string device;      // --device N, empty for the default device
    std::string precision;   // precise, fast or double; empty keeps the scene's
    std::string max_memory = "8G";
    std::string mode;        // render only: pixel, vertex or compare (overrides shading.mode)
    std::string compression = "fast"; // host/image/image_encode.h
    std::vector<std::string> set;     // --set KEY=VALUE overrides of the scene (host/scene/scene_overrides.h)
    bool verbose = false;    // progress lines on standard error even when it is not a terminal
    bool strict = false;     // --strict: the scene's warnings are errors (host/scene/warnings.h)
};

struct RenderCommand {
    std::string scene, size, gbuffer_out;
    CommonOptions common;
};

struct ShadeCommand {
    std::string gbuffer, scene;
    CommonOptions common;
};

struct BatchCommand {
    std::string jobs, out_dir, shard, max_memory = "8G", progress = "auto", compression = "fast";
    bool jobs_from_stdin = false, reference = false, status = false, strict = false;
    std::string device;
};

int run_render(const RenderCommand& command);
int run_shade(const ShadeCommand& command);
int run_info();
int run_batch_command(const BatchCommand& command);

// The text of --version: clshade's version and git description, and each OpenCL platform's
// name and version.
std::string version_text();

// --device's number: -1 for "" (the default device), else a whole number >= 0; throws
// InputError naming `option` otherwise.
int parse_device(const std::string& text, const char* option);

} // namespace clshade
