// Whether the OpenCL driver compiled a program or took it from its own cache.
//
// PoCL keeps every program it compiles in a kernel cache folder, one entry folder per
// program (TOP/XX/HASH/program.bc, TOP being $POCL_CACHE_DIR, else
// $XDG_CACHE_HOME/pocl/kcache, else ~/.cache/pocl/kcache), and takes a program from there
// when the same source, options and device come again (about 70 ms instead of seconds).
// A build that adds an entry folder compiled; one that adds none was a cache hit. A PoCL
// process building at the same moment can add an entry too, which makes a hit read as
// compiled (never the other way round). Other drivers: unknown.
#pragma once

#include <filesystem>
#include <optional>
#include <set>
#include <string>

namespace clshade {

class DriverCacheProbe {
public:
    // `platform`: the OpenCL platform's name; the probe is active for PoCL only, with its
    // cache on (POCL_KERNEL_CACHE not 0).
    explicit DriverCacheProbe(const std::string& platform);

    bool known() const { return !top_.empty(); }
    // The entry folders now ("XX/HASH").
    std::set<std::string> entries() const;

private:
    std::filesystem::path top_;
};

// What the program builds of a render did: "reused" (none: built earlier in this
// process), "program_cache" (every build was made from clshade's program cache,
// host/opencl/program_cache.h), "driver_cache" (every build was taken from a cache, at
// least one from PoCL's), "compiled" (at least one was compiled), "built" (built, the
// driver's cache unknown).
std::string kernel_cache_state(int builds, int compiled, int driver_hits, int program_hits);

// The summary line's words for a state.
const char* kernel_cache_words(const std::string& state);

} // namespace clshade
