// The texture cache (host/texture/texture_cache.h) on its own: a second load of an unchanged
// file comes from the cache with the same texels; an edited file (same size, same time
// stamps) is a miss; a damaged entry is a miss that is rebuilt; float images keep their
// floats; a cache that is off never hits. Expected texels are the ones written.
#include <gtest/gtest.h>

#include <sys/stat.h>
#include <utime.h>

#include <OpenImageIO/imageio.h>

#include "host/texture/texture_cache.h"
#include "tests/test_support.h"

namespace clshade {
namespace {

namespace fs = std::filesystem;

// A 3x2 RGB PNG whose channels are value, value + 1, ... from the top-left texel on.
fs::path write_numbered_png(const fs::path& file, uint8_t value)
{
    std::vector<uint8_t> data;
    for (int i = 0; i < 3 * 2 * 3; ++i)
        data.push_back(static_cast<uint8_t>(value + i));
    test::write_png(file, 3, 2, 3, data);
    return file;
}

// A 1x1 RGB float EXR.
void write_float_exr(const fs::path& file, const std::vector<float>& rgb)
{
    auto out = OIIO::ImageOutput::create(file.string());
    ASSERT_TRUE(out);
    ASSERT_TRUE(out->open(file.string(), OIIO::ImageSpec(1, 1, 3, OIIO::TypeDesc::FLOAT)));
    ASSERT_TRUE(out->write_image(OIIO::TypeDesc::FLOAT, rgb.data()));
    ASSERT_TRUE(out->close());
}

TextureImage load(const fs::path& file, const TextureCache& cache, bool* hit)
{
    return load_texture_cached(file, "test", cache, hit);
}

TEST(TextureCache, ASecondLoadComesFromTheCacheWithTheSameTexels)
{
    const fs::path dir = test::temp_dir();
    const TextureCache cache(dir / "cache");
    const fs::path png = write_numbered_png(dir / "t.png", 10);
    bool hit = true;
    const TextureImage first = load(png, cache, &hit);
    EXPECT_FALSE(hit);
    const TextureImage second = load(png, cache, &hit);
    EXPECT_TRUE(hit);
    EXPECT_EQ(second.width, 3);
    EXPECT_EQ(second.height, 2);
    EXPECT_TRUE(second.eight_bit);
    EXPECT_EQ(second.rgba8, first.rgba8);
    // The file's top-left texel (10, 11, 12; alpha 255) is texel 3: row 0 is the image's bottom.
    EXPECT_EQ(second.rgba8[3], 0xFF0C0B0Au);
}

TEST(TextureCache, AnEditedFileIsAMissWhateverItsTimeStamps)
{
    const fs::path dir = test::temp_dir();
    const TextureCache cache(dir / "cache");
    const fs::path png = write_numbered_png(dir / "t.png", 10);
    struct stat before {};
    ASSERT_EQ(stat(png.c_str(), &before), 0);
    bool hit = false;
    load(png, cache, &hit);
    write_numbered_png(png, 50); // the same size: only the bytes differ
    const utimbuf times{before.st_atime, before.st_mtime};
    ASSERT_EQ(utime(png.c_str(), &times), 0);
    const TextureImage edited = load(png, cache, &hit);
    EXPECT_FALSE(hit);
    EXPECT_EQ(edited.rgba8[3], 0xFF343332u); // 50, 51, 52
}

TEST(TextureCache, ADamagedEntryIsAMissAndIsRebuilt)
{
    const fs::path dir = test::temp_dir();
    const TextureCache cache(dir / "cache");
    const fs::path png = write_numbered_png(dir / "t.png", 10);
    bool hit = false;
    const TextureImage first = load(png, cache, &hit);
    std::vector<fs::path> entries;
    for (const auto& e : fs::directory_iterator(dir / "cache"))
        entries.push_back(e.path());
    ASSERT_EQ(entries.size(), 1u);
    for (const bool truncate : {true, false}) {
        std::string bytes = test::read_file(entries[0]);
        if (truncate)
            bytes.resize(bytes.size() - 5); // a killed writer would leave no such file; a disk might
        else
            bytes.back() ^= 1; // one texel bit flipped by hand
        test::write_file(entries[0], bytes);
        const TextureImage again = load(png, cache, &hit);
        EXPECT_FALSE(hit) << (truncate ? "truncated" : "edited");
        EXPECT_EQ(again.rgba8, first.rgba8);
        load(png, cache, &hit);
        EXPECT_TRUE(hit) << "rebuilt";
    }
}

TEST(TextureCache, FloatImagesKeepTheirFloatsAndAnOffCacheNeverHits)
{
    const fs::path dir = test::temp_dir();
    const TextureCache cache(dir / "cache");
    const fs::path exr = dir / "t.exr";
    write_float_exr(exr, {2.5f, -0.25f, 0.125f});
    bool hit = false;
    load(exr, cache, &hit);
    const TextureImage cached = load(exr, cache, &hit);
    EXPECT_TRUE(hit);
    EXPECT_FALSE(cached.eight_bit);
    EXPECT_EQ(cached.rgba, (std::vector<float>{2.5f, -0.25f, 0.125f, 1}));
    const TextureCache off{fs::path()};
    load(exr, off, &hit);
    load(exr, off, &hit);
    EXPECT_FALSE(hit);
}

} // namespace
} // namespace clshade
