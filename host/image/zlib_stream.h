// zlib streams (RFC 1950) for the image encoders: PNG's IDAT and OpenEXR's ZIP blocks.
//   fast:  ISA-L's igzip at level 1. It keeps its speed on the long runs of equal bytes
//          that a render's background leaves (libdeflate's level 1 slows to about 3 ns a
//          byte on them): a 1080p render's filtered PNG rows in about 8 ms, against 32.
//   small: libdeflate at level 12, its slowest and smallest.
#pragma once

#include <cstddef>
#include <cstdint>

#include "host/image/image_encode.h"

namespace clshade {

// A capacity that holds the stream of any n bytes, for either setting.
inline size_t zlib_bound(size_t n) { return n + n / 16 + 1024; }

// Compresses in[0, n) into out (capacity at least zlib_bound(n)); returns the stream's size.
size_t zlib_compress(const uint8_t* in, size_t n, Compression c, uint8_t* out, size_t capacity);

} // namespace clshade
