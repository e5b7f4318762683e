// Shared helpers for the tests: meshes made in code (spheres: host/testing/shapes.h make_uv_sphere),
// scenes, the OpenCL runtime, files.
#pragma once

#include <filesystem>
#include <string>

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

// Runs a shell command line; returns its exit status and puts stdout+stderr in *output.
int run_command(const std::string& command, std::string* output = nullptr);

// The clshade executable built with the tests, and the source tree.
inline const char* clshade_binary() { return CLSHADE_BINARY; }
inline std::filesystem::path source_dir() { return CLSHADE_SOURCE_DIR; }
// The independent OpenGL (Mesa llvmpipe) renderer bench/glref; empty when not built.
inline std::string glref_binary() { return CLSHADE_GLREF_BINARY; }

} // namespace clshade::test
