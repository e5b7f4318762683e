// The difference of two renders of one G-buffer (per-pixel against per-vertex shading):
// error figures over the covered pixels, and a heat map with a colour-scale legend.
#pragma once

#include <cstddef>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "host/gbuffer/gbuffer.h"
#include "host/image/image.h"

namespace clshade {

// Figures over the R, G and B channels of the covered pixels, of the colours as displayed
// (clamped to [0, 1]; an RGBA8 image counts as value / 255).
struct ImageDiff {
    int width = 0, height = 0, stride = 0;
    size_t pixels = 0;          // covered pixels compared
    double rmse = 0;            // over the 3 channels of every compared pixel
    double max_abs = 0;         // largest |a - b| over the channels
    double psnr_db = 0;         // 20 log10(1 / rmse); infinite when rmse is 0
    double frac_over_1_255 = 0; // fraction of compared pixels with max over RGB > 1/255
    double frac_over_8_255 = 0; // ... > 8/255
    int worst_x = -1, worst_y = -1;
    std::vector<float> per_pixel; // max over RGB of |a - b|, stride layout; -1 where not compared
};

// Compares `a` and `b` (same size and stride as `coverage`) on the pixels `coverage` covers.
ImageDiff diff_images(const Image& a, const Image& b, const GBuffer& coverage);

// The heat map of diff.per_pixel as an RGBA8 image: covered pixels on a perceptually
// uniform colour scale (viridis) from 0 to a power of two at or above max_abs (in 1/255),
// square-root spaced so that small differences stay visible beside large ones, uncovered
// pixels white, and below the picture a legend band (a gradient bar with tick labels in
// units of 1/255, drawn with a built-in bitmap font, so no font files are needed). The
// image is therefore taller than the render: width x (height + band).
Image diff_heatmap(const ImageDiff& diff);

// rmse, max_abs, psnr_db, frac_over_1_255, frac_over_8_255, pixels, worst.
nlohmann::json to_json(const ImageDiff& diff);

} // namespace clshade
