#include "host/image/image_encode.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <vector>

#include <fcntl.h>
#include <unistd.h>

#include <libdeflate.h>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "host/common/errors.h"
#include "host/image/zlib_stream.h"

namespace clshade {
namespace {

uint8_t to_byte(float x)
{
    float c = std::isnan(x) ? 0.0f : std::fmin(std::fmax(x, 0.0f), 1.0f);
    return static_cast<uint8_t>(std::nearbyint(c * 255.0f));
}

// PNG's Up filter: out = row - above, bytewise modulo 256.
void filter_up(uint8_t* out, const uint8_t* row, const uint8_t* above, size_t n)
{
    size_t x = 0;
#if defined(__SSE2__)
    for (; x + 16 <= n; x += 16) {
        const __m128i a = _mm_loadu_si128(reinterpret_cast<const __m128i*>(row + x));
        const __m128i b = _mm_loadu_si128(reinterpret_cast<const __m128i*>(above + x));
        _mm_storeu_si128(reinterpret_cast<__m128i*>(out + x), _mm_sub_epi8(a, b));
    }
#endif
    for (; x < n; ++x)
        out[x] = static_cast<uint8_t>(row[x] - above[x]);
}

void put_u32(uint8_t* p, uint32_t v)
{
    p[0] = static_cast<uint8_t>(v >> 24), p[1] = static_cast<uint8_t>(v >> 16);
    p[2] = static_cast<uint8_t>(v >> 8), p[3] = static_cast<uint8_t>(v);
}

// One row of the image as R, G, B, A bytes: the RGBA8 plane itself on a little-endian
// machine (R is the lowest byte of each uint32), else converted into `scratch`.
const uint8_t* row_bytes(const Image& image, int y, std::vector<uint8_t>& scratch)
{
    const int w = image.width;
    if (image.format == PixelFormat::Rgba8) {
        const uint32_t* src = &image.rgba8[image.index(0, y)];
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__
        return reinterpret_cast<const uint8_t*>(src);
#else
        for (int x = 0; x < w; ++x)
            for (int c = 0; c < 4; ++c)
                scratch[4 * x + c] = static_cast<uint8_t>(src[x] >> (8 * c));
        return scratch.data();
#endif
    }
    const size_t i = image.index(0, y);
    for (int x = 0; x < w; ++x) {
        scratch[4 * x] = to_byte(image.r[i + x]), scratch[4 * x + 1] = to_byte(image.g[i + x]);
        scratch[4 * x + 2] = to_byte(image.b[i + x]), scratch[4 * x + 3] = to_byte(image.a[i + x]);
    }
    return scratch.data();
}

} // namespace

Compression parse_compression(const std::string& text, const std::string& who)
{
    if (text == "fast")
        return Compression::Fast;
    if (text == "small")
        return Compression::Small;
    throw input_error(who, ": got \"", text, "\", expected fast or small");
}

const char* compression_name(Compression c) { return c == Compression::Fast ? "fast" : "small"; }

EncodedFile encode_png(const Image& image, Compression c)
{
    const int w = image.width, h = image.height;
    CLS_CHECK(w > 0 && h > 0);
    const size_t row = static_cast<size_t>(w) * 4;
    // The filtered scanlines, each led by its filter type byte: reused by each thread (a
    // fresh 8 MiB buffer would cost a page fault per 4 KiB at every image).
    thread_local PlaneVector<uint8_t> filtered;
    thread_local std::vector<uint8_t> scratch[2];
    filtered.resize((row + 1) * h);
    scratch[0].resize(row), scratch[1].resize(row);
    const uint8_t* above = nullptr;
    for (int y = 0; y < h; ++y) {
        uint8_t* out = &filtered[(row + 1) * y];
        const uint8_t* bytes = row_bytes(image, y, scratch[y & 1]);
        if (above) {
            out[0] = 2; // Up
            filter_up(out + 1, bytes, above, row);
        } else {
            out[0] = 0; // None: the first row has nothing above
            std::memcpy(out + 1, bytes, row);
        }
        above = bytes;
    }
    // Signature, IHDR (25 bytes), IDAT's length and type, the data, its CRC, IEND (12).
    constexpr size_t kHead = 8 + 25 + 8;
    const size_t bound = zlib_bound(filtered.size());
    EncodedFile file;
    file.data.resize(kHead + bound + 4 + 12);
    uint8_t* p = file.data.data();
    const size_t n =
        zlib_compress(filtered.data(), filtered.size(),
                      c == Compression::Fast ? ZlibEncoder::Igzip1 : ZlibEncoder::Libdeflate12, p + kHead, bound);
    static const uint8_t kSignature[8] = {137, 80, 78, 71, 13, 10, 26, 10};
    std::memcpy(p, kSignature, 8);
    put_u32(p + 8, 13);
    std::memcpy(p + 12, "IHDR", 4);
    put_u32(p + 16, static_cast<uint32_t>(w));
    put_u32(p + 20, static_cast<uint32_t>(h));
    p[24] = 8;                       // bit depth
    p[25] = 6;                       // colour type RGBA
    p[26] = 0, p[27] = 0, p[28] = 0; // deflate, adaptive filtering, no interlace
    put_u32(p + 29, libdeflate_crc32(0, p + 12, 17));
    put_u32(p + 33, static_cast<uint32_t>(n));
    std::memcpy(p + 37, "IDAT", 4);
    put_u32(p + kHead + n, libdeflate_crc32(0, p + 37, 4 + n));
    uint8_t* end = p + kHead + n + 4;
    put_u32(end, 0);
    std::memcpy(end + 4, "IEND", 4);
    put_u32(end + 8, libdeflate_crc32(0, end + 4, 4));
    file.size = kHead + n + 4 + 12;
    return file;
}

void write_file_bytes(const EncodedFile& bytes, const std::filesystem::path& file, const std::string& name)
{
    const int fd = ::open(file.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0666);
    if (fd < 0)
        throw input_error(name, ": cannot write the image (", std::strerror(errno), ")");
    size_t done = 0;
    while (done < bytes.size) {
        const ssize_t n = ::write(fd, bytes.data.data() + done, bytes.size - done);
        if (n < 0 && errno == EINTR)
            continue;
        if (n <= 0) {
            const int e = n < 0 ? errno : ENOSPC;
            ::close(fd);
            throw input_error(name, ": cannot write the image (", std::strerror(e), ")");
        }
        done += static_cast<size_t>(n);
    }
    if (::close(fd) != 0)
        throw input_error(name, ": cannot write the image (", std::strerror(errno), ")");
}

} // namespace clshade
