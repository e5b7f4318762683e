// Planes filled over the cores. A new plane's pages are zeroed by the system at their first
// touch, on the touching thread: filled by one thread, a plane takes all of its page faults
// there (a 1080p float image is 33 MB of them, a G-buffer 75 MB).
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <vector>

#include "host/common/parallel.h"

namespace clshade {

// `bytes` bytes from `data`, each to be set to `value`.
struct FillRange {
    void* data;
    size_t bytes;
    uint8_t value;
};

// Fills every range, the worker threads taking 2 MiB blocks in turn (a huge page each where
// the ranges are 2 MiB aligned, as host/common/aligned.h allocates them).
inline void fill_in_parallel(const std::vector<FillRange>& ranges)
{
    constexpr size_t kBlock = size_t(2) << 20;
    std::vector<FillRange> blocks;
    for (const FillRange& r : ranges)
        for (size_t offset = 0; offset < r.bytes; offset += kBlock)
            blocks.push_back({static_cast<uint8_t*>(r.data) + offset, std::min(kBlock, r.bytes - offset), r.value});
    if (blocks.empty())
        return;
    const int threads = std::min(worker_threads(), static_cast<int>(blocks.size()));
    run_parallel(threads, [&](int t) {
        for (size_t b = t; b < blocks.size(); b += threads)
            std::memset(blocks[b].data, blocks[b].value, blocks[b].bytes);
    });
}

} // namespace clshade
