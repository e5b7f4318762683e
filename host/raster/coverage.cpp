#include "host/raster/coverage.h"

#include <algorithm>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "host/common/errors.h"
#include "host/common/parallel.h"

namespace clshade {

static_assert(kChunk == 16, "scan_chunk reads 16 pixels");

void CoverageIndex::reset(const GBuffer& g)
{
    CLS_CHECK_OP(g.stride % kChunk, ==, 0);
    chunks_x = g.stride / kChunk;
    rows = g.height;
    covered.assign(g.plane_size() / kChunk, 0);
    max_material = 0;
    pixels_covered = 0;
}

ChunkScan scan_chunk(const uint32_t* m)
{
    ChunkScan r;
#if defined(__SSE2__)
    // m + 1 maps kNoMaterial (all ones) to 0 and every material to itself + 1, so the
    // largest m + 1 is the largest covered material + 1 (0 when none). SSE2 has no
    // unsigned max: biasing by 2^31 lets the signed compare pick it.
    const __m128i none = _mm_set1_epi32(-1), one = _mm_set1_epi32(1);
    const __m128i bias = _mm_set1_epi32(static_cast<int>(0x80000000u));
    __m128i v[4], top = bias; // biased 0
    for (int i = 0; i < 4; ++i) {
        v[i] = _mm_load_si128(reinterpret_cast<const __m128i*>(m) + i);
        const __m128i w = _mm_xor_si128(_mm_add_epi32(v[i], one), bias);
        const __m128i greater = _mm_cmpgt_epi32(w, top);
        top = _mm_or_si128(_mm_and_si128(greater, w), _mm_andnot_si128(greater, top));
    }
    alignas(16) uint32_t lanes[4];
    _mm_store_si128(reinterpret_cast<__m128i*>(lanes), top);
    uint32_t top_plus_one = 0;
    for (uint32_t lane : lanes)
        top_plus_one = std::max(top_plus_one, lane ^ 0x80000000u);
    r.max_material = top_plus_one == 0 ? 0 : top_plus_one - 1;
    const __m128i e01 = _mm_packs_epi32(_mm_cmpeq_epi32(v[0], none), _mm_cmpeq_epi32(v[1], none));
    const __m128i e23 = _mm_packs_epi32(_mm_cmpeq_epi32(v[2], none), _mm_cmpeq_epi32(v[3], none));
    // One bit a pixel (uncovered), then the covered count by a 16-bit popcount in plain
    // arithmetic (without -mpopcnt, __builtin_popcount is a library call).
    unsigned x = static_cast<unsigned>(_mm_movemask_epi8(_mm_packs_epi16(e01, e23)));
    x = x - ((x >> 1) & 0x5555u);
    x = (x & 0x3333u) + ((x >> 2) & 0x3333u);
    x = (x + (x >> 4)) & 0x0F0Fu;
    r.covered = 16 - static_cast<int>((x + (x >> 8)) & 0x1Fu);
#else
    for (int k = 0; k < 16; ++k)
        if (m[k] != kNoMaterial) {
            ++r.covered;
            r.max_material = std::max(r.max_material, m[k]);
        }
#endif
    return r;
}

CoverageIndex index_coverage(const GBuffer& g)
{
    CoverageIndex index;
    index.reset(g);
    const int threads = std::min(worker_threads(), std::max(g.height, 1));
    struct Band {
        uint32_t max_material = 0;
        size_t covered = 0;
    };
    std::vector<Band> bands(threads);
    run_parallel(threads, [&](int t) {
        const int y0 = g.height * t / threads, y1 = g.height * (t + 1) / threads;
        Band& band = bands[t];
        for (int y = y0; y < y1; ++y)
            for (int x = 0; x < g.stride; x += kChunk) {
                const ChunkScan s = scan_chunk(&g.material[g.index(x, y)]);
                index.covered[index.chunk(x, y)] = static_cast<uint8_t>(s.covered);
                band.covered += s.covered;
                band.max_material = std::max(band.max_material, s.max_material);
            }
    });
    for (const Band& b : bands) {
        index.pixels_covered += b.covered;
        index.max_material = std::max(index.max_material, b.max_material);
    }
    return index;
}

} // namespace clshade
