// Rendered images as OpenEXR files: single-part scanline files with 32-bit float A, B,
// G, R channels (the names' order, as OpenEXR stores them) and ZIP compression, the files
// OpenEXR's own writer produces (OpenEXR's "OpenEXR File Layout"), with the zlib streams
// of host/image/zlib_stream.h. Written here rather than through Imf::OutputFile for the
// time: OpenEXR compresses with zlib, about 220 ms for a 1080p frame even at level 1, and
// an uncompressed frame is 33 MB to write (a batch of them waits on the disk). RLE does not
// help: after the byte split, a constant float alternates two bytes, which it cannot run.
#include "host/image/image_encode.h"

#include <algorithm>
#include <cstring>
#include <mutex>
#include <vector>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "host/common/errors.h"
#include "host/common/parallel.h"
#include "host/image/zlib_stream.h"

namespace clshade {
namespace {

constexpr int kZipLines = 16;          // scanlines per block of OpenEXR's ZIP_COMPRESSION
constexpr uint8_t kZipCompression = 3; // the compression attribute's value for it
constexpr int32_t kFloatPixels = 2;    // the channel list's pixel type FLOAT

void put(std::vector<uint8_t>& out, const void* data, size_t n)
{
    const uint8_t* p = static_cast<const uint8_t*>(data);
    out.insert(out.end(), p, p + n);
}

// Little-endian, as every number in the file.
template <typename T>
void put_le(std::vector<uint8_t>& out, T value)
{
    uint8_t bytes[sizeof(T)];
    std::memcpy(bytes, &value, sizeof(T));
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_BIG_ENDIAN__
    std::reverse(bytes, bytes + sizeof(T));
#endif
    put(out, bytes, sizeof(T));
}

void put_attribute(std::vector<uint8_t>& out, const char* name, const char* type, const std::vector<uint8_t>& value)
{
    put(out, name, std::strlen(name) + 1);
    put(out, type, std::strlen(type) + 1);
    put_le<int32_t>(out, static_cast<int32_t>(value.size()));
    put(out, value.data(), value.size());
}

// The header: magic number, version 2 (single-part scanline), the required attributes.
std::vector<uint8_t> exr_header(int width, int height)
{
    std::vector<uint8_t> h;
    put_le<int32_t>(h, 20000630);
    put_le<int32_t>(h, 2);
    std::vector<uint8_t> v;
    for (const char* name : {"A", "B", "G", "R"}) {
        put(v, name, 2);
        put_le<int32_t>(v, kFloatPixels);
        put_le<uint32_t>(v, 0); // pLinear and three reserved bytes
        put_le<int32_t>(v, 1);  // x sampling
        put_le<int32_t>(v, 1);  // y sampling
    }
    v.push_back(0);
    put_attribute(h, "channels", "chlist", v);
    put_attribute(h, "compression", "compression", {kZipCompression});
    v.clear();
    for (int32_t x : {0, 0, width - 1, height - 1})
        put_le<int32_t>(v, x);
    put_attribute(h, "dataWindow", "box2i", v);
    put_attribute(h, "displayWindow", "box2i", v);
    put_attribute(h, "lineOrder", "lineOrder", {0}); // increasing y
    v.clear();
    put_le<float>(v, 1.0f);
    put_attribute(h, "pixelAspectRatio", "float", v);
    v.clear();
    put_le<float>(v, 0.0f), put_le<float>(v, 0.0f);
    put_attribute(h, "screenWindowCenter", "v2f", v);
    v.clear();
    put_le<float>(v, 1.0f);
    put_attribute(h, "screenWindowWidth", "float", v);
    h.push_back(0); // end of the header
    return h;
}

// One scanline's values of channel k (0 A, 1 B, 2 G, 3 R) as little-endian float bytes:
// a float image's plane row itself, an RGBA8 one's as value / 255 in `scratch`.
const uint8_t* channel_row(const Image& image, int k, int y, std::vector<float>& scratch)
{
    const size_t i = image.index(0, y);
    const float* row = nullptr;
    if (image.format == PixelFormat::Float) {
        const float* plane[4] = {image.a.data(), image.b.data(), image.g.data(), image.r.data()};
        row = plane[k] + i;
    } else {
        scratch.resize(image.width);
        const int shift = 8 * (3 - k); // A is the highest byte, R the lowest
        for (int x = 0; x < image.width; ++x)
            scratch[x] = ((image.rgba8[i + x] >> shift) & 0xFF) / 255.0f;
        row = scratch.data();
    }
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_BIG_ENDIAN__
    if (row != scratch.data())
        scratch.assign(row, row + image.width);
    for (float& v : scratch) {
        uint8_t* b = reinterpret_cast<uint8_t*>(&v);
        std::reverse(b, b + 4);
    }
    row = scratch.data();
#endif
    return reinterpret_cast<const uint8_t*>(row);
}

// OpenEXR's ZIP preprocessing (ImfZip.cpp) in one pass: a block's n bytes are split into
// the even ones, then the odd ones, and each byte of that sequence is replaced by its
// difference from the one before, plus 128 (modulo 256); the first stays. A row has an even
// number of bytes, so the block's even bytes are each row's even bytes in turn. Both halves
// start as if after a byte 128, which keeps the first byte; the odd half's first byte,
// whose predecessor is the last even byte, is mended by finish().
class ZipPredictor {
public:
    ZipPredictor(uint8_t* out, size_t n) : even_(out), odd_(out + n / 2), odd_first_(out + n / 2) {}

