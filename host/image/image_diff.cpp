#include "host/image/image_diff.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

#include <nlohmann/json.hpp>

#include "host/common/errors.h"

namespace clshade {
namespace {

float channel(const Image& im, size_t i, int c)
{
    if (im.format == PixelFormat::Rgba8)
        return static_cast<float>((im.rgba8[i] >> (8 * c)) & 0xFF) / 255.0f;
    const float v = (c == 0 ? im.r : c == 1 ? im.g : im.b)[i];
    return std::isnan(v) ? 0.0f : std::fmin(std::fmax(v, 0.0f), 1.0f);
}

// A 5x7 bitmap font: each glyph is 7 rows of 5 bits, the leftmost pixel in bit 4.
struct Glyph {
    char c;
    uint8_t rows[7];
};
constexpr Glyph kFont[] = {
    {'0', {0x0E, 0x11, 0x13, 0x15, 0x19, 0x11, 0x0E}}, {'1', {0x04, 0x0C, 0x04, 0x04, 0x04, 0x04, 0x0E}},
    {'2', {0x0E, 0x11, 0x01, 0x02, 0x04, 0x08, 0x1F}}, {'3', {0x1F, 0x02, 0x04, 0x02, 0x01, 0x11, 0x0E}},
    {'4', {0x02, 0x06, 0x0A, 0x12, 0x1F, 0x02, 0x02}}, {'5', {0x1F, 0x10, 0x1E, 0x01, 0x01, 0x11, 0x0E}},
    {'6', {0x06, 0x08, 0x10, 0x1E, 0x11, 0x11, 0x0E}}, {'7', {0x1F, 0x01, 0x02, 0x04, 0x08, 0x08, 0x08}},
    {'8', {0x0E, 0x11, 0x11, 0x0E, 0x11, 0x11, 0x0E}}, {'9', {0x0E, 0x11, 0x11, 0x0F, 0x01, 0x02, 0x0C}},
    {'.', {0x00, 0x00, 0x00, 0x00, 0x00, 0x0C, 0x0C}}, {'-', {0x00, 0x00, 0x00, 0x1F, 0x00, 0x00, 0x00}},
    {'|', {0x04, 0x04, 0x04, 0x04, 0x04, 0x04, 0x04}}, {'/', {0x01, 0x02, 0x02, 0x04, 0x08, 0x08, 0x10}},
    {',', {0x00, 0x00, 0x00, 0x00, 0x0C, 0x04, 0x08}}, {':', {0x00, 0x0C, 0x0C, 0x00, 0x0C, 0x0C, 0x00}},
    {'(', {0x02, 0x04, 0x08, 0x08, 0x08, 0x04, 0x02}}, {')', {0x08, 0x04, 0x02, 0x02, 0x02, 0x04, 0x08}},
    {'=', {0x00, 0x00, 0x1F, 0x00, 0x1F, 0x00, 0x00}}, {'+', {0x00, 0x04, 0x04, 0x1F, 0x04, 0x04, 0x00}},
    {'%', {0x18, 0x19, 0x02, 0x04, 0x08, 0x13, 0x03}}, {'>', {0x08, 0x04, 0x02, 0x01, 0x02, 0x04, 0x08}},
    {'A', {0x0E, 0x11, 0x11, 0x1F, 0x11, 0x11, 0x11}}, {'B', {0x1E, 0x11, 0x11, 0x1E, 0x11, 0x11, 0x1E}},
    {'C', {0x0E, 0x11, 0x10, 0x10, 0x10, 0x11, 0x0E}}, {'D', {0x1E, 0x11, 0x11, 0x11, 0x11, 0x11, 0x1E}},
    {'E', {0x1F, 0x10, 0x10, 0x1E, 0x10, 0x10, 0x1F}}, {'F', {0x1F, 0x10, 0x10, 0x1E, 0x10, 0x10, 0x10}},
    {'G', {0x0E, 0x11, 0x10, 0x17, 0x11, 0x11, 0x0F}}, {'H', {0x11, 0x11, 0x11, 0x1F, 0x11, 0x11, 0x11}},
    {'I', {0x0E, 0x04, 0x04, 0x04, 0x04, 0x04, 0x0E}}, {'J', {0x07, 0x02, 0x02, 0x02, 0x02, 0x12, 0x0C}},
    {'K', {0x11, 0x12, 0x14, 0x18, 0x14, 0x12, 0x11}}, {'L', {0x10, 0x10, 0x10, 0x10, 0x10, 0x10, 0x1F}},
    {'M', {0x11, 0x1B, 0x15, 0x15, 0x11, 0x11, 0x11}}, {'N', {0x11, 0x11, 0x19, 0x15, 0x13, 0x11, 0x11}},
    {'O', {0x0E, 0x11, 0x11, 0x11, 0x11, 0x11, 0x0E}}, {'P', {0x1E, 0x11, 0x11, 0x1E, 0x10, 0x10, 0x10}},
    {'Q', {0x0E, 0x11, 0x11, 0x11, 0x15, 0x12, 0x0D}}, {'R', {0x1E, 0x11, 0x11, 0x1E, 0x14, 0x12, 0x11}},
    {'S', {0x0F, 0x10, 0x10, 0x0E, 0x01, 0x01, 0x1E}}, {'T', {0x1F, 0x04, 0x04, 0x04, 0x04, 0x04, 0x04}},
    {'U', {0x11, 0x11, 0x11, 0x11, 0x11, 0x11, 0x0E}}, {'V', {0x11, 0x11, 0x11, 0x11, 0x11, 0x0A, 0x04}},
    {'W', {0x11, 0x11, 0x11, 0x15, 0x15, 0x15, 0x0A}}, {'X', {0x11, 0x11, 0x0A, 0x04, 0x0A, 0x11, 0x11}},
    {'Y', {0x11, 0x11, 0x0A, 0x04, 0x04, 0x04, 0x04}}, {'Z', {0x1F, 0x01, 0x02, 0x04, 0x08, 0x10, 0x1F}},
};

const Glyph* glyph(char c)
{
    c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
    for (const Glyph& g : kFont)
        if (g.c == c)
            return &g;
    return nullptr; // space and anything unknown: blank
}

uint32_t rgba(int r, int g, int b) { return uint32_t(r) | uint32_t(g) << 8 | uint32_t(b) << 16 | 0xFF000000u; }

// Viridis, sampled at nine points (matplotlib's table), interpolated linearly.
uint32_t viridis(double t)
{
    static const int kStops[9][3] = {{68, 1, 84},    {71, 44, 122},  {59, 81, 139},
                                     {44, 113, 142}, {33, 144, 141}, {39, 173, 129},
                                     {92, 200, 99},  {170, 220, 50}, {253, 231, 37}};
    t = std::clamp(std::isnan(t) ? 0.0 : t, 0.0, 1.0) * 8;
    const int k = std::min(7, static_cast<int>(t));
    const double f = t - k;
    int c[3];
    for (int i = 0; i < 3; ++i)
        c[i] = static_cast<int>(std::lround(kStops[k][i] + f * (kStops[k + 1][i] - kStops[k][i])));
    return rgba(c[0], c[1], c[2]);
}

// Draws `text` with its top-left corner at (x, y), each font pixel scale x scale; clipped.
void draw_text(Image& im, int x, int y, const std::string& text, int scale, uint32_t colour)
{
    for (char ch : text) {
        if (const Glyph* g = glyph(ch))
            for (int row = 0; row < 7; ++row)
                for (int col = 0; col < 5; ++col)
                    if (g->rows[row] & (0x10 >> col))
                        for (int dy = 0; dy < scale; ++dy)
                            for (int dx = 0; dx < scale; ++dx) {
                                const int px = x + col * scale + dx, py = y + row * scale + dy;
                                if (px >= 0 && px < im.width && py >= 0 && py < im.height)
                                    im.rgba8[im.index(px, py)] = colour;
                            }
        x += 6 * scale;
    }
}

int text_width(const std::string& text, int scale) { return static_cast<int>(text.size()) * 6 * scale - scale; }

void fill_rect(Image& im, int x0, int y0, int x1, int y1, uint32_t colour)
{
    for (int y = std::max(0, y0); y < std::min(im.height, y1); ++y)
        for (int x = std::max(0, x0); x < std::min(im.width, x1); ++x)
            im.rgba8[im.index(x, y)] = colour;
}

std::string format_number(double v)
{
    char buffer[32];
    std::snprintf(buffer, sizeof buffer, "%.3g", v);
    return buffer;
}

// The top of the scale in units of 1/255: the smallest of 1, 2, 4, 8, ... 256 at or above m.
double scale_top(double max_abs)
{
    const double m = max_abs * 255.0;
    double top = 1;
    while (top < m && top < 256)
        top *= 2;
    return top;
}

// Side of one font pixel for an image of this size.
int font_scale(int width, int height) { return std::clamp(std::min(width, height) / 256, 1, 4); }

} // namespace

ImageDiff diff_images(const Image& a, const Image& b, const GBuffer& coverage)
{
    CLS_CHECK(a.stride == coverage.stride && b.stride == coverage.stride);
    CLS_CHECK(a.height == coverage.height && b.height == coverage.height);
    ImageDiff d;
    d.width = coverage.width, d.height = coverage.height, d.stride = coverage.stride;
    d.per_pixel.assign(coverage.plane_size(), -1.0f);
    double sum2 = 0;
    size_t over1 = 0, over8 = 0;
    for (int y = 0; y < d.height; ++y)
        for (int x = 0; x < d.width; ++x) {
            const size_t i = coverage.index(x, y);
            if (!coverage.covered(i))
                continue;
            ++d.pixels;
            double worst = 0;
            for (int c = 0; c < 3; ++c) {
                const double e = std::fabs(double(channel(a, i, c)) - channel(b, i, c));
                sum2 += e * e;
                worst = std::max(worst, e);
            }
            d.per_pixel[i] = static_cast<float>(worst);
            over1 += worst > 1.0 / 255;
            over8 += worst > 8.0 / 255;
            if (worst > d.max_abs || d.worst_x < 0) {
                d.max_abs = std::max(d.max_abs, worst);
                d.worst_x = x, d.worst_y = y;
            }
        }
    d.rmse = d.pixels ? std::sqrt(sum2 / (3.0 * d.pixels)) : 0;
    d.psnr_db = d.rmse > 0 ? 20 * std::log10(1.0 / d.rmse) : std::numeric_limits<double>::infinity();
    d.frac_over_1_255 = d.pixels ? double(over1) / d.pixels : 0;
    d.frac_over_8_255 = d.pixels ? double(over8) / d.pixels : 0;
    return d;
}

Image diff_heatmap(const ImageDiff& d)
{
    const int s = font_scale(d.width, d.height);
    // Legend band: caption, gradient bar, tick marks, tick labels, with margins.
    const int margin = 4 * s, text_h = 7 * s, bar_h = 8 * s, tick_h = 2 * s;
    const int band = margin + text_h + margin + bar_h + tick_h + s + text_h + margin;
    Image im;
    im.allocate(d.width, d.height + band, d.width, PixelFormat::Rgba8);
    const uint32_t white = rgba(255, 255, 255), black = rgba(0, 0, 0);
    std::fill(im.rgba8.begin(), im.rgba8.end(), white);
    const double top = scale_top(d.max_abs);
    for (int y = 0; y < d.height; ++y)
        for (int x = 0; x < d.width; ++x) {
            const float e = d.per_pixel[static_cast<size_t>(y) * d.stride + x];
            if (e >= 0)
                im.rgba8[im.index(x, y)] = viridis(std::sqrt(e * 255.0 / top));
        }
    // A thin rule between the picture and the legend.
    fill_rect(im, 0, d.height, d.width, d.height + std::max(1, s / 2), rgba(160, 160, 160));

    int y = d.height + margin;
    const std::string caption = "|PER-PIXEL - PER-VERTEX|, MAX OVER RGB, IN 1/255 (SQRT SCALE, MAX " +
                                format_number(d.max_abs * 255) + ")";
    draw_text(im, margin, y, caption, s, black);
    y += text_h + margin;
    // The bar spans the width less the margins and room for the last label.
    const int x0 = margin + 2 * s, x1 = std::max(x0 + 2, d.width - margin - 2 * s - text_width("256", s) / 2);
    for (int x = x0; x < x1; ++x)
        fill_rect(im, x, y, x + 1, y + bar_h, viridis(double(x - x0) / (x1 - 1 - x0)));
    y += bar_h;
    const int ticks = 4;
    for (int k = 0; k <= ticks; ++k) {
        const int x = x0 + static_cast<int>(std::lround(double(k) / ticks * (x1 - 1 - x0)));
        fill_rect(im, x - s / 2, y, x - s / 2 + std::max(1, s), y + tick_h, black);
        const double t = double(k) / ticks; // bar position; the value there is top * t^2
        const std::string label = format_number(top * t * t);
        draw_text(im, x - text_width(label, s) / 2, y + tick_h + s, label, s, black);
    }
    return im;
}

nlohmann::json to_json(const ImageDiff& d)
{
    auto finite_or_null = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); };
    return {{"pixels", d.pixels},
            {"rmse", d.rmse},
            {"max_abs", d.max_abs},
            {"psnr_db", finite_or_null(d.psnr_db)},
            {"frac_over_1_255", d.frac_over_1_255},
            {"frac_over_8_255", d.frac_over_8_255},
            {"worst", d.worst_x >= 0 ? nlohmann::json{{"x", d.worst_x}, {"y", d.worst_y}} : nlohmann::json()}};
}

} // namespace clshade
