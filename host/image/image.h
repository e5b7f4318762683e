// Shaded images and how they are written to disk.
#pragma once

#include <cstdint>
#include <filesystem>

#include "host/common/aligned.h"

namespace clshade {

enum class PixelFormat { Rgba8, Float };

// An image as the shading kernels write it: rows of `stride` pixels, row 0 at the top.
// Rgba8: one uint32 per pixel, R in the lowest byte, round(clamp(c, 0, 1) * 255).
// Float: four planes r, g, b, a, unclamped.
struct Image {
    int width = 0;
    int height = 0;
    int stride = 0;
    PixelFormat format = PixelFormat::Rgba8;
    PlaneVector<uint32_t> rgba8;
    PlaneVector<float> r, g, b, a;

    size_t index(int x, int y) const { return static_cast<size_t>(y) * stride + x; }
    // Sizes the format's planes to stride * height elements and empties the others. A plane
    // whose element count changes is all 0; one that had that count keeps its values (a
    // recycled image: the shaders write every pixel). On a throw the image is left empty.
    void allocate(int width, int height, int stride, PixelFormat format);
};

// Writes `image` to `file`: .png stores 8-bit RGBA (a float image is quantised as the
// RGBA8 path does), .exr stores 32-bit float RGBA (an RGBA8 image as value/255). The data
// goes to a temporary file beside it that is renamed into place, so the output is whole
// or absent. Throws InputError for an unknown extension or a failed write.
void write_image(const Image& image, const std::filesystem::path& file);

enum class Compression; // host/image/image_encode.h: fast (the default) or small files

// What writing an image took: encoding it in memory, and writing the file.
struct ImageWriteTimes {
    double encode_ms = 0, write_ms = 0;
};

// write_image with a compression setting, and optionally its times.
void write_image(const Image& image, const std::filesystem::path& file, Compression compression,
                 ImageWriteTimes* times = nullptr);

// Encodes `image` into `temporary` itself, a temporary file the caller renames into place
// (host/common/output_files.h); the format follows its extension. `name` is the output as
// the user named it, for messages. Throws InputError when the file cannot be written.
void write_image_file(const Image& image, const std::filesystem::path& temporary, const std::string& name,
                      Compression compression, ImageWriteTimes* times = nullptr);

// The format an output file stores: Float for .exr, Rgba8 otherwise (.png).
PixelFormat output_format(const std::filesystem::path& file);

// The extension check write_image does, for refusing bad output names before any work.
void check_output_path(const std::filesystem::path& file, const char* option);

// Reads an image file (any format OpenImageIO reads, through host/image/oiio_module.h) as float RGBA planes, row 0 at the
// top; grey and RGB expand as OpenGL does (alpha 1). Throws InputError.
Image read_image_float(const std::filesystem::path& file);

} // namespace clshade
