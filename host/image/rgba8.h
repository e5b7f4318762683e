// The RGBA8 quantisation every path shares (the kernels' pack_rgba8 does the same):
// round(clamp(x, 0, 1) * 255) to nearest even, NaN as 0; R in the lowest byte.
#pragma once

#include <cstdint>

namespace clshade {

inline __attribute__((always_inline)) uint8_t to_unorm8(float x)
{
    // Adding and subtracting 1.5 * 2^23 rounds to an integer in the current (nearest-even)
    // mode inline (IEEE arithmetic: the compiler may not fold the pair); std::nearbyint is
    // a libm call that saves and restores the floating-point environment, and std::fmin and
    // fmax are libm calls too (NaN rules), which made per-pixel loops several times slower.
    // The comparisons send NaN to 0.
    const float c = x > 0.0f ? (x < 1.0f ? x : 1.0f) : 0.0f;
    constexpr float kShift = 12582912.0f;
    return static_cast<uint8_t>((c * 255.0f + kShift) - kShift);
}

inline __attribute__((always_inline)) uint32_t pack_rgba8(float r, float g, float b, float a)
{
    return to_unorm8(r) | (uint32_t(to_unorm8(g)) << 8) | (uint32_t(to_unorm8(b)) << 16) |
           (uint32_t(to_unorm8(a)) << 24);
}

inline uint32_t pack_rgba8(const float rgba[4]) { return pack_rgba8(rgba[0], rgba[1], rgba[2], rgba[3]); }

} // namespace clshade
