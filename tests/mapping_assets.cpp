#include "tests/mapping_assets.h"

#include <stdexcept>

#include <gtest/gtest.h>

#include "host/testing/image_files.h"

namespace clshade::test {

std::filesystem::path write_image(const FloatImage& image, const std::filesystem::path& file, int bits)
{
    try {
        return clshade::write_image(image, file, bits);
    } catch (const std::exception& e) {
        ADD_FAILURE() << e.what();
        return file;
    }
}

} // namespace clshade::test
