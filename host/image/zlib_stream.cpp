#include "host/image/zlib_stream.h"

#include <cstdint>
#include <new>
#include <vector>

#include <isa-l/igzip_lib.h>
#include <libdeflate.h>

#include "host/common/errors.h"

namespace clshade {

size_t zlib_compress(const uint8_t* in, size_t n, ZlibEncoder e, uint8_t* out, size_t capacity)
{
    CLS_CHECK(capacity >= zlib_bound(n));
    if (e == ZlibEncoder::Libdeflate12) {
        libdeflate_compressor* z = libdeflate_alloc_compressor(12);
        if (!z)
            throw std::bad_alloc();
        const size_t size = libdeflate_zlib_compress(z, in, n, out, capacity);
        libdeflate_free_compressor(z);
        CLS_CHECK(size > 0);
        return size;
    }
    CLS_CHECK(n < UINT32_MAX && capacity < UINT32_MAX); // igzip counts in 32 bits
    isal_zstream s;
    isal_deflate_stateless_init(&s);
    if (e == ZlibEncoder::Igzip1) {
        // Level 1 works in a buffer of its own: one a thread, kept. Level 0 needs none.
        thread_local std::vector<uint8_t> level_buffer(ISAL_DEF_LVL1_DEFAULT);
        s.level = 1;
        s.level_buf = level_buffer.data();
        s.level_buf_size = static_cast<uint32_t>(level_buffer.size());
    }
    s.gzip_flag = IGZIP_ZLIB;
    s.next_in = const_cast<uint8_t*>(in);
    s.avail_in = static_cast<uint32_t>(n);
    s.next_out = out;
    s.avail_out = static_cast<uint32_t>(capacity);
    s.end_of_stream = 1;
    s.flush = NO_FLUSH;
    CLS_CHECK_OP(isal_deflate_stateless(&s), ==, COMP_OK);
    return s.total_out;
}

} // namespace clshade
