// Decoded textures kept on disk, so that a later render reads the texels instead of
// decoding the image again (PNG decoding is most of a textured scene's wait).
//
// Entries live under cache_root()/textures/ by the rules of host/common/file_cache.h
// (whole entries, checksums, the least recently used removed beyond 1 GiB). The key is the
// image file's absolute path, its size and the CRC-64 of its bytes: an edited file is a miss
// whatever its time stamps say, and a truncated or edited entry is a miss that is rebuilt.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>

#include "host/common/file_cache.h"
#include "host/texture/texture.h"

namespace clshade {

class TextureCache {
public:
    // The folder from the environment (cache_root()/textures); off when the caches are.
    TextureCache();
    // A cache in `folder` holding at most `max_bytes` of entries.
    explicit TextureCache(std::filesystem::path folder, uintmax_t max_bytes = kMaxBytes)
        : files_(std::move(folder), kMagic, max_bytes)
    {
    }

    static constexpr uintmax_t kMaxBytes = uintmax_t(1) << 30;
    static constexpr const char* kMagic = "clshade texture 2";

    bool on() const { return files_.on(); }

    // The key of an image file (see above), or nothing when it cannot be read (then
    // load_texture reports why).
    static std::optional<std::string> key(const std::filesystem::path& file);

    // The texture stored under `key`, as load_texture gave it.
    std::optional<TextureImage> find(const std::string& key) const;
    // Stores `image` under `key`; false when it cannot (the cache only saves time).
    bool store(const std::string& key, const TextureImage& image) const;

private:
    FileCache files_;
};

// load_texture through `cache`: the cached texels when the file is unchanged, else the file
// decoded and stored. *from_cache says which.
TextureImage load_texture_cached(const std::filesystem::path& file, const std::string& who, const TextureCache& cache,
                                 bool* from_cache);

} // namespace clshade
