#include "host/image/image_encode.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <thread>
#include <vector>

#include <fcntl.h>
#include <unistd.h>

#include <libdeflate.h>
#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfIO.h>
#include <OpenEXR/ImfOutputFile.h>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "host/common/errors.h"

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

// An OpenEXR output stream into memory, growing by doubling; its buffer is left
// uninitialised (only the pages written are touched).
class MemoryStream : public Imf::OStream {
public:
    explicit MemoryStream(size_t capacity) : Imf::OStream("memory"), data_(new uint8_t[capacity]), capacity_(capacity)
    {}
    void write(const char c[], int n) override
    {
        const size_t end = position_ + static_cast<size_t>(n);
        if (end > capacity_) {
            size_t grown = std::max(end, 2 * capacity_);
            std::unique_ptr<uint8_t[]> more(new uint8_t[grown]);
            std::memcpy(more.get(), data_.get(), size_);
            data_ = std::move(more);
            capacity_ = grown;
        }
        std::memcpy(data_.get() + position_, c, static_cast<size_t>(n));
        position_ = end;
        size_ = std::max(size_, end);
    }
    uint64_t tellp() override { return position_; }
    void seekp(uint64_t pos) override { position_ = pos; }
    EncodedFile take()
    {
        EncodedFile f;
        f.data = std::move(data_);
        f.size = size_;
        return f;
    }

private:
    std::unique_ptr<uint8_t[]> data_;
    size_t capacity_ = 0, size_ = 0, position_ = 0;
};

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
    thread_local std::vector<uint8_t> filtered;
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
    libdeflate_compressor* z = libdeflate_alloc_compressor(c == Compression::Fast ? 1 : 12);
    if (!z)
        throw std::bad_alloc();
    const size_t bound = libdeflate_zlib_compress_bound(z, filtered.size());
    // Signature, IHDR (25 bytes), IDAT's length and type, the data, its CRC, IEND (12).
    constexpr size_t kHead = 8 + 25 + 8;
    EncodedFile file;
    file.data.reset(new uint8_t[kHead + bound + 4 + 12]);
    uint8_t* p = file.data.get();
    const size_t n = libdeflate_zlib_compress(z, filtered.data(), filtered.size(), p + kHead, bound);
    libdeflate_free_compressor(z);
    CLS_CHECK(n > 0);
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

EncodedFile encode_exr(const Image& image, Compression c)
{
    const int w = image.width, h = image.height;
    CLS_CHECK(w > 0 && h > 0);
    // Float planes are handed to OpenEXR as they are (a slice per plane, the image's
    // stride); RGBA8 converts to float planes first.
    const float* planes[4];
    size_t stride = static_cast<size_t>(image.stride);
    std::vector<float> converted;
    if (image.format == PixelFormat::Float) {
        planes[0] = image.r.data(), planes[1] = image.g.data(), planes[2] = image.b.data(), planes[3] = image.a.data();
    } else {
        const size_t n = static_cast<size_t>(w) * h;
        converted.resize(4 * n);
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x) {
                const uint32_t v = image.rgba8[image.index(x, y)];
                for (int k = 0; k < 4; ++k)
                    converted[k * n + static_cast<size_t>(y) * w + x] = ((v >> (8 * k)) & 0xFF) / 255.0f;
            }
        for (int k = 0; k < 4; ++k)
            planes[k] = converted.data() + k * n;
        stride = static_cast<size_t>(w);
    }
    Imf::Header header(w, h);
    header.compression() = c == Compression::Fast ? Imf::NO_COMPRESSION : Imf::ZIP_COMPRESSION;
    Imf::FrameBuffer frame;
    static const char* const kNames[4] = {"R", "G", "B", "A"};
    for (int k = 0; k < 4; ++k) {
        header.channels().insert(kNames[k], Imf::Channel(Imf::FLOAT));
        frame.insert(kNames[k], Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(const_cast<float*>(planes[k])),
                                           sizeof(float), stride * sizeof(float)));
    }
    // Uncompressed size: the pixels, each line's 8-byte chunk head, the offset table and
    // the header.
    MemoryStream stream(static_cast<size_t>(w) * h * 16 + static_cast<size_t>(h) * 16 + 4096);
    {
        const int threads = c == Compression::Fast ? 0 : static_cast<int>(std::thread::hardware_concurrency());
        Imf::OutputFile out(stream, header, threads);
        out.setFrameBuffer(frame);
        out.writePixels(h);
    }
    return stream.take();
}

void write_file_bytes(const EncodedFile& bytes, const std::filesystem::path& file, const std::string& name)
{
    const int fd = ::open(file.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0666);
    if (fd < 0)
        throw input_error(name, ": cannot write the image (", std::strerror(errno), ")");
    size_t done = 0;
    while (done < bytes.size) {
        const ssize_t n = ::write(fd, bytes.data.get() + done, bytes.size - done);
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
