// A folder of cache entries, one file each, shared by every process of a user: clshade's
// program cache (host/opencl/program_cache.h) and texture cache (host/texture/texture.h).
//
// The caches live under one folder, cache_root(): $CLSHADE_CACHE_DIR, else
// $XDG_CACHE_HOME/clshade, else ~/.cache/clshade; CLSHADE_CACHE_DIR=off turns them off.
//
// A file holds its whole key ahead of the value and the value's checksum (CRC-64), and is
// used only when that key matches byte for byte and the checksum the bytes: a changed
// input never loads a stale value, and a damaged or truncated file is a miss. Files are
// written to a temporary name and renamed, so a reader sees a whole entry or none; an entry
// that cannot be read or written is a miss, never an error (a cache only saves time).
//
// A folder keeps to its size: each store removes the least recently used entries beyond
// it, though never the one it stored, and temporary files a killed process left an hour
// ago. Other files in the folder are left alone.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace clshade {

// The folder the caches live in (see above); empty when they are off or no folder can be
// named (no HOME).
std::filesystem::path cache_root();

class FileCache {
public:
    FileCache() = default; // off
    // Entries in `folder`, their files starting with the line `magic` (a format and its
    // version), at most `max_bytes` of them. An empty folder is a cache that is off.
    FileCache(std::filesystem::path folder, std::string magic, uintmax_t max_bytes)
        : folder_(std::move(folder)), magic_(std::move(magic)), max_bytes_(max_bytes)
    {
    }

    bool on() const { return !folder_.empty(); }
    const std::filesystem::path& folder() const { return folder_; }

    // The value stored under `key`, if a whole entry with exactly this key exists; the
    // entry is then the most recently used.
    std::optional<std::vector<unsigned char>> find(const std::string& key) const;
    // find, reading the value straight into the memory place(bytes) gives (at least `bytes`
    // long, or null to refuse a value of that size): false on a miss, whose memory may
    // then hold part of a value.
    bool find_into(const std::string& key, const std::function<unsigned char*(size_t bytes)>& place) const;
    // Stores the value made of `parts` (written one after the other) under `key`, then
    // trims the folder to its size; false (and nothing half written) when it cannot store.
    struct Part {
        const void* data;
        size_t bytes;
    };
    bool store(const std::string& key, const std::vector<Part>& parts) const;

    // The entry file of a key.
    std::filesystem::path entry(const std::string& key) const;

private:
    // Removes the least recently used entries other than `keep` until the entries fit in
    // max_bytes_, and stale temporary files.
    void trim(const std::filesystem::path& keep) const;

    std::filesystem::path folder_;
    std::string magic_;
    uintmax_t max_bytes_ = 0;
};

} // namespace clshade
