// The OpenCL sources under kernels/, embedded into the binary at build time.
#pragma once

#include "host/opencl/engine_layer.h"

#include <string>
#include <string_view>

namespace clshade {

// The text of one file under kernels/ ("shade_pixels.cl", "shading_model.h"), exactly as
// it was when clshade was built; empty when there is no such file. Generated.
std::string_view embedded_kernel_file(std::string_view name);

// The kernel file `name` ready for clBuildProgram: each line `#include "x.h"` is replaced
// by that header's text between #line markers, so that the compiler's messages name
// kernels/FILE:LINE. When the environment variable CLSHADE_KERNEL_DIR names a folder, the
// files are read from there instead (edit-and-rerun without rebuilding).
std::string kernel_program_source(std::string_view name);

} // namespace clshade
