// Writing generated images (host/testing/mapping_assets.h) as files, for the tests and the
// tools. Apart from clshade_testing because it links OpenImageIO directly (the clshade
// libraries reach it through its module only, see host/image/oiio_module.h).
#pragma once

#include <filesystem>

#include "host/testing/mapping_assets.h"

namespace clshade {

// Writes `image` with OpenImageIO: a .exr as 32-bit float, a .png as 16 bits (`bits` 16) or 8
// bits (`bits` 8), values clamped to [0, 1] and rounded. Returns the path; throws InputError
// naming the file when it cannot.
std::filesystem::path write_image(const FloatImage& image, const std::filesystem::path& file, int bits = 16);

} // namespace clshade
