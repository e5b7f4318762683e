// clshade's cache of built OpenCL programs, as the driver's own binaries.
//
// PoCL's kernel cache spares the compilation, not the work before its lookup: every
// clBuildProgram from source first runs clang's preprocessor over the whole source to
// hash it (about 70 of the 110 ms a cached build takes on a 2-core machine). A program
// made from the binary that the driver gave for the same source, options and device
// skips the preprocessor and the front end (about 30 ms). Entries live in one file
// each under DIR/programs/ (DIR: $CLSHADE_CACHE_DIR, else $XDG_CACHE_HOME/clshade, else
// ~/.cache/clshade); CLSHADE_CACHE_DIR=off turns the cache off.
//
// A file holds its whole key (driver and device versions, build options, the source)
// ahead of the binary and the binary's checksum, and is used only when that key matches
// byte for byte and the checksum the bytes: a changed kernel, option or driver never
// loads a stale binary, and a damaged file is a miss (the driver may not notice damage). Files are written to a
// temporary name and renamed, so a reader sees a whole entry or none; an entry that
// cannot be read or written is a miss, never an error (the cache only saves time).
//
// The folder keeps to 256 MiB of entries (an entry is 0.1 to 1 MB; a driver or clshade
// upgrade leaves the old ones unused): each store removes the least recently used entries
// beyond that, though never the one it stored, and temporary files a killed process left
// an hour ago. Other files in the folder are left alone.
#pragma once

#include "host/opencl/engine_layer.h"

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace clshade {

class ProgramCache {
public:
    // The folder from the environment (see above); off when it says so or when no
    // folder can be named (no HOME).
    ProgramCache();
    // A cache in `folder` holding at most `max_bytes` of entries.
    explicit ProgramCache(std::filesystem::path folder, uintmax_t max_bytes = kMaxBytes)
        : folder_(std::move(folder)), max_bytes_(max_bytes)
    {
    }

    static constexpr uintmax_t kMaxBytes = uintmax_t(256) << 20;

    bool on() const { return !folder_.empty(); }
    const std::filesystem::path& folder() const { return folder_; }

    // The key of a program: everything its binary depends on.
    static std::string key(const std::string& driver, const std::string& options, const std::string& source);

    // The binary stored under `key`, if a whole entry with exactly this key exists; the
    // entry is then the most recently used.
    std::optional<std::vector<unsigned char>> find(const std::string& key) const;
    // Stores `binary` under `key`, then trims the folder to its size; false (and nothing
    // half written) when it cannot store.
    bool store(const std::string& key, const std::vector<unsigned char>& binary) const;

    // The entry file of a key.
    std::filesystem::path entry(const std::string& key) const;

private:
    // Removes the least recently used entries other than `keep` until the entries fit in
    // max_bytes_, and stale temporary files.
    void trim(const std::filesystem::path& keep) const;

    std::filesystem::path folder_;
    uintmax_t max_bytes_ = kMaxBytes;
};

} // namespace clshade
