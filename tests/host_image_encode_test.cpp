// The encoders' channel order, read back with OpenImageIO (not clshade's own readers): a
// float image written as PNG is quantised per channel as round(clamp(c, 0, 1) * 255)
// (host/image/image.h), so (1, 0.2, 0, 1) must come back as the bytes (255, 51, 0, 255),
// and an RGBA8 image as its own bytes.
#include <algorithm>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

#include "host/image/image.h"
#include "host/image/image_encode.h"
#include "tests/test_support.h"

namespace clshade {
namespace {

std::vector<uint8_t> decode_rgba8(const std::filesystem::path& file)
{
    auto in = OIIO::ImageInput::open(file.string());
    EXPECT_TRUE(in) << file;
    if (!in)
        return {};
    const OIIO::ImageSpec& spec = in->spec();
    EXPECT_EQ(spec.nchannels, 4);
    std::vector<uint8_t> bytes(static_cast<size_t>(spec.width) * spec.height * spec.nchannels);
    EXPECT_TRUE(in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::UINT8, bytes.data()));
    return bytes;
}

TEST(ImageEncode, PngOfAFloatImageKeepsTheChannelOrder)
{
    Image im;
    im.allocate(2, 1, 2, PixelFormat::Float);
    // Pixel 0 (1, 0.2, 0, 1), pixel 1 (0, 0, 1, 1): 0.2 * 255 = 51. Alpha 1: OpenImageIO
    // reads a PNG with alpha premultiplied, which would scale the colour of a pixel with less.
    im.r[0] = 1, im.g[0] = 0.2f, im.b[0] = 0, im.a[0] = 1;
    im.r[1] = 0, im.g[1] = 0, im.b[1] = 1, im.a[1] = 1;
    const auto file = test::temp_dir() / "float.png";
    write_image(im, file);
    EXPECT_EQ(decode_rgba8(file), (std::vector<uint8_t>{255, 51, 0, 255, 0, 0, 255, 255}));
}

TEST(ImageEncode, PngOfAnRgba8ImageKeepsTheChannelOrder)
{
    Image im;
    im.allocate(1, 1, 1, PixelFormat::Rgba8);
    im.rgba8[0] = 0xFF0033FFu; // R = 0xFF in the lowest byte, G = 0x33, B = 0, A = 0xFF
    const auto file = test::temp_dir() / "rgba8.png";
    write_image(im, file);
    EXPECT_EQ(decode_rgba8(file), (std::vector<uint8_t>{255, 51, 0, 255}));
}

// Both compressions of an image with what renders hold: long runs of one background colour
// (which the fast compressor skips over), noise that does not compress, smooth gradients,
// and rows of every length class (a width that is not a multiple of 16). OpenImageIO
// (libpng, zlib) must read back every byte.
TEST(ImageEncode, PngRoundTripsRunsNoiseAndGradientsInBothCompressions)
{
    const int w = 1003, h = 211;
    Image im;
    im.allocate(w, h, w, PixelFormat::Rgba8);
    std::mt19937 random(7);
    std::vector<uint8_t> expected;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            uint32_t v = 0xFF140D0Du; // background
            if (y > 40 && y < 120 && x > 200 && x < 800)
                v = random() | 0xFF000000u; // noise (opaque: OpenImageIO premultiplies PNG alpha)
            else if (y >= 120 && y < 180)
                v = 0xFF000000u | static_cast<uint32_t>((x * 255) / w) << 8 | static_cast<uint32_t>(y); // gradient
            im.rgba8[im.index(x, y)] = v;
            for (int k = 0; k < 4; ++k)
                expected.push_back(static_cast<uint8_t>(v >> (8 * k)));
        }
    for (Compression c : {Compression::Fast, Compression::Small}) {
        const auto file = test::temp_dir() / (std::string("mixed-") + compression_name(c) + ".png");
        write_image(im, file, c);
        EXPECT_EQ(decode_rgba8(file), expected) << compression_name(c);
    }
}

