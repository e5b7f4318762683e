// clshade's cache of built OpenCL programs, as the driver's own binaries.
//
// PoCL's kernel cache spares the compilation, not the work before its lookup: every
// clBuildProgram from source first runs clang's preprocessor over the whole source to
// hash it (about 70 of the 110 ms a cached build takes on a 2-core machine). A program
// made from the binary that the driver gave for the same source, options and device
// skips the preprocessor and the front end (about 30 ms). Entries live in one file
// each under cache_root()/programs/ (host/common/file_cache.h).
//
// An entry holds the program's whole key (driver and device versions, build options, the
// source), so a changed kernel, option or driver never loads a stale binary; the folder's
// rules (checksums, whole files, trimming to 256 MiB: an entry is 0.1 to 1 MB, and a driver
// or clshade upgrade leaves the old ones unused) are host/common/file_cache.h's.
#pragma once

#include "host/opencl/engine_layer.h"

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "host/common/file_cache.h"

namespace clshade {

class ProgramCache {
public:
    // The folder from the environment (cache_root()/programs); off when the caches are.
    ProgramCache();
    // A cache in `folder` holding at most `max_bytes` of entries.
    explicit ProgramCache(std::filesystem::path folder, uintmax_t max_bytes = kMaxBytes)
        : files_(std::move(folder), kMagic, max_bytes)
    {
    }

    static constexpr uintmax_t kMaxBytes = uintmax_t(256) << 20;
    static constexpr const char* kMagic = "clshade program 2";

    bool on() const { return files_.on(); }
    const std::filesystem::path& folder() const { return files_.folder(); }

    // The key of a program: everything its binary depends on.
    static std::string key(const std::string& driver, const std::string& options, const std::string& source);

    // The binary stored under `key`, if a whole entry with exactly this key exists; the
    // entry is then the most recently used.
    std::optional<std::vector<unsigned char>> find(const std::string& key) const { return files_.find(key); }
    // Stores `binary` under `key`, then trims the folder to its size; false (and nothing
    // half written) when it cannot store.
    bool store(const std::string& key, const std::vector<unsigned char>& binary) const
    {
        return files_.store(key, {{binary.data(), binary.size()}});
    }

    // The entry file of a key.
    std::filesystem::path entry(const std::string& key) const { return files_.entry(key); }

private:
    FileCache files_;
};

} // namespace clshade
