// zlib streams (RFC 1950) for the image encoders: PNG's IDAT and OpenEXR's ZIP blocks.
//   Igzip1: ISA-L's igzip at level 1 (PNG's fast setting). It keeps its speed on the long
//           runs of equal bytes that a render's background leaves (libdeflate's level 1
//           slows to about 3 ns a byte on them): a 1080p render's filtered PNG rows in about
//           8 ms, against 32.
//   Igzip0: igzip at level 0 (OpenEXR's fast setting): a quarter less CPU than level 1 on a
//           1080p float frame (68 against 91 ms over two threads) for a file 1.22 times the
//           size (6.85 against 5.63 MB; OpenEXR's own ZIP writer makes 5.47 MB).
//   Libdeflate12: libdeflate at level 12, its slowest and smallest (the small setting).
#pragma once

#include <cstddef>
#include <cstdint>

namespace clshade {

// A capacity that holds the stream of any n bytes, for every encoder.
inline size_t zlib_bound(size_t n) { return n + n / 16 + 1024; }

enum class ZlibEncoder { Igzip0, Igzip1, Libdeflate12 };

// Compresses in[0, n) into out (capacity at least zlib_bound(n)); returns the stream's size.
size_t zlib_compress(const uint8_t* in, size_t n, ZlibEncoder e, uint8_t* out, size_t capacity);

} // namespace clshade
