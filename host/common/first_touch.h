// Fresh memory's page faults taken in one pass over the cores. The system zeroes a page at
// its first touch, on the touching thread; a plane written by one thread (an image's
// zeroing) takes all of its faults on that thread.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <vector>

#include "host/common/parallel.h"

namespace clshade {

struct MemoryRange {
    void* data;
    size_t bytes;
};

// Sets every byte of `ranges` to 0, the worker threads taking 2 MiB blocks in turn (a huge
// page each where the ranges are 2 MiB aligned, as host/common/aligned.h allocates them).
inline void zero_in_parallel(const std::vector<MemoryRange>& ranges)
{
    constexpr size_t kBlock = size_t(2) << 20;
    std::vector<MemoryRange> blocks;
    for (const MemoryRange& r : ranges)
        for (size_t offset = 0; offset < r.bytes; offset += kBlock)
            blocks.push_back({static_cast<uint8_t*>(r.data) + offset, std::min(kBlock, r.bytes - offset)});
    if (blocks.empty())
        return;
    const int threads = std::min(worker_threads(), static_cast<int>(blocks.size()));
    run_parallel(threads, [&](int t) {
        for (size_t b = t; b < blocks.size(); b += threads)
            std::memset(blocks[b].data, 0, blocks[b].bytes);
    });
}

} // namespace clshade
