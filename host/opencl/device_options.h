// What clshade changes for a device: the build options it adds to every kernel variant's
// (constructs the device's compiler cannot take, and the stricter warnings the tests ask
// for), and how the host hands it input buffers.
//
// Oclgrind (an OpenCL device simulator that checks every memory access, uninitialised
// values and data races; docs/oclgrind.md) compiles kernels with its own Clang and runs
// them in an interpreter. Its 21.10 release (Debian 12):
// - cannot run llvm.vector.reduce.*, which Clang's __builtin_reduce_or and
//   __builtin_reduce_and (the kernels' cls_any and cls_all) become: the program builds,
//   but none of its kernels can be created (CL_INVALID_KERNEL_NAME). On that platform
//   the kernels are built with CLS_NO_VECTOR_REDUCE, which selects OpenCL's any() and
//   all(); PoCL keeps the reductions (one mask test a call instead of one a lane);
// - marks the memory of a CL_MEM_USE_HOST_PTR buffer as never written, so that with
//   --uninitialized every value a kernel reads from one is reported; a
//   CL_MEM_COPY_HOST_PTR buffer's it marks as written. On that platform the inputs are
//   copies (copy_inputs); elsewhere they are host memory used in place (no copy on a CPU).
//
// CLSHADE_KERNEL_WARNINGS=strict (the tests set it) builds every program with -Werror,
// the strictest warning option PoCL 3.1 accepts (it refuses -Wall, -Wextra and every other
// -W option, also through POCL_EXTRA_BUILD_FLAGS), and CLS_STRICT_WARNINGS, with which
// kernels/diagnostics.h turns Clang's warning groups beyond its defaults on, as errors.
#pragma once

#include "host/opencl/engine_layer.h"

#include <string>

namespace clshade {

struct DeviceOptions {
    // Added to every program's build options, each with a leading space; "" on PoCL
    // without CLSHADE_KERNEL_WARNINGS.
    std::string build;
    // Input buffers are copies of host memory (CL_MEM_COPY_HOST_PTR), not used in place.
    bool copy_inputs = false;
};

// The options for a device of platform `platform` (its CL_PLATFORM_NAME). Throws
// InputError naming CLSHADE_KERNEL_WARNINGS when it holds anything but "strict" or "".
DeviceOptions device_options(const std::string& platform);

// Whether `platform` is Oclgrind's.
bool is_oclgrind(const std::string& platform);

} // namespace clshade
