#include "host/opencl/program_cache.h"

namespace clshade {

ProgramCache::ProgramCache()
{
    if (const std::filesystem::path root = cache_root(); !root.empty())
        files_ = FileCache(root / "programs", kMagic, kMaxBytes);
}

std::string ProgramCache::key(const std::string& driver, const std::string& options, const std::string& source)
{
    std::string k;
    k.reserve(driver.size() + options.size() + source.size() + 64);
    k += "driver: " + driver + "\noptions: " + options + "\nsource bytes: " + std::to_string(source.size()) + "\n";
    k += source;
    return k;
}

} // namespace clshade
