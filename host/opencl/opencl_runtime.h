// The OpenCL platform, device, context and queue clshade runs on, and a cache of built
// programs keyed by source and build options (each kernel variant is built once).
#pragma once

#include "host/opencl/engine_layer.h"
#include "host/opencl/device_options.h"
#include "host/opencl/program_cache.h"

#define CL_HPP_ENABLE_EXCEPTIONS
#define CL_HPP_MINIMUM_OPENCL_VERSION 120
#define CL_HPP_TARGET_OPENCL_VERSION 120
#include <CL/opencl.hpp>

#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace clshade {

struct DeviceInfo {
    int index = 0; // clshade's device number (--device N)
    std::string platform;
    std::string name;
    std::string type; // "GPU", "CPU", "accelerator"
    std::string version;
    bool fp64 = false;
    cl::Device device;
};

// Every OpenCL device of every platform, numbered in order. Empty when there is no
// platform (no ICD installed).
std::vector<DeviceInfo> list_devices();

// Each OpenCL platform as "NAME, VERSION" (CL_PLATFORM_NAME, CL_PLATFORM_VERSION), without
// opening its devices. Empty when there is none.
std::vector<std::string> list_platforms();

// The device clshade uses when none is asked for: the first GPU, else the first device.
// `why` receives one line saying so.
int default_device(const std::vector<DeviceInfo>& devices, std::string* why = nullptr);

// The driver settings clshade chooses where the user has not set them, as environment
// variables the driver reads: PoCL's POCL_WORK_GROUP_SPECIALIZATION=0. PoCL otherwise
// compiles each program twice, once for any local size (the binary the program cache
// keeps) and again at the first launch for that launch's local size; each work-item of
// the shading kernels shades a chunk of pixels on its own, so the second build makes them
// no faster (bench/README.md) and costs 0.8 s of a cold start (the demo scene: 3.70 s
// with it, 2.61 s without). OpenClRuntime's
// constructor calls it; call it earlier where other threads may read the environment.
void apply_driver_settings();

// The name of an OpenCL error code ("CL_OUT_OF_RESOURCES").
const char* cl_error_name(cl_int code);

class OpenClRuntime {
public:
    // Opens device `index` (-1: the default device). Throws DeviceError when there is no
    // OpenCL platform (naming the Debian package to install) or no such device.
    explicit OpenClRuntime(int index = -1);

    const DeviceInfo& device() const { return info_; }
    cl::Context& context() { return context_; }
    cl::CommandQueue& queue() { return queue_; }

    // The kernel `kernel` of kernels/`file` built with `options` and device_options().
    // The program is built on first use and cached; a failed build throws DeviceError
    // carrying the build log.
    cl::Kernel kernel(const std::string& file, const std::string& kernel,
                      const std::string& options);

    // Called when a program is built from source (clshade's program cache lacks it): with
    // ms < 0 before the build, then with the build's milliseconds; `file` is the kernel
    // file. For a user's feedback (a first compile takes seconds); may be left empty.
    void set_compile_observer(std::function<void(const std::string& file, double ms)> observer)
    {
        compile_observer_ = std::move(observer);
    }

    // What this device adds to every program's options (host/opencl/device_options.h):
    // "" on PoCL, " -DCLS_NO_VECTOR_REDUCE" on Oclgrind.
    const std::string& device_options() const { return options_.build; }

    // A read-only buffer of `bytes` at `data`, which must stay valid and unchanged until
    // the commands that read it have finished: the host memory used in place (no copy on
    // a CPU device), or a copy where the device asks for one (DeviceOptions::copy_inputs).
    cl::Buffer input_buffer(const void* data, size_t bytes);

    // Milliseconds spent building programs so far, and how many were built.
    double build_ms() const { return build_ms_; }
    int builds() const { return builds_; }
    // Of those builds, how many the driver compiled and how many it took from its own
    // kernel cache, where that can be told (host/opencl/driver_cache.h; else neither counts).
    int builds_compiled() const { return compiled_; }
    int builds_from_driver_cache() const { return cache_hits_; }
    // Of those builds, how many were made from clshade's program cache (the driver's own
    // binary of an earlier build: host/opencl/program_cache.h).
    int builds_from_program_cache() const { return binary_hits_; }

private:
    // The program of `cache_key` from the program cache, or nothing (no entry, or a
    // binary the driver refuses).
    std::optional<cl::Program> from_binary(const std::string& cache_key, const std::string& options);
    // Stores the program's binary in the program cache, when the cache is on and the
    // driver gives one.
    void keep_binary(const cl::Program& program, const std::string& cache_key);
    // The program built from source; throws DeviceError with the build log.
    cl::Program from_source(const std::string& file, const std::string& source, const std::string& options);

    DeviceInfo info_;
    DeviceOptions options_;
    std::string driver_; // platform, device, versions: the program cache's key
    ProgramCache program_cache_;
    cl::Context context_;
    cl::CommandQueue queue_;
    std::map<std::string, cl::Program> programs_;
    std::function<void(const std::string&, double)> compile_observer_;
    double build_ms_ = 0;
    int builds_ = 0;
    int compiled_ = 0, cache_hits_ = 0, binary_hits_ = 0;
};

// Device time of a finished command, in ms, from its profiling event (the queue profiles).
double event_ms(const cl::Event& event);

// Runs an OpenCL call and turns a cl::Error into a DeviceError that says what failed.
template <typename Call>
auto cl_call(const char* what, Call call) -> decltype(call());

} // namespace clshade

#include "host/common/errors.h"

namespace clshade {

template <typename Call>
auto cl_call(const char* what, Call call) -> decltype(call())
{
    try {
        return call();
    } catch (const cl::Error& e) {
        throw DeviceError(std::string("OpenCL: ") + what + ": " + e.what() + " failed with " +
                          cl_error_name(e.err()));
    }
}

} // namespace clshade
