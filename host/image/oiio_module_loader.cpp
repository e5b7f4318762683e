// Finds and loads libclshade_oiio.so on first use (host/image/oiio_module.h).
#include "host/image/oiio_module.h"

#include <cstdlib>
#include <mutex>

#include <dlfcn.h>

#include "host/common/errors.h"
#include "host/common/output_files.h"
#include "host/image/image.h"

#ifndef CLSHADE_OIIO_MODULE_BUILD_PATH
#define CLSHADE_OIIO_MODULE_BUILD_PATH ""
#endif
#ifndef CLSHADE_BUILD_DIR
#define CLSHADE_BUILD_DIR ""
#endif
#ifndef CLSHADE_OIIO_MODULE_INSTALL_DIR
#define CLSHADE_OIIO_MODULE_INSTALL_DIR "../lib/clshade"
#endif

namespace clshade {
namespace {

constexpr const char* kModuleName = "libclshade_oiio.so";

// Whether the file `file` (a resolved path) lies inside the folder `dir`.
bool inside(const std::filesystem::path& file, const std::filesystem::path& dir)
{
    std::error_code ec;
    const std::filesystem::path real_dir = std::filesystem::weakly_canonical(dir, ec);
    if (ec)
        return false;
    const std::filesystem::path rel = file.lexically_relative(real_dir);
    return !rel.empty() && *rel.begin() != "..";
}

// The candidates in order: $CLSHADE_OIIO_MODULE alone when set, else beside the
// executable, then where `cmake --install` puts it relative to the executable
// (PREFIX/bin/clshade loads PREFIX/lib/clshade/libclshade_oiio.so), then, only for an
// executable inside the build folder (the tests, benchmarks, tools), the build's module:
// an installed or copied clshade never depends on the build folder it came from.
std::vector<std::string> candidates()
{
    std::vector<std::string> out;
    if (const char* env = std::getenv("CLSHADE_OIIO_MODULE"); env && *env)
        return {env};
    std::error_code ec;
    const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
    if (ec)
        return out;
    out.push_back((exe.parent_path() / kModuleName).string());
    out.push_back((exe.parent_path() / CLSHADE_OIIO_MODULE_INSTALL_DIR / kModuleName).lexically_normal().string());
    if (*CLSHADE_OIIO_MODULE_BUILD_PATH && *CLSHADE_BUILD_DIR && inside(exe, CLSHADE_BUILD_DIR))
        out.emplace_back(CLSHADE_OIIO_MODULE_BUILD_PATH);
    return out;
}

struct Loaded {
    const OiioModule* module = nullptr;
    std::string error; // why it could not be loaded
};

Loaded load()
{
    Loaded result;
    std::string tried;
    for (const std::string& file : candidates()) {
        std::error_code ec;
        if (!std::filesystem::is_regular_file(file, ec)) {
            tried += (tried.empty() ? "" : ", ") + file + " (absent)";
            continue;
        }
        void* handle = dlopen(file.c_str(), RTLD_NOW | RTLD_LOCAL);
        if (!handle) {
            const char* why = dlerror();
            tried += (tried.empty() ? "" : ", ") + file + " (" + (why ? why : "dlopen failed") + ")";
            continue;
        }
        using Entry = const OiioModule* (*)();
        auto entry = reinterpret_cast<Entry>(dlsym(handle, "clshade_oiio_module"));
        const OiioModule* module = entry ? entry() : nullptr;
        if (!module || module->abi != OiioModule::kAbi) {
            tried += (tried.empty() ? "" : ", ") + file + " (not this clshade's module)";
            dlclose(handle);
            continue;
        }
        result.module = module; // kept loaded for the process's life
        return result;
    }
    result.error = "cannot load " + std::string(kModuleName) + ", clshade's OpenImageIO module; tried " + tried +
                   " (reinstall clshade or set CLSHADE_OIIO_MODULE)";
    return result;
}

} // namespace

const OiioModule& oiio_module(const std::string& why)
{
    static std::once_flag once;
    static Loaded loaded;
    std::call_once(once, [] { loaded = load(); });
    if (!loaded.module)
        throw input_error(why, ": ", loaded.error);
    return *loaded.module;
}

// host/gbuffer.h's EXR files, through the module.
void write_gbuffer_exr(const GBuffer& g, const std::filesystem::path& file)
{
    const OiioModule& oiio = oiio_module(file.string() + ": writing the G-buffer");
    std::filesystem::path temporary = temporary_path_for(file);
    oiio.write_gbuffer_exr(g, temporary, file);
    commit_file(temporary, file);
}

GBuffer read_gbuffer_exr(const std::filesystem::path& file, size_t max_bytes)
{
    return oiio_module(file.string() + ": reading the G-buffer").read_gbuffer_exr(file, max_bytes);
}

} // namespace clshade
