// The coverage index of a G-buffer: how many pixels of each 16-pixel chunk anything
// covers, and the largest material index among them. The shader reads it instead of the
// material plane to list the chunks the kernel shades and to fill the others with the
// background, so a frame that covers 10 % of its pixels costs about 10 % to shade.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "host/gbuffer/gbuffer.h"

namespace clshade {

struct CoverageIndex {
    int chunks_x = 0; // chunks per row: the G-buffer's stride / kChunk
    int rows = 0;     // the G-buffer's height
    // Per chunk, row-major: the covered pixels among its kChunk (0 to 16).
    std::vector<uint8_t> covered;
    uint32_t max_material = 0; // the largest material index of a covered pixel (0 if none)
    size_t pixels_covered = 0;

    // Whether this index has the shape of g's chunks (not whether its counts are g's).
    bool fits(const GBuffer& g) const
    {
        return chunks_x * kChunk == g.stride && rows == g.height && covered.size() == g.plane_size() / kChunk;
    }
    void reset(const GBuffer& g);
    size_t chunk(int x, int y) const { return static_cast<size_t>(y) * chunks_x + x / kChunk; }
};

// Builds the index of any G-buffer from its material plane (4 bytes a pixel, read once by
// every core). The rasterizer builds the same index as it writes the planes
// (rasterize's `coverage`), which costs it nothing measurable.
CoverageIndex index_coverage(const GBuffer& g);

// The covered-pixel count and largest material of the 16 pixels at `material` (16-byte
// aligned). Material kNoMaterial is uncovered.
struct ChunkScan {
    int covered = 0;
    uint32_t max_material = 0;
};
ChunkScan scan_chunk(const uint32_t* material);

} // namespace clshade
