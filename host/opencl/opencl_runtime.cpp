#include "host/opencl/opencl_runtime.h"

#include <algorithm>
#include <chrono>
#include <set>

#include <stdlib.h> // setenv
#include <unistd.h> // environ

#include "host/opencl/driver_cache.h"
#include "host/opencl/kernel_sources.h"
#include "host/opencl/program_cache.h"

namespace clshade {

const char* cl_error_name(cl_int code)
{
    switch (code) {
#define CLS_NAME(c) \
    case c: return #c;
        CLS_NAME(CL_DEVICE_NOT_FOUND) CLS_NAME(CL_DEVICE_NOT_AVAILABLE)
        CLS_NAME(CL_COMPILER_NOT_AVAILABLE) CLS_NAME(CL_MEM_OBJECT_ALLOCATION_FAILURE)
        CLS_NAME(CL_OUT_OF_RESOURCES) CLS_NAME(CL_OUT_OF_HOST_MEMORY)
        CLS_NAME(CL_BUILD_PROGRAM_FAILURE) CLS_NAME(CL_INVALID_VALUE)
        CLS_NAME(CL_INVALID_PLATFORM) CLS_NAME(CL_INVALID_DEVICE) CLS_NAME(CL_INVALID_CONTEXT)
        CLS_NAME(CL_INVALID_MEM_OBJECT) CLS_NAME(CL_INVALID_BUILD_OPTIONS)
        CLS_NAME(CL_INVALID_PROGRAM) CLS_NAME(CL_INVALID_KERNEL_NAME)
        CLS_NAME(CL_INVALID_KERNEL_ARGS) CLS_NAME(CL_INVALID_ARG_INDEX)
        CLS_NAME(CL_INVALID_ARG_VALUE) CLS_NAME(CL_INVALID_ARG_SIZE)
        CLS_NAME(CL_INVALID_WORK_GROUP_SIZE) CLS_NAME(CL_INVALID_WORK_ITEM_SIZE)
        CLS_NAME(CL_INVALID_GLOBAL_WORK_SIZE) CLS_NAME(CL_INVALID_BUFFER_SIZE)
        CLS_NAME(CL_INVALID_HOST_PTR) CLS_NAME(CL_INVALID_COMMAND_QUEUE)
        CLS_NAME(CL_INVALID_OPERATION) CLS_NAME(CL_PLATFORM_NOT_FOUND_KHR)
#undef CLS_NAME
    default: return "an OpenCL error";
    }
}

std::vector<std::string> list_platforms()
{
    std::vector<std::string> out;
    std::vector<cl::Platform> platforms;
    try {
        cl::Platform::get(&platforms);
        for (auto& platform : platforms)
            out.push_back(platform.getInfo<CL_PLATFORM_NAME>() + ", " + platform.getInfo<CL_PLATFORM_VERSION>());
    } catch (const cl::Error&) {
        // no ICD or no platform: what was found so far
    }
    return out;
}

std::vector<DeviceInfo> list_devices()
{
    std::vector<DeviceInfo> out;
    std::vector<cl::Platform> platforms;
    try {
        cl::Platform::get(&platforms);
    } catch (const cl::Error&) {
        return out; // no ICD or no platform: the caller explains
    }
    for (auto& platform : platforms) {
        std::vector<cl::Device> devices;
        try {
            platform.getDevices(CL_DEVICE_TYPE_ALL, &devices);
        } catch (const cl::Error&) {
            continue;
        }
        for (auto& device : devices) {
            DeviceInfo info;
            info.index = static_cast<int>(out.size());
            info.platform = platform.getInfo<CL_PLATFORM_NAME>();
            info.name = device.getInfo<CL_DEVICE_NAME>();
            cl_device_type type = device.getInfo<CL_DEVICE_TYPE>();
            info.type = (type & CL_DEVICE_TYPE_GPU)   ? "GPU"
                        : (type & CL_DEVICE_TYPE_CPU) ? "CPU"
                                                      : "accelerator";
            info.version = device.getInfo<CL_DEVICE_VERSION>();
            info.fp64 = device.getInfo<CL_DEVICE_EXTENSIONS>().find("cl_khr_fp64") !=
                        std::string::npos;
            info.device = device;
            out.push_back(info);
        }
    }
    return out;
}

int default_device(const std::vector<DeviceInfo>& devices, std::string* why)
{
    for (const auto& d : devices)
        if (d.type == "GPU") {
            if (why)
                *why = "the first GPU";
            return d.index;
        }
    if (why)
        *why = "no GPU found, so the first device";
    return devices.empty() ? -1 : 0;
}

namespace {

// PoCL's environment variables that can change what it compiles (POCL_EXTRA_BUILD_FLAGS,
// POCL_WORK_GROUP_METHOD, ...), as "NAME=value" lines, for the program cache's key: all of
// them but the cache's own folder and switch. Extra ones only cost a miss.
std::string driver_environment()
{
    std::vector<std::string> found;
    for (char** e = environ; e && *e; ++e) {
        const std::string entry = *e;
        if (entry.rfind("POCL_", 0) == 0 && entry.rfind("POCL_CACHE_DIR=", 0) != 0 &&
            entry.rfind("POCL_KERNEL_CACHE=", 0) != 0)
            found.push_back(entry);
    }
    std::sort(found.begin(), found.end());
    std::string out;
    for (const std::string& f : found)
        out += " | " + f;
    return out;
}

} // namespace

void apply_driver_settings()
{
    setenv("POCL_WORK_GROUP_SPECIALIZATION", "0", /*overwrite=*/0);
}

OpenClRuntime::OpenClRuntime(int index)
{
    apply_driver_settings();
    std::vector<DeviceInfo> devices = list_devices();
    if (devices.empty())
        throw DeviceError("no OpenCL platform found: install one, e.g. `apt-get install "
                          "pocl-opencl-icd` (PoCL, OpenCL on the CPU)");
    if (index < 0)
        index = default_device(devices);
    if (index >= static_cast<int>(devices.size()))
        throw usage_error("--device: got \"", index, "\", expected a device number from 0 to ",
                          devices.size() - 1, " (see `clshade info`)");
    info_ = devices[index];
    options_ = clshade::device_options(info_.platform);
    const cl::Platform platform(info_.device.getInfo<CL_DEVICE_PLATFORM>());
    driver_ = info_.platform + " | " + platform.getInfo<CL_PLATFORM_VERSION>() + " | " + info_.name + " | " +
              info_.device.getInfo<CL_DEVICE_VERSION>() + " | " + info_.device.getInfo<CL_DRIVER_VERSION>() +
              driver_environment();
    cl_call("creating a context", [&] { context_ = cl::Context(info_.device); return 0; });
    cl_call("creating a command queue", [&] {
        queue_ = cl::CommandQueue(context_, info_.device, CL_QUEUE_PROFILING_ENABLE);
        return 0;
    });
}

cl::Kernel OpenClRuntime::kernel(const std::string& file, const std::string& kernel,
                                 const std::string& variant_options)
{
    const std::string options = variant_options + options_.build;
    std::string key = file + "\n" + options;
    auto it = programs_.find(key);
    if (it == programs_.end()) {
        auto start = std::chrono::steady_clock::now();
        const std::string source = kernel_program_source(file);
        const std::string cache_key = ProgramCache::key(driver_, options, source);
        std::optional<cl::Program> program = from_binary(cache_key, options);
        if (program) {
            ++binary_hits_;
        } else {
            if (compile_observer_)
                compile_observer_(file, -1);
            const auto compile_start = std::chrono::steady_clock::now();
            program = from_source(file, source, options);
            keep_binary(*program, cache_key);
            if (compile_observer_)
                compile_observer_(file, std::chrono::duration<double, std::milli>(
                                            std::chrono::steady_clock::now() - compile_start).count());
        }
        build_ms_ += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() -
                                                                start).count();
        ++builds_;
        it = programs_.emplace(key, *program).first;
    }
    return cl_call("creating a kernel", [&] { return cl::Kernel(it->second, kernel.c_str()); });
}

