#include "host/testing/image_files.h"

#include <algorithm>

#include <OpenImageIO/imageio.h>

#include "host/common/errors.h"

namespace clshade {

std::filesystem::path write_image(const FloatImage& image, const std::filesystem::path& file, int bits)
{
    const bool exr = file.extension() == ".exr";
    const OIIO::TypeDesc type = exr ? OIIO::TypeDesc::FLOAT : bits == 8 ? OIIO::TypeDesc::UINT8 : OIIO::TypeDesc::UINT16;
    auto out = OIIO::ImageOutput::create(file.string());
    if (!out)
        throw input_error(file.string(), ": cannot write the image: ", OIIO::geterror());
    std::vector<float> values = image.values;
    if (!exr)
        for (float& v : values)
            v = std::clamp(v, 0.0f, 1.0f);
    OIIO::ImageSpec spec(image.width, image.height, image.channels, type);
    if (!out->open(file.string(), spec) || !out->write_image(OIIO::TypeDesc::FLOAT, values.data()) || !out->close())
        throw input_error(file.string(), ": cannot write the image: ", out->geterror());
    return file;
}

} // namespace clshade
