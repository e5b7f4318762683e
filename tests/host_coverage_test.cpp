// The coverage index (host/raster/coverage.h) against counts taken pixel by pixel.
#include <gtest/gtest.h>

#include <random>

#include "host/raster/coverage.h"

namespace clshade {
namespace {

// scan_chunk on hand-picked chunks: none covered, all covered, the extreme material
// indices (kNoMaterial - 1 is the largest material a chunk can hold).
TEST(CoverageIndex, ScanChunkCountsAndFindsTheLargestMaterial)
{
    alignas(16) uint32_t m[16];
    std::fill(m, m + 16, kNoMaterial);
    ChunkScan s = scan_chunk(m);
    EXPECT_EQ(s.covered, 0);
    EXPECT_EQ(s.max_material, 0u);
    std::fill(m, m + 16, 0u);
    s = scan_chunk(m);
    EXPECT_EQ(s.covered, 16);
    EXPECT_EQ(s.max_material, 0u);
    m[3] = kNoMaterial - 1, m[9] = kNoMaterial, m[15] = 0x80000000u;
    s = scan_chunk(m);
    EXPECT_EQ(s.covered, 15);
    EXPECT_EQ(s.max_material, kNoMaterial - 1);
    m[3] = 7;
    s = scan_chunk(m);
    EXPECT_EQ(s.max_material, 0x80000000u);
}

// index_coverage on random material planes (every coverage density, padding included)
// counts each chunk's covered pixels and finds the largest material.
TEST(CoverageIndex, IndexOfRandomPlanesMatchesPixelCounts)
{
    std::mt19937 rng(11);
    for (int trial = 0; trial < 6; ++trial) {
        GBuffer g;
        g.allocate(37 + 29 * trial, 5 + 7 * trial, false, size_t(1) << 30);
        const double density = trial / 5.0;
        std::uniform_real_distribution<double> unit(0, 1);
        std::uniform_int_distribution<uint32_t> material(0, 1000u << trial);
        uint32_t max_material = 0;
        size_t covered = 0;
        for (int y = 0; y < g.height; ++y)
            for (int x = 0; x < g.width; ++x)
                if (unit(rng) < density) {
                    const uint32_t m = material(rng);
                    g.material[g.index(x, y)] = m;
                    max_material = std::max(max_material, m);
                    ++covered;
                }
        const CoverageIndex index = index_coverage(g);
        ASSERT_TRUE(index.fits(g));
        EXPECT_EQ(index.pixels_covered, covered);
        EXPECT_EQ(index.max_material, max_material);
        for (int y = 0; y < g.height; ++y)
            for (int x0 = 0; x0 < g.stride; x0 += kChunk) {
                int n = 0;
                for (int k = 0; k < kChunk; ++k)
                    n += g.covered(g.index(x0 + k, y));
                ASSERT_EQ(index.covered[index.chunk(x0, y)], n) << "chunk (" << x0 << ", " << y << ")";
            }
    }
}

} // namespace
} // namespace clshade