cl::Buffer OpenClRuntime::input_buffer(const void* data, size_t bytes)
{
    const cl_mem_flags host = options_.copy_inputs ? CL_MEM_COPY_HOST_PTR : CL_MEM_USE_HOST_PTR;
    return cl::Buffer(context_, CL_MEM_READ_ONLY | host, bytes, const_cast<void*>(data));
}

std::optional<cl::Program> OpenClRuntime::from_binary(const std::string& cache_key, const std::string& options)
{
    std::optional<std::vector<unsigned char>> binary = program_cache_.find(cache_key);
    if (!binary)
        return std::nullopt;
    try {
        cl::Program program(context_, {info_.device}, cl::Program::Binaries{*binary});
        program.build({info_.device}, options.c_str());
        return program;
    } catch (const cl::Error&) {
        return std::nullopt; // a binary this driver no longer takes: build from source
    }
}

void OpenClRuntime::keep_binary(const cl::Program& program, const std::string& cache_key)
{
    if (!program_cache_.on())
        return; // asking for the binary costs PoCL a compilation for any work-group size
    try {
        const std::vector<std::vector<unsigned char>> binaries = program.getInfo<CL_PROGRAM_BINARIES>();
        if (binaries.size() == 1)
            program_cache_.store(cache_key, binaries[0]);
    } catch (const cl::Error&) {
        // A driver that gives no binary: the next process builds from source again.
    }
}

cl::Program OpenClRuntime::from_source(const std::string& file, const std::string& source, const std::string& options)
{
    const DriverCacheProbe probe(info_.platform);
    const std::set<std::string> before = probe.known() ? probe.entries() : std::set<std::string>{};
    cl::Program program(context_, source);
    try {
        program.build({info_.device}, options.c_str());
    } catch (const cl::Error& e) {
        std::string log;
        try {
            log = program.getBuildInfo<CL_PROGRAM_BUILD_LOG>(info_.device);
        } catch (const cl::Error&) {
        }
        throw DeviceError("OpenCL: building kernels/" + file + " with options \"" + options +
                          "\" failed (" + cl_error_name(e.err()) + "); build log:\n" + log);
    }
    if (probe.known()) {
        const std::set<std::string> after = probe.entries();
        bool added = false;
        for (const std::string& e : after)
            added = added || !before.count(e);
        ++(added ? compiled_ : cache_hits_);
    }
    return program;
}

double event_ms(const cl::Event& event)
{
    const cl_ulong start = event.getProfilingInfo<CL_PROFILING_COMMAND_START>();
    const cl_ulong end = event.getProfilingInfo<CL_PROFILING_COMMAND_END>();
    return static_cast<double>(end - start) * 1e-6;
}

} // namespace clshade