    // The next n bytes of the block (n even).
    void add(const uint8_t* row, size_t n)
    {
        size_t i = 0;
#if defined(__SSE2__)
        const __m128i low = _mm_set1_epi16(0x00FF);
        const __m128i bias = _mm_set1_epi8(static_cast<char>(0x80));
        // The previous 16 bytes of each half; only their last byte is read.
        __m128i even_before = _mm_slli_si128(_mm_cvtsi32_si128(last_even_), 15);
        __m128i odd_before = _mm_slli_si128(_mm_cvtsi32_si128(last_odd_), 15);
        for (; i + 32 <= n; i += 32) {
            const __m128i a = _mm_loadu_si128(reinterpret_cast<const __m128i*>(row + i));
            const __m128i b = _mm_loadu_si128(reinterpret_cast<const __m128i*>(row + i + 16));
            const __m128i even = _mm_packus_epi16(_mm_and_si128(a, low), _mm_and_si128(b, low));
            const __m128i odd = _mm_packus_epi16(_mm_srli_epi16(a, 8), _mm_srli_epi16(b, 8));
            // Each byte's predecessor: the vector moved up a byte, the last one before in front.
            const __m128i even_prev = _mm_or_si128(_mm_slli_si128(even, 1), _mm_srli_si128(even_before, 15));
            const __m128i odd_prev = _mm_or_si128(_mm_slli_si128(odd, 1), _mm_srli_si128(odd_before, 15));
            _mm_storeu_si128(reinterpret_cast<__m128i*>(even_), _mm_xor_si128(_mm_sub_epi8(even, even_prev), bias));
            _mm_storeu_si128(reinterpret_cast<__m128i*>(odd_), _mm_xor_si128(_mm_sub_epi8(odd, odd_prev), bias));
            even_before = even, odd_before = odd;
            even_ += 16, odd_ += 16;
        }
        last_even_ = static_cast<uint8_t>(_mm_cvtsi128_si32(_mm_srli_si128(even_before, 15)));
        last_odd_ = static_cast<uint8_t>(_mm_cvtsi128_si32(_mm_srli_si128(odd_before, 15)));
#endif
        for (; i < n; i += 2) {
            *even_++ = static_cast<uint8_t>(row[i] - last_even_ + 128);
            *odd_++ = static_cast<uint8_t>(row[i + 1] - last_odd_ + 128);
            last_even_ = row[i], last_odd_ = row[i + 1];
        }
    }

