// Encoding rendered images as PNG and OpenEXR files without OpenImageIO: PNG (8-bit
// RGBA, the Up filter on every row) and OpenEXR (32-bit float RGBA scanlines, ZIP
// compression), both through the zlib streams of host/image/zlib_stream.h. Both are
// standard files that OpenImageIO, oiiotool, browsers and OpenEXR tools read.
//
// Two settings (--compression, host/cli/main.cpp; the job file's "compression", host/batch.h):
//   fast  (default) igzip: PNG at level 1, a 1080p render in about 14 ms on one core;
//         EXR at level 0, a 1080p float render in about 70 ms of CPU spread over the
//         cores, 6.9 MB where an uncompressed one is 33 MB (host/image/zlib_stream.h).
//   small libdeflate level 12: several times slower, smaller files; see docs/encoders.md.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>

#include "host/image/image.h"

namespace clshade {

enum class Compression { Fast, Small };

// "fast" or "small"; anything else throws InputError naming `who` (the option or field).
Compression parse_compression(const std::string& text, const std::string& who);
const char* compression_name(Compression c);

// A file's bytes, encoded in memory: the first `size` of `data` (page-aligned, in huge
// pages when large, and unwritten beyond what the encoder wrote: host/common/aligned.h).
struct EncodedFile {
    PlaneVector<uint8_t> data;
    size_t size = 0;
};

// PNG: 8-bit RGBA, straight alpha, the values as stored (a float image is quantised as
// the RGBA8 path does: round(clamp(c, 0, 1) * 255), NaN as 0).
EncodedFile encode_png(const Image& image, Compression c);
// OpenEXR: 32-bit float R, G, B, A scanlines (an RGBA8 image as value / 255).
EncodedFile encode_exr(const Image& image, Compression c);

// Writes `bytes` to `file` (created or replaced); throws InputError naming `name`.
void write_file_bytes(const EncodedFile& bytes, const std::filesystem::path& file, const std::string& name);

} // namespace clshade
