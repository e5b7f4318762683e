#include "host/gbuffer/gbuffer.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <vector>

#include "host/common/errors.h"
#include "host/common/parallel_fill.h"

namespace clshade {
namespace {

int padded_stride(int width) { return (width + kChunk - 1) / kChunk * kChunk; }

} // namespace

size_t GBuffer::bytes_for(int width, int height, bool with_barycentrics, bool with_tangents)
{
    size_t planes = 9 + (with_barycentrics ? 3 : 0) + (with_tangents ? 4 : 0);
    return static_cast<size_t>(padded_stride(width)) * static_cast<size_t>(height) * planes * 4;
}

void GBuffer::allocate(int w, int h, bool with_barycentrics, size_t max_bytes, bool with_tangents, PlaneFill fill)
{
    CLS_CHECK(w > 0 && h > 0);
    size_t bytes = bytes_for(w, h, with_barycentrics, with_tangents);
    if (bytes > max_bytes)
        throw input_error("image size ", w, "x", h, ": the G-buffer would need ", bytes >> 20,
                          " MiB, more than the memory limit of ", max_bytes >> 20,
                          " MiB (--max-memory)");
    // The size is set once every plane has it: a failed allocation leaves a G-buffer that
    // no caller takes for one of this size.
    width = height = stride = 0;
    const size_t n = static_cast<size_t>(padded_stride(w)) * static_cast<size_t>(h);
    std::vector<PlaneVector<float>*> floats = {&px, &py, &pz, &nx, &ny, &nz, &u, &v};
    std::vector<PlaneVector<uint32_t>*> words = {&material};
    if (with_barycentrics) {
        floats.push_back(&b1);
        floats.push_back(&b2);
        words.push_back(&triangle);
    } else {
        triangle.clear();
        b1.clear();
        b2.clear();
    }
    for (PlaneVector<float>* t : {&tx, &ty, &tz, &tw}) {
        if (with_tangents)
            floats.push_back(t);
        else
            t->clear();
    }
    // From empty planes, so that each allocation is n elements and nothing is copied.
    const auto size = [n](auto* plane) {
        if (plane->size() != n) {
            *plane = {};
            plane->resize(n);
        }
    };
    for (PlaneVector<float>* plane : floats)
        size(plane);
    for (PlaneVector<uint32_t>* plane : words)
        size(plane);
    if (fill == PlaneFill::Uncovered) {
        // Every float 0 and every word kNoMaterial (all bits set), over the cores
        // (host/common/parallel_fill.h).
        static_assert(kNoMaterial == 0xFFFFFFFFu, "kNoMaterial is filled byte by byte");
        std::vector<FillRange> ranges;
        for (PlaneVector<float>* plane : floats)
            ranges.push_back({plane->data(), n * sizeof(float), 0});
        for (PlaneVector<uint32_t>* plane : words)
            ranges.push_back({plane->data(), n * sizeof(uint32_t), 0xFF});
        fill_in_parallel(ranges);
    }
    width = w;
    height = h;
    stride = padded_stride(w);
}

} // namespace clshade
