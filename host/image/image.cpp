#include "host/image/image.h"

#include <atomic>
#include <cmath>
#include <memory>
#include <vector>

#include <unistd.h>

#include <OpenImageIO/imageio.h>

#include "host/common/errors.h"

namespace clshade {
namespace {

std::string lower_extension(const std::filesystem::path& file)
{
    std::string ext = file.extension().string();
    for (char& c : ext)
        c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return ext;
}

uint8_t to_byte(float x)
{
    float c = std::isnan(x) ? 0.0f : std::fmin(std::fmax(x, 0.0f), 1.0f);
    return static_cast<uint8_t>(std::nearbyint(c * 255.0f));
}

} // namespace

void Image::allocate(int w, int h, int s, PixelFormat f)
{
    width = w;
    height = h;
    stride = s;
    format = f;
    size_t n = static_cast<size_t>(s) * h;
    if (f == PixelFormat::Rgba8) {
        rgba8.resize(n);
        r.clear(), g.clear(), b.clear(), a.clear();
    } else {
        rgba8.clear();
        r.resize(n), g.resize(n), b.resize(n), a.resize(n);
    }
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

std::filesystem::path temporary_path_for(const std::filesystem::path& file)
{
    static std::atomic<int> counter{0};
    std::filesystem::path dir = file.parent_path();
    std::string name = "." + file.stem().string() + ".tmp-" + std::to_string(getpid()) + "-" +
                       std::to_string(counter++) + file.extension().string();
    return dir / name;
}

void commit_file(const std::filesystem::path& temporary, const std::filesystem::path& file)
{
    std::error_code ec;
    std::filesystem::rename(temporary, file, ec);
    if (ec) {
        std::filesystem::remove(temporary, ec);
        throw input_error(file.string(), ": cannot write the output (rename failed: ", ec.message(), ")");
    }
}

void write_image(const Image& image, const std::filesystem::path& file)
{
    check_output_path(file, "output");
    const bool exr = lower_extension(file) == ".exr";
    const int w = image.width, h = image.height;
    std::vector<uint8_t> bytes;
    std::vector<float> floats;
    // Interleave into what the file stores.
    if (exr) {
        floats.resize(static_cast<size_t>(w) * h * 4);
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x) {
                size_t i = image.index(x, y), o = (static_cast<size_t>(y) * w + x) * 4;
                if (image.format == PixelFormat::Float) {
                    floats[o] = image.r[i], floats[o + 1] = image.g[i];
                    floats[o + 2] = image.b[i], floats[o + 3] = image.a[i];
                } else {
                    for (int c = 0; c < 4; ++c)
                        floats[o + c] = ((image.rgba8[i] >> (8 * c)) & 0xFF) / 255.0f;
                }
            }
    } else {
        bytes.resize(static_cast<size_t>(w) * h * 4);
        for (int y = 0; y < h; ++y) {
            if (image.format == PixelFormat::Rgba8) {
                std::memcpy(&bytes[static_cast<size_t>(y) * w * 4], &image.rgba8[image.index(0, y)],
                            static_cast<size_t>(w) * 4);
                continue;
            }
            for (int x = 0; x < w; ++x) {
                size_t i = image.index(x, y), o = (static_cast<size_t>(y) * w + x) * 4;
                bytes[o] = to_byte(image.r[i]), bytes[o + 1] = to_byte(image.g[i]);
                bytes[o + 2] = to_byte(image.b[i]), bytes[o + 3] = to_byte(image.a[i]);
            }
        }
    }
    std::filesystem::path temporary = temporary_path_for(file);
    auto out = OIIO::ImageOutput::create(temporary.string());
    if (!out)
        throw input_error(file.string(), ": cannot create an image writer: ", OIIO::geterror());
    OIIO::ImageSpec spec(w, h, 4, exr ? OIIO::TypeDesc::FLOAT : OIIO::TypeDesc::UINT8);
    if (exr)
        spec.attribute("compression", "zip");
    // The values are stored as they are, as a framebuffer holds them: without this,
    // OpenImageIO's PNG writer divides colour by alpha (it assumes premultiplied data).
    spec.attribute("oiio:UnassociatedAlpha", 1);
    bool ok = out->open(temporary.string(), spec) &&
              (exr ? out->write_image(OIIO::TypeDesc::FLOAT, floats.data())
                   : out->write_image(OIIO::TypeDesc::UINT8, bytes.data()));
    std::string error = ok ? "" : out->geterror();
    ok = out->close() && ok;
    if (!ok) {
        std::error_code ec;
        std::filesystem::remove(temporary, ec);
        throw input_error(file.string(), ": cannot write the image: ", error);
    }
    commit_file(temporary, file);
}

Image read_image_float(const std::filesystem::path& file)
{
    // The stored values: without this, OpenImageIO multiplies a PNG's colour by its alpha.
    OIIO::ImageSpec config;
    config.attribute("oiio:UnassociatedAlpha", 1);
    auto in = OIIO::ImageInput::open(file.string(), &config);
    if (!in)
        throw input_error(file.string(), ": cannot read image: ", OIIO::geterror());
    const OIIO::ImageSpec& spec = in->spec();
    if (spec.width <= 0 || spec.height <= 0 || spec.nchannels <= 0)
        throw input_error(file.string(), ": image is ", spec.width, "x", spec.height, " with ",
                          spec.nchannels, " channels, expected a non-empty image");
    std::vector<float> pixels(static_cast<size_t>(spec.width) * spec.height * spec.nchannels);
    if (!in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, pixels.data()))
        throw input_error(file.string(), ": cannot read image: ", in->geterror());
    Image image;
    image.allocate(spec.width, spec.height, spec.width, PixelFormat::Float);
    const int nc = spec.nchannels;
    for (size_t i = 0; i < static_cast<size_t>(spec.width) * spec.height; ++i) {
        const float* p = &pixels[i * nc];
        float grey = p[0];
        image.r[i] = grey;
        image.g[i] = nc >= 3 ? p[1] : grey;
        image.b[i] = nc >= 3 ? p[2] : grey;
        image.a[i] = nc == 2 ? p[1] : nc >= 4 ? p[3] : 1.0f;
    }
    return image;
}

} // namespace clshade
