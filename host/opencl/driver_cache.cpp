#include "host/opencl/driver_cache.h"

#include <cstdlib>
#include <cstring>

namespace clshade {

DriverCacheProbe::DriverCacheProbe(const std::string& platform)
{
    if (platform.find("Portable Computing Language") == std::string::npos)
        return;
    if (const char* on = std::getenv("POCL_KERNEL_CACHE"); on && std::strcmp(on, "0") == 0)
        return;
    if (const char* dir = std::getenv("POCL_CACHE_DIR"); dir && *dir)
        top_ = dir;
    else if (const char* xdg = std::getenv("XDG_CACHE_HOME"); xdg && *xdg)
        top_ = std::filesystem::path(xdg) / "pocl" / "kcache";
    else if (const char* home = std::getenv("HOME"); home && *home)
        top_ = std::filesystem::path(home) / ".cache" / "pocl" / "kcache";
}

std::set<std::string> DriverCacheProbe::entries() const
{
    std::set<std::string> out;
    std::error_code ec;
    for (auto top = std::filesystem::directory_iterator(top_, ec); !ec && top != std::filesystem::directory_iterator();
         top.increment(ec)) {
        if (!top->is_directory(ec))
            continue;
        std::error_code inner;
        for (auto e = std::filesystem::directory_iterator(top->path(), inner);
             !inner && e != std::filesystem::directory_iterator(); e.increment(inner))
            out.insert(top->path().filename().string() + "/" + e->path().filename().string());
    }
    return out;
}

std::string kernel_cache_state(int builds, int compiled, int driver_hits, int program_hits)
{
    if (builds == 0)
        return "reused";
    if (compiled > 0)
        return "compiled";
    if (program_hits == builds)
        return "program_cache";
    if (driver_hits + program_hits == builds)
        return "driver_cache";
    return "built";
}

const char* kernel_cache_words(const std::string& state)
{
    if (state == "reused")
        return "warm: already built in this process";
    if (state == "compiled")
        return "cold: compiled in this run";
    if (state == "program_cache")
        return "clshade's program cache: the driver's binary loaded, not compiled";
    if (state == "driver_cache")
        return "PoCL's kernel cache: loaded, not compiled";
    return "built in this run; the driver's cache unknown";
}

} // namespace clshade
