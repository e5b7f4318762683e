#include "host/texture/texture_cache.h"

#include <cstring>
#include <fstream>
#include <vector>

#include <isa-l/crc64.h>

namespace clshade {
namespace {

// An entry's value: the texels (rgba8's words or rgba's floats), then this trailer, so that
// an 8-bit image's texels are read straight into its rgba8 and the trailer dropped.
struct EntryTrailer {
    uint32_t width, height, eight_bit, bytes_per_texel;
};
static_assert(sizeof(EntryTrailer) == 4 * sizeof(uint32_t), "the trailer is four words");

} // namespace

TextureCache::TextureCache()
{
    if (const std::filesystem::path root = cache_root(); !root.empty())
        files_ = FileCache(root / "textures", kMagic, kMaxBytes);
}

std::optional<std::string> TextureCache::key(const std::filesystem::path& file)
{
    std::error_code ec;
    const std::filesystem::path absolute = std::filesystem::absolute(file, ec);
    std::ifstream in(file, std::ios::binary);
    if (ec || !in)
        return std::nullopt;
    std::vector<char> chunk(size_t(1) << 20);
    uint64_t crc = 0, size = 0;
    while (in.read(chunk.data(), static_cast<std::streamsize>(chunk.size())) || in.gcount() > 0) {
        crc = crc64_ecma_refl(crc, reinterpret_cast<const unsigned char*>(chunk.data()), static_cast<uint64_t>(in.gcount()));
        size += static_cast<uint64_t>(in.gcount());
    }
    if (in.bad())
        return std::nullopt;
    return "file: " + absolute.string() + "\nbytes: " + std::to_string(size) + "\ncrc64: " + std::to_string(crc) + "\n";
}

std::optional<TextureImage> TextureCache::find(const std::string& key) const
{
    std::vector<uint32_t> words;
    if (!files_.find_into(key, [&words](size_t bytes) -> unsigned char* {
            if (bytes % 4 != 0 || bytes < sizeof(EntryTrailer))
                return nullptr;
            words.resize(bytes / 4);
            return reinterpret_cast<unsigned char*>(words.data());
        }))
        return std::nullopt;
    EntryTrailer h;
    std::memcpy(&h, words.data() + words.size() - 4, sizeof h);
    words.resize(words.size() - 4);
    const uint64_t texels = uint64_t(h.width) * h.height;
    const uint32_t per_texel = h.eight_bit ? 4 : 16;
    if (h.width == 0 || h.height == 0 || h.width > kMaxTextureSide || h.height > kMaxTextureSide ||
        h.bytes_per_texel != per_texel || words.size() * 4 != texels * per_texel)
        return std::nullopt;
    TextureImage t;
    t.width = static_cast<int>(h.width);
    t.height = static_cast<int>(h.height);
    t.eight_bit = h.eight_bit != 0;
    if (t.eight_bit) {
        t.rgba8 = std::move(words);
    } else {
        t.rgba.resize(texels * 4);
        std::memcpy(t.rgba.data(), words.data(), texels * 16);
    }
    return t;
}

bool TextureCache::store(const std::string& key, const TextureImage& image) const
{
    // Images made in memory with float texels but eight_bit are not what load_texture gives.
    const bool bytes = !image.rgba8.empty();
    if (image.eight_bit != bytes)
        return false;
    const EntryTrailer h{static_cast<uint32_t>(image.width), static_cast<uint32_t>(image.height), bytes ? 1u : 0u,
                         bytes ? 4u : 16u};
    const FileCache::Part texels = bytes ? FileCache::Part{image.rgba8.data(), image.rgba8.size() * 4}
                                         : FileCache::Part{image.rgba.data(), image.rgba.size() * sizeof(float)};
    return files_.store(key, {texels, {&h, sizeof h}});
}

TextureImage load_texture_cached(const std::filesystem::path& file, const std::string& who, const TextureCache& cache,
                                 bool* from_cache)
{
    *from_cache = false;
    const std::optional<std::string> key = cache.on() ? TextureCache::key(file) : std::nullopt;
    if (key) {
        if (std::optional<TextureImage> hit = cache.find(*key)) {
            *from_cache = true;
            return std::move(*hit);
        }
    }
    TextureImage image = load_texture(file, who);
    if (key)
        cache.store(*key, image);
    return image;
}

} // namespace clshade
