// What the fuzz targets share: the input as a file with a given extension (the loaders
// take paths), and the rule that bad input must end in InputError and nothing else.
#pragma once

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <string>

#include <unistd.h>

namespace clshade::fuzz {

// Writes the input to one file per process and extension under the temp folder, and
// returns its path (rewritten by every call).
inline std::filesystem::path input_file(const uint8_t* data, size_t size, const std::string& extension)
{
    static const std::filesystem::path dir = [] {
        auto d = std::filesystem::temp_directory_path() / ("clshade-fuzz-" + std::to_string(getpid()));
        std::filesystem::create_directories(d);
        return d;
    }();
    const std::filesystem::path file = dir / ("input" + extension);
    std::FILE* out = std::fopen(file.c_str(), "wb");
    if (out == nullptr)
        __builtin_trap();
    if (size > 0 && std::fwrite(data, 1, size, out) != size)
        __builtin_trap();
    std::fclose(out);
    return file;
}

// The memory bound the targets pass to the loaders: well under libFuzzer's -rss_limit_mb,
// so that a loader that honours it can never be reported for running out of memory.
inline constexpr size_t kMaxBytes = size_t(256) << 20;

} // namespace clshade::fuzz
