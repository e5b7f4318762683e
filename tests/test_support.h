// Shared helpers for the tests: meshes made in code (spheres: host/testing/shapes.h make_uv_sphere),
// scenes, the OpenCL runtime, files.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "host/mesh/mesh.h"
#include "host/testing/shapes.h"
#include "host/opencl/opencl_runtime.h"
#include "host/scene/scene.h"

namespace clshade::test {

// A quad of two triangles in the plane z = 0 spanning [x0, x1] x [y0, y1], normal +Z,
// uv (0,0) at (x0, y0) and (1,1) at (x1, y1); tessellated into n x n cells.
Mesh make_quad(float x0, float y0, float x1, float y1, int n = 1);

// A fresh empty folder under the system temp folder, named after the current test.
std::filesystem::path temp_dir();

// One runtime for the whole test process (opening a device and building kernels is slow).
OpenClRuntime& runtime();

// Writes text to a file (creating folders) and returns its path.
std::filesystem::path write_file(const std::filesystem::path& file, const std::string& text);

// A file's bytes; empty when it cannot be read.
std::string read_file(const std::filesystem::path& file);

// A JSON file's value (a clshade --stats file, a manifest); throws when it is not JSON.
nlohmann::json read_json(const std::filesystem::path& file);

// Writes w x h pixels of `channels` 8-bit values each (first row at the top) as an image
// file through OpenImageIO, in the format its extension names; fails the test if it cannot.
void write_png(const std::filesystem::path& file, int w, int h, int channels, const std::vector<uint8_t>& data);

// Runs a shell command line; returns its exit status and puts stdout+stderr in *output.
int run_command(const std::string& command, std::string* output = nullptr);

// The clshade executable built with the tests, and the source tree.
inline const char* clshade_binary() { return CLSHADE_BINARY; }

// Runs `clshade ARGS` in the folder `work` with the environment assignments `env`
// ("NAME=value ..."); returns its exit status and puts stdout and stderr in *output.
int clshade_in(const std::filesystem::path& work, const std::string& args, std::string* output = nullptr,
               const std::string& env = "");
// `clshade ARGS` run in folder `work` with the environment assignments `env`: its exit
// status, and its stdout and stderr apart (stderr captured outside `work`, so that the
// folder holds only what clshade wrote).
struct CliStreams {
    int code = -1;
    std::string out, err;
};
CliStreams clshade_streams(const std::filesystem::path& work, const std::string& args, const std::string& env = "");

// A folder "work" in temp_dir() holding scene.json: the shipped cow (meshes/spot.obj) at
// 32x24 on a transparent black background, with the default light and material.
std::filesystem::path tiny_spot_work();

// `clshade ARGUMENTS` run from the current folder: its exit status and its stdout + stderr.
struct CliRun {
    int status;
    std::string output;
};
CliRun run_clshade(const std::string& arguments);

// The message of the InputError that `f` throws, or "(no error)" when it throws none.
std::string input_error_of(const std::function<void()>& f);

// The message of the InputError that loading mesh `file` throws, or "(no error)".
std::string mesh_load_error(const std::filesystem::path& file);

// The scene in JSON `text`, read as the file /scenes/scene.json.
Scene parse_scene_text(const std::string& text);

// The message of the InputError that reading scene `doc` as /s/scene.json throws, or "(no error)".
std::string scene_error(const nlohmann::json& doc);

// A scene document of one object (m.obj) and the materials `materials_json` (JSON objects
// separated by commas).
nlohmann::json scene_with_materials(const std::string& materials_json);

// An 8-bit RGBA image file's pixels as stored (alpha not multiplied in), top row first, four
// values a pixel; fails the test when the file cannot be read (then empty) or has not 4
// channels.
struct Rgba8Pixels {
    int width = 0, height = 0;
    std::vector<uint8_t> data;
    const uint8_t* at(int x, int y) const { return &data[(static_cast<size_t>(y) * width + x) * 4]; }
};
Rgba8Pixels read_rgba8(const std::filesystem::path& file);

// The share of pixels whose coverage (drawn or background) may differ from llvmpipe's in the
// OpenGL agreement tests: edge pixels where the two rasterizers' rounding differs.
constexpr double kMaxCoverageMismatch = 0.005;

inline std::filesystem::path source_dir() { return CLSHADE_SOURCE_DIR; }
// The independent OpenGL (Mesa llvmpipe) renderer bench/glref; empty when not built.
inline std::string glref_binary() { return CLSHADE_GLREF_BINARY; }

} // namespace clshade::test