// The EXR encoder (clshade's own ZIP blocks) against OpenImageIO's reader (OpenEXR): every
// float back bit for bit, in both compressions, for an image whose height is not a
// multiple of the 16-line block, with blocks that compress (a flat background) and blocks
// that do not (random bits, stored as they are), negative, huge and tiny values, and an
// RGBA8 image as value / 255.
TEST(ImageEncode, ExrRoundTripsEveryFloatInBothCompressions)
{
    const int w = 77, h = 37;
    Image im;
    im.allocate(w, h, 80, PixelFormat::Float);
    std::mt19937 random(11);
    std::uniform_real_distribution<float> any(-1e6f, 1e6f);
    std::vector<float> expected;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const size_t i = im.index(x, y);
            const bool noisy = y >= 16 && y < 32;
            im.r[i] = noisy ? any(random) : 0.05f;
            im.g[i] = noisy ? any(random) * 1e-30f : 0.05f;
            im.b[i] = noisy ? -any(random) : 0.08f;
            im.a[i] = x == 3 ? 3.0e38f : 1.0f;
            for (float v : {im.r[i], im.g[i], im.b[i], im.a[i]})
                expected.push_back(v);
        }
    for (Compression c : {Compression::Fast, Compression::Small}) {
        const auto file = test::temp_dir() / (std::string("mixed-") + compression_name(c) + ".exr");
        write_image(im, file, c);
        auto in = OIIO::ImageInput::open(file.string());
        ASSERT_TRUE(in) << file;
        const OIIO::ImageSpec& spec = in->spec();
        EXPECT_EQ(spec.width, w);
        EXPECT_EQ(spec.height, h);
        ASSERT_EQ(spec.nchannels, 4);
        EXPECT_EQ(spec.channel_name(0), "R");
        EXPECT_EQ(spec.channel_name(3), "A");
        EXPECT_EQ(spec.get_string_attribute("compression"), "zip");
        std::vector<float> back(expected.size());
        ASSERT_TRUE(in->read_image(0, 0, 0, 4, OIIO::TypeDesc::FLOAT, back.data()));
        EXPECT_EQ(back, expected) << compression_name(c);
    }
    Image bytes;
    bytes.allocate(2, 1, 2, PixelFormat::Rgba8);
    bytes.rgba8[0] = 0xFF0033FFu, bytes.rgba8[1] = 0x80000000u;
    const auto file = test::temp_dir() / "rgba8.exr";
    write_image(bytes, file);
    auto in = OIIO::ImageInput::open(file.string());
    ASSERT_TRUE(in);
    std::vector<float> back(8);
    ASSERT_TRUE(in->read_image(0, 0, 0, 4, OIIO::TypeDesc::FLOAT, back.data()));
    EXPECT_EQ(back, (std::vector<float>{1.0f, 51 / 255.0f, 0.0f, 1.0f, 0.0f, 0.0f, 0.0f, 128 / 255.0f}));
}

// The encoder keeps its threads' buffers between images: a large image, a small one and
// another large one (each image's pixels from a formula of its own) must each come back as
// themselves, over more blocks than threads (1080 lines: 68 blocks).
TEST(ImageEncode, ExrOfImagesOfDifferentSizesInTurnKeepsEachOnesPixels)
{
    const auto make = [](int w, int h, float seed) {
        Image im;
        im.allocate(w, h, w, PixelFormat::Float);
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x) {
                const size_t i = im.index(x, y);
                im.r[i] = seed + x, im.g[i] = seed - y, im.b[i] = seed * (x ^ y), im.a[i] = (x + y) % 3 ? 1.0f : 0.5f;
            }
        return im;
    };
    const Image large = make(1920, 1080, 0.25f), small = make(33, 17, 7.0f), other = make(1920, 1080, 0.5f);
    for (const Image* im : {&large, &small, &other}) {
        const auto file = test::temp_dir() / ("turn-" + std::to_string(im->width) + ".exr");
        write_image(*im, file, Compression::Fast);
        auto in = OIIO::ImageInput::open(file.string());
        ASSERT_TRUE(in) << file;
        ASSERT_EQ(in->spec().width, im->width);
        ASSERT_EQ(in->spec().height, im->height);
        std::vector<float> back(static_cast<size_t>(im->width) * im->height * 4);
        ASSERT_TRUE(in->read_image(0, 0, 0, 4, OIIO::TypeDesc::FLOAT, back.data()));
        size_t unlike = 0;
        for (int y = 0; y < im->height; ++y)
            for (int x = 0; x < im->width; ++x) {
                const size_t i = im->index(x, y), o = 4 * (static_cast<size_t>(y) * im->width + x);
                unlike += back[o] != im->r[i] || back[o + 1] != im->g[i] || back[o + 2] != im->b[i] ||
                          back[o + 3] != im->a[i];
            }
        EXPECT_EQ(unlike, 0u) << im->width << "x" << im->height;
    }
}

// Image::allocate: new planes are 0 (zeroed over the cores, in 2 MiB blocks: a size that
// does not end on a block), a plane of the same size keeps its values, and a new size
// zeroes again, also a smaller one, which reuses the memory that held the old values.
TEST(ImageAllocate, NewPlanesAreZeroAndAPlaneOfTheSameSizeKeepsItsValues)
{
    Image im;
    const int w = 1000, h = 700; // 2.8 MB a plane
    im.allocate(w, h, w, PixelFormat::Float);
    const auto count_nonzero = [](const PlaneVector<float>& p) {
        return std::count_if(p.begin(), p.end(), [](float v) { return v != 0.0f; });
    };
    for (const PlaneVector<float>* p : {&im.r, &im.g, &im.b, &im.a}) {
        ASSERT_EQ(p->size(), static_cast<size_t>(w) * h);
        EXPECT_EQ(count_nonzero(*p), 0);
    }
    EXPECT_TRUE(im.rgba8.empty());
    std::fill(im.r.begin(), im.r.end(), 2.0f);
    im.allocate(w, h, w, PixelFormat::Float);
    EXPECT_EQ(count_nonzero(im.r), static_cast<long>(w) * h);
    im.allocate(w - 1, h, w - 1, PixelFormat::Float);
    ASSERT_EQ(im.r.size(), static_cast<size_t>(w - 1) * h);
    EXPECT_EQ(count_nonzero(im.r), 0);
    im.allocate(w, h, w, PixelFormat::Rgba8);
    EXPECT_TRUE(im.r.empty());
    EXPECT_EQ(std::count(im.rgba8.begin(), im.rgba8.end(), 0u), static_cast<long>(w) * h);
}

} // namespace
} // namespace clshade
