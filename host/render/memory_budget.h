// The memory a render's pixel buffers need, checked against --max-memory before anything
// is allocated; `clshade render`, `shade` and `batch` use the same count.
#pragma once

#include "host/opencl/engine_layer.h"

#include <cstddef>
#include <string>

#include "host/image/image.h"

namespace clshade {

struct RenderBuffers {
    int width = 0, height = 0;
    bool barycentrics = false;  // the G-buffer keeps them (per-vertex and compare modes)
    PixelFormat format = PixelFormat::Rgba8;
    bool gbuffer_file = false;  // --gbuffer-out: the interleaved EXR rows
    bool reference = false;     // --reference: a float copy and the double reference
    bool tangents = false;      // the G-buffer's tangent planes (surface mapping, per-pixel path)
};

// Throws InputError when the buffers exceed `limit` bytes: "WHAT: WxH would need N MiB
// (G-buffer ..., image ...), more than the memory limit of M MiB (--max-memory)".
void check_memory(const RenderBuffers& buffers, size_t limit, const std::string& what);

} // namespace clshade
