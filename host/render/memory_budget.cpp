#include "host/render/memory_budget.h"

#include "host/common/errors.h"
#include "host/gbuffer/gbuffer.h"

namespace clshade {

void check_memory(const RenderBuffers& b, size_t limit, const std::string& what)
{
    const size_t gbuffer = GBuffer::bytes_for(b.width, b.height, b.barycentrics, b.tangents);
    const size_t pixels = GBuffer::bytes_for(b.width, b.height, false) / (9 * 4); // padded rows
    const size_t image = pixels * (b.format == PixelFormat::Float ? 16 : 4);
    const size_t exr = b.gbuffer_file ? static_cast<size_t>(b.width) * b.height * (b.tangents ? 14 : 10) * 4 : 0;
    const size_t reference = b.reference ? pixels * (16 + 4 * 8 + 1) : 0; // 4 doubles and a flag
    const size_t total = gbuffer + image + exr + reference;
    if (total > limit)
        throw input_error(what, ": ", b.width, "x", b.height, " would need ", total >> 20, " MiB (G-buffer ",
                          gbuffer >> 20, " MiB, image ", image >> 20, " MiB",
                          exr ? ", G-buffer file " + std::to_string(exr >> 20) + " MiB" : "",
                          reference ? ", reference " + std::to_string(reference >> 20) + " MiB" : "",
                          "), more than the memory limit of ", limit >> 20, " MiB (--max-memory)");
}

} // namespace clshade
