// The mapping assets of host/testing/mapping_assets.h in the tests' namespace, and writing
// them as files with a failed test (ADD_FAILURE) instead of an exception.
#pragma once

#include <filesystem>

#include "host/testing/mapping_assets.h"

namespace clshade::test {

using clshade::brick_colour_image;
using clshade::brick_height;
using clshade::brick_height_image;
using clshade::constant_image;
using clshade::FloatImage;
using clshade::grid_obj_text;
using clshade::holes_image;
using clshade::normal_map_from_height;

// clshade::write_image (host/testing/image_files.h); fails the test when it cannot write.
std::filesystem::path write_image(const FloatImage& image, const std::filesystem::path& file, int bits = 16);

} // namespace clshade::test
