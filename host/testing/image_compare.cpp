#include "host/testing/image_compare.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "host/common/errors.h"
#include "host/image/oiio_module.h"

namespace clshade {
namespace {

std::vector<uint8_t> read_rgba8(const std::filesystem::path& file, int& width, int& height)
{
    // Straight (unassociated) alpha, as written: PNG colours must not be premultiplied.
    ImageFile pixels;
    const ImageReadResult read =
        oiio_module(file.string() + ": reading the image").read_image(file.string(), ReadAs::Bytes, nullptr, pixels);
    if (read.status != ImageReadResult::Ok)
        throw input_error(file.string(), ": cannot read image: ", read.error);
    width = pixels.width;
    height = pixels.height;
    const std::vector<uint8_t>& raw = pixels.bytes;
    std::vector<uint8_t> rgba(static_cast<size_t>(width) * height * 4, 255);
    for (size_t i = 0; i < static_cast<size_t>(width) * height; ++i)
        for (int c = 0; c < std::min(pixels.channels, 4); ++c)
            rgba[4 * i + c] = raw[i * pixels.channels + c];
    return rgba;
}

} // namespace

std::string ImageAgreement::summary() const
{
    char text[512];
    std::snprintf(text, sizeof text,
                  "%dx%d: covered %zu / %zu, both %zu; within tolerance %.4f %% of both; max channel "
                  "difference %d/255, mean %.4f/255; coverage differs on %zu pixels (%.4f %% of covered)",
                  width, height, covered_a, covered_b, covered_both, 100.0 * fraction_within(),
                  max_difference, mean_difference, coverage_mismatch, 100.0 * fraction_coverage_mismatch());
    return text;
}

ImageAgreement compare_rgba8_files(const std::filesystem::path& a, const std::filesystem::path& b,
                                   uint32_t background, int tolerance)
{
    int wa = 0, ha = 0, wb = 0, hb = 0;
    std::vector<uint8_t> pa = read_rgba8(a, wa, ha), pb = read_rgba8(b, wb, hb);
    if (wa != wb || ha != hb)
        throw input_error(b.string(), ": image is ", wb, "x", hb, ", expected ", wa, "x", ha, " like ",
                          a.string());
    ImageAgreement r;
    r.width = wa, r.height = ha;
    double sum = 0;
    for (size_t i = 0; i < static_cast<size_t>(wa) * ha; ++i) {
        bool ca = false, cb = false;
        for (int c = 0; c < 4; ++c) {
            uint8_t bg = (background >> (8 * c)) & 0xFF;
            ca = ca || pa[4 * i + c] != bg;
            cb = cb || pb[4 * i + c] != bg;
        }
        r.covered_a += ca, r.covered_b += cb;
        if (ca != cb) {
            ++r.coverage_mismatch;
            continue;
        }
        if (!ca)
            continue;
        ++r.covered_both;
        int worst = 0;
        for (int c = 0; c < 4; ++c) {
            int d = std::abs(int(pa[4 * i + c]) - int(pb[4 * i + c]));
            worst = std::max(worst, d);
            sum += d;
        }
        r.max_difference = std::max(r.max_difference, worst);
        r.within_tolerance += worst <= tolerance;
    }
    r.mean_difference = r.covered_both ? sum / (4.0 * r.covered_both) : 0;
    return r;
}

} // namespace clshade
