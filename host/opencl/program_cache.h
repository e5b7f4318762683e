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
#pragma once

#include "host/opencl/engine_layer.h"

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
    explicit ProgramCache(std::filesystem::path folder) : folder_(std::move(folder)) {}

    bool on() const { return !folder_.empty(); }
    const std::filesystem::path& folder() const { return folder_; }

    // The key of a program: everything its binary depends on.
    static std::string key(const std::string& driver, const std::string& options, const std::string& source);

    // The binary stored under `key`, if a whole entry with exactly this key exists.
    std::optional<std::vector<unsigned char>> find(const std::string& key) const;
    // Stores `binary` under `key`; false (and nothing half written) when it cannot.
    bool store(const std::string& key, const std::vector<unsigned char>& binary) const;

    // The entry file of a key.
    std::filesystem::path entry(const std::string& key) const;

private:
    std::filesystem::path folder_;
};

} // namespace clshade
