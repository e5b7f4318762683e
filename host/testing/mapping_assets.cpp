#include "host/testing/mapping_assets.h"

#include <algorithm>
#include <cmath>
#include <sstream>


namespace clshade {
namespace {

double fraction(double x) { return x - std::floor(x); }

double smoothstep(double t)
{
    t = std::clamp(t, 0.0, 1.0);
    return t * t * (3 - 2 * t);
}

} // namespace

double brick_height(double u, double v)
{
    constexpr double kBrickW = 0.5, kBrickH = 0.25, kMortar = 0.012, kBevel = 0.03;
    const double row = std::floor(fraction(v) / kBrickH);
    const double shift = std::fmod(row, 2.0) == 1.0 ? 0.25 : 0.0;
    const double x = fraction(u + shift), y = fraction(v);
    const double bx = std::fmod(x, kBrickW), by = std::fmod(y, kBrickH);
    const double edge = std::min({bx, kBrickW - bx, by, kBrickH - by});
    if (edge < kMortar)
        return 0.1;
    return 0.1 + 0.9 * smoothstep((edge - kMortar) / kBevel);
}

FloatImage brick_height_image(int size)
{
    FloatImage im{size, size, 1, std::vector<float>(size_t(size) * size)};
    for (int row = 0; row < size; ++row)
        for (int x = 0; x < size; ++x) {
            const double u = (x + 0.5) / size, v = 1.0 - (row + 0.5) / size;
            im.values[size_t(row) * size + x] = float(brick_height(u, v));
        }
    return im;
}

FloatImage normal_map_from_height(const FloatImage& h, double strength)
{
    const int w = h.width, ht = h.height;
    auto at = [&](int x, int row) {
        x = (x % w + w) % w;
        row = (row % ht + ht) % ht;
        return double(h.values[(size_t(row) * w + x) * h.channels]);
    };
    FloatImage n{w, ht, 3, std::vector<float>(size_t(w) * ht * 3)};
    for (int row = 0; row < ht; ++row)
        for (int x = 0; x < w; ++x) {
            const double du = (at(x + 1, row) - at(x - 1, row)) / (2.0 / w);
            const double dv = (at(x, row - 1) - at(x, row + 1)) / (2.0 / ht); // row 0 is the top: v = 1
            double nx = -strength * du, ny = -strength * dv, nz = 1;
            const double len = std::sqrt(nx * nx + ny * ny + nz * nz);
            float* p = &n.values[(size_t(row) * w + x) * 3];
            p[0] = float((nx / len + 1) / 2);
            p[1] = float((ny / len + 1) / 2);
            p[2] = float((nz / len + 1) / 2);
        }
    return n;
}

FloatImage constant_image(int width, int height, float r, float g, float b)
{
    FloatImage im{width, height, 3, {}};
    for (int i = 0; i < width * height; ++i)
        im.values.insert(im.values.end(), {r, g, b});
    return im;
}

std::string grid_obj_text(int n, double uv_scale, bool mirrored, const std::string& before_faces,
                          const std::string& left_prefix, const std::string& right_prefix)
{
    std::ostringstream o;
    o.precision(9);
    o << "# " << n << " x " << n << " grid" << (mirrored ? ", right half's u mirrored" : "") << "\n";
    for (int i = 0; i <= n; ++i)
        for (int j = 0; j <= n; ++j) {
            const double s = double(j) / n, t = double(i) / n;
            const double u = mirrored && 2 * j > n ? 1 - s : s;
            o << "v " << 2 * s - 1 << " " << 2 * t - 1 << " 0\n";
            o << "vt " << uv_scale * u << " " << uv_scale * t << "\n";
        }
    o << "vn 0 0 1\n" << before_faces;
    auto corner = [&](int i, int j) {
        const int k = i * (n + 1) + j + 1;
        return std::to_string(k) + "/" + std::to_string(k) + "/1";
    };
    for (int half = 0; half < 2; ++half) {
        o << (half == 0 ? left_prefix : right_prefix);
        for (int i = 0; i < n; ++i)
            for (int j = half * n / 2; j < (half + 1) * n / 2; ++j) {
                o << "f " << corner(i, j) << " " << corner(i, j + 1) << " " << corner(i + 1, j + 1) << "\n";
                o << "f " << corner(i, j) << " " << corner(i + 1, j + 1) << " " << corner(i + 1, j) << "\n";
            }
    }
    return o.str();
}

FloatImage holes_image(int size)
{
    FloatImage im{size, size, 1, std::vector<float>(size_t(size) * size)};
    const double cell = size / 6.0;
    for (int row = 0; row < size; ++row)
        for (int x = 0; x < size; ++x) {
            const double cx = std::fmod(x + 0.5, cell) - cell / 2, cy = std::fmod(row + 0.5, cell) - cell / 2;
            im.values[size_t(row) * size + x] = std::sqrt(cx * cx + cy * cy) < 0.3 * cell ? 0.0f : 1.0f;
        }
    return im;
}

FloatImage brick_colour_image(int size)
{
    const FloatImage h = brick_height_image(size);
    FloatImage im{size, size, 3, {}};
    for (size_t i = 0; i < h.values.size(); ++i) {
        const float t = std::clamp((h.values[i] - 0.1f) / 0.9f, 0.0f, 1.0f);
        im.values.insert(im.values.end(), {0.55f + 0.25f * t, 0.55f - 0.25f * t, 0.5f - 0.3f * t});
    }
    return im;
}

TextureImage to_texture(const FloatImage& image, bool eight_bit)
{
    TextureImage t;
    t.eight_bit = eight_bit;
    t.width = image.width, t.height = image.height;
    t.rgba.resize(size_t(image.width) * image.height * 4);
    for (int row = 0; row < image.height; ++row)
        for (int x = 0; x < image.width; ++x) {
            const float* in = &image.values[(size_t(row) * image.width + x) * image.channels];
            float* out = &t.rgba[(size_t(image.height - 1 - row) * image.width + x) * 4];
            for (int c = 0; c < 3; ++c)
                out[c] = in[image.channels >= 3 ? c : 0];
            out[3] = image.channels == 4 ? in[3] : 1.0f;
        }
    if (eight_bit)
        for (float& c : t.rgba)
            c = std::round(std::clamp(c, 0.0f, 1.0f) * 255.0f) / 255.0f;
    return t;
}

} // namespace clshade