    void finish() { *odd_first_ = static_cast<uint8_t>(*odd_first_ - last_even_ + 128); }

private:
    uint8_t* even_;
    uint8_t* odd_;
    uint8_t* odd_first_;
    uint8_t last_even_ = 128, last_odd_ = 128;
};

// One block: scanlines [y, y + lines), each as its A, B, G and R values, into out (room
// for zlib_bound(4 * row * lines) bytes); returns its size. Stored uncompressed where the
// stream would not be smaller (as OpenEXR does; readers tell the two apart by the size).
// `work` holds the predicted bytes (4 * row * lines).
size_t encode_block(const Image& image, int y, int lines, Compression c, uint8_t* work, uint8_t* out)
{
    const size_t row = sizeof(float) * image.width;
    const size_t n = 4 * row * lines;
    std::vector<float> scratch; // used by RGBA8 images only
    uint8_t* predicted = work;
    ZipPredictor predictor(predicted, n);
    for (int l = 0; l < lines; ++l)
        for (int k = 0; k < 4; ++k)
            predictor.add(channel_row(image, k, y + l, scratch), row);
    predictor.finish();
    const size_t size = zlib_compress(
        predicted, n, c == Compression::Fast ? ZlibEncoder::Igzip0 : ZlibEncoder::Libdeflate12, out, zlib_bound(n));
    if (size < n)
        return size;
    for (int l = 0; l < lines; ++l)
        for (int k = 0; k < 4; ++k)
            std::memcpy(out + (4 * l + k) * row, channel_row(image, k, y + l, scratch), row);
    return n;
}

// The threads' buffers, kept between images (a batch encodes one after another, and a new
// buffer costs its page faults again): each thread takes one for a call and gives it back.
class BufferPool {
public:
    PlaneVector<uint8_t> take()
    {
        std::lock_guard<std::mutex> lock(mutex_);
        if (free_.empty())
            return {};
        PlaneVector<uint8_t> buffer = std::move(free_.back());
        free_.pop_back();
        return buffer;
    }
    // Kept up to one a thread, and none over 64 MiB (on two threads, a frame above about 8
    // megapixels): the pool's memory is not in --max-memory's account.
    void give_back(PlaneVector<uint8_t> buffer)
    {
        std::lock_guard<std::mutex> lock(mutex_);
        if (free_.size() < static_cast<size_t>(worker_threads()) && buffer.capacity() <= kMaxKept)
            free_.push_back(std::move(buffer));
    }

private:
    static constexpr size_t kMaxKept = size_t(64) << 20;
    std::mutex mutex_;
    std::vector<PlaneVector<uint8_t>> free_;
};

BufferPool& buffer_pool()
{
    static BufferPool pool;
    return pool;
}

} // namespace

EncodedFile encode_exr(const Image& image, Compression c)
{
    const int w = image.width, h = image.height;
    CLS_CHECK(w > 0 && h > 0);
    const int per_block = kZipLines;
    const int blocks = (h + per_block - 1) / per_block;
    const size_t block_bytes = 4 * sizeof(float) * w * per_block; // a whole block's
    // Each thread compresses every threads-th block into one buffer of its own: its work
    // space, then its blocks one after the other. One allocation a thread, in huge pages
    // and unwritten (host/common/aligned.h): a buffer a block cost a new process about
    // 10 ms of page faults.
    struct Placed {
        const uint8_t* data;
        size_t size;
    };
    std::vector<Placed> placed(blocks);
    const int threads = std::min(worker_threads(), blocks);
    std::vector<PlaneVector<uint8_t>> buffers(threads);
    run_parallel(threads, [&](int t) {
        const size_t mine = (blocks - t + threads - 1) / threads;
        PlaneVector<uint8_t>& buffer = buffers[t];
        buffer = buffer_pool().take();
        const size_t need = block_bytes + mine * zlib_bound(block_bytes);
        if (buffer.size() < need)
            buffer = {}; // emptied first: a growing resize copies nothing
        buffer.resize(need);
        uint8_t* out = buffer.data() + block_bytes;
        for (int b = t; b < blocks; b += threads) {
            const size_t size =
                encode_block(image, b * per_block, std::min(per_block, h - b * per_block), c, buffer.data(), out);
            placed[b] = {out, size};
            out += size;
        }
    });
    // The header, the offset table (each block's position in the file), then each block
    // led by its first scanline and its size.
    const std::vector<uint8_t> header = exr_header(w, h);
    size_t size = header.size() + sizeof(uint64_t) * blocks;
    std::vector<uint8_t> table;
    for (const Placed& block : placed) {
        put_le<uint64_t>(table, size);
        size += 8 + block.size;
    }
    EncodedFile file;
    file.data.resize(size);
    file.size = size;
    uint8_t* p = file.data.data();
    std::memcpy(p, header.data(), header.size());
    p += header.size();
    std::memcpy(p, table.data(), table.size());
    p += table.size();
    std::vector<uint8_t> lead;
    for (int b = 0; b < blocks; ++b) {
        lead.clear();
        put_le<int32_t>(lead, b * per_block);
        put_le<int32_t>(lead, static_cast<int32_t>(placed[b].size));
        std::memcpy(p, lead.data(), 8);
        std::memcpy(p + 8, placed[b].data, placed[b].size);
        p += 8 + placed[b].size;
    }
    for (PlaneVector<uint8_t>& buffer : buffers)
        buffer_pool().give_back(std::move(buffer));
    return file;
}

} // namespace clshade
