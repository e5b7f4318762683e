#include "host/image/image.h"

#include <chrono>
#include <cmath>
#include <memory>
#include <vector>


#include "host/common/errors.h"
#include "host/common/file_names.h"
#include "host/common/output_files.h"
#include "host/common/parallel_fill.h"
#include "host/image/image_encode.h"
#include "host/image/oiio_module.h"

namespace clshade {
namespace {

} // namespace

PixelFormat output_format(const std::filesystem::path& file)
{
    return lower_extension(file) == ".exr" ? PixelFormat::Float : PixelFormat::Rgba8;
}

void Image::allocate(int w, int h, int s, PixelFormat f)
{
    const size_t n = static_cast<size_t>(s) * h;
    // New planes are zeroed over the cores (a 1080p float image is 33 MB of first touches).
    std::vector<FillRange> fresh;
    const auto size = [n, &fresh](auto& plane) {
        if (plane.size() != n) {
            plane = {}; // emptied first: a growing resize copies nothing
            plane.resize(n);
            fresh.push_back({plane.data(), n * sizeof(plane[0]), 0});
        }
    };
    try {
        if (f == PixelFormat::Rgba8) {
            size(rgba8);
            r.clear(), g.clear(), b.clear(), a.clear();
        } else {
            rgba8.clear();
            size(r), size(g), size(b), size(a);
        }
        fill_in_parallel(fresh);
    } catch (...) {
        // No plane is left sized but unwritten, to be taken later for one whose values hold.
        rgba8.clear(), r.clear(), g.clear(), b.clear(), a.clear();
        width = height = stride = 0;
        throw;
    }
    width = w;
    height = h;
    stride = s;
    format = f;
}

void check_output_path(const std::filesystem::path& file, const char* option)
{
    std::string ext = lower_extension(file);
    if (ext != ".png" && ext != ".exr")
        throw input_error(option, ": got \"", file.string(), "\", expected a file name ending in .png or .exr");
    std::filesystem::path dir = file.parent_path().empty() ? "." : file.parent_path();
    std::error_code ec;
    if (!std::filesystem::is_directory(dir, ec))
        throw input_error(option, ": \"", file.string(), "\": the folder \"", dir.string(),
                          "\" does not exist");
}

void write_image(const Image& image, const std::filesystem::path& file)
{
    write_image(image, file, Compression::Fast);
}

void write_image(const Image& image, const std::filesystem::path& file, Compression compression,
                 ImageWriteTimes* times)
{
    check_output_path(file, "output");
    const std::filesystem::path temporary = temporary_path_for(file);
    try {
        write_image_file(image, temporary, file.string(), compression, times);
    } catch (...) {
        discard_temporary(temporary);
        throw;
    }
    commit_file(temporary, file);
}

void write_image_file(const Image& image, const std::filesystem::path& temporary, const std::string& name,
                      Compression compression, ImageWriteTimes* times)
{
    const bool exr = lower_extension(temporary) == ".exr";
    const auto start = std::chrono::steady_clock::now();
    const EncodedFile bytes = exr ? encode_exr(image, compression) : encode_png(image, compression);
    const auto encoded = std::chrono::steady_clock::now();
    write_file_bytes(bytes, temporary, name);
    if (times) {
        using Ms = std::chrono::duration<double, std::milli>;
        times->encode_ms = Ms(encoded - start).count();
        times->write_ms = Ms(std::chrono::steady_clock::now() - encoded).count();
    }
}

Image read_image_float(const std::filesystem::path& file)
{
    ImageFile pixels;
    const ImageReadResult read = oiio_module(file.string() + ": reading the image")
                                     .read_image(file.string(), ReadAs::Float, [&](const ImageFile& spec) {
        if (spec.width <= 0 || spec.height <= 0 || spec.channels <= 0)
            throw input_error(file.string(), ": image is ", spec.width, "x", spec.height, " with ",
                              spec.channels, " channels, expected a non-empty image");
    }, pixels);
    if (read.status != ImageReadResult::Ok)
        throw input_error(file.string(), ": cannot read image: ", read.error);
    const int w = pixels.width, h = pixels.height;
    Image image;
    image.allocate(w, h, w, PixelFormat::Float);
    const int nc = pixels.channels;
    for (size_t i = 0; i < static_cast<size_t>(w) * h; ++i) {
        const float* p = &pixels.floats[i * nc];
        float grey = p[0];
        image.r[i] = grey;
        image.g[i] = nc >= 3 ? p[1] : grey;
        image.b[i] = nc >= 3 ? p[2] : grey;
        image.a[i] = nc == 2 ? p[1] : nc >= 4 ? p[3] : 1.0f;
    }
    return image;
}

} // namespace clshade
