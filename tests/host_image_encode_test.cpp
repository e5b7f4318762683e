// The encoders' channel order, read back with OpenImageIO (not clshade's own readers): a
// float image written as PNG is quantised per channel as round(clamp(c, 0, 1) * 255)
// (host/image/image.h), so (1, 0.2, 0, 1) must come back as the bytes (255, 51, 0, 255),
// and an RGBA8 image as its own bytes.
#include <cstdint>
#include <vector>

#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

#include "host/image/image.h"
#include "tests/test_support.h"

namespace clshade {
namespace {

std::vector<uint8_t> read_rgba8(const std::filesystem::path& file)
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
    EXPECT_EQ(read_rgba8(file), (std::vector<uint8_t>{255, 51, 0, 255, 0, 0, 255, 255}));
}

TEST(ImageEncode, PngOfAnRgba8ImageKeepsTheChannelOrder)
{
    Image im;
    im.allocate(1, 1, 1, PixelFormat::Rgba8);
    im.rgba8[0] = 0xFF0033FFu; // R = 0xFF in the lowest byte, G = 0x33, B = 0, A = 0xFF
    const auto file = test::temp_dir() / "rgba8.png";
    write_image(im, file);
    EXPECT_EQ(read_rgba8(file), (std::vector<uint8_t>{255, 51, 0, 255}));
}

} // namespace
} // namespace clshade
