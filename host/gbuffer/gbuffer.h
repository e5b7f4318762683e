// The G-buffer: what the rasterizer resolved at every pixel, as separate planes
// (structure of arrays), the layout the shading kernels read at full vector width.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>

#include "host/common/aligned.h"
#include "kernels/layout.h"

namespace clshade {

// Pixels per work-item chunk in the shading kernels; every plane's rows are padded to a
// multiple of it, and padding pixels are uncovered.
inline constexpr int kChunk = CLS_CHUNK_PIXELS;

// Sentinel of the material plane: nothing covers this pixel (same as CLS_NO_MATERIAL).
inline constexpr uint32_t kNoMaterial = CLS_NO_MATERIAL;

// What GBuffer::allocate writes into the planes: Uncovered marks every pixel uncovered;
// Unwritten leaves them as the memory was, for a caller that writes every pixel of every
// plane before anything reads one (rasterize() does), so that a new G-buffer's pages are
// touched once, by the rasterizer, not first by allocate.
enum class PlaneFill { Uncovered, Unwritten };

struct GBuffer {
    int width = 0;
    int height = 0;
    int stride = 0; // pixels per row in every plane: width rounded up to kChunk

    // View-space position and interpolated (not renormalised) normal.
    PlaneVector<float> px, py, pz, nx, ny, nz;
    // Texture coordinates (zero where the mesh has none).
    PlaneVector<float> u, v;
    // Index into the scene's materials; kNoMaterial where nothing covers the pixel.
    PlaneVector<uint32_t> material;
    // Only when allocated with barycentrics (per-vertex shading): the index of the
    // triangle that covers the pixel in the rasterized mesh, and its perspective-correct
    // barycentric weights of the triangle's second and third vertices.
    PlaneVector<uint32_t> triangle;
    PlaneVector<float> b1, b2;
    // Only when allocated with tangents (some material uses surface mapping): the
    // interpolated tangent (host/mesh/tangents.h) in the space of the normal, not
    // renormalised, and its handedness tw (+-1: the bitangent is tw * cross(N, T)).
    PlaneVector<float> tx, ty, tz, tw;

    bool has_barycentrics() const { return !triangle.empty(); }
    bool has_tangents() const { return !tx.empty(); }
    size_t index(int x, int y) const { return static_cast<size_t>(y) * stride + x; }
    size_t plane_size() const { return static_cast<size_t>(stride) * height; }
    bool covered(size_t i) const { return material[i] != kNoMaterial; }

    // Sizes every plane for width x height and marks every pixel uncovered (or, with
    // PlaneFill::Unwritten, leaves the planes unwritten). Throws InputError (before
    // allocating) when the planes would not fit in max_bytes.
    void allocate(int width, int height, bool with_barycentrics, size_t max_bytes, bool with_tangents = false,
                  PlaneFill fill = PlaneFill::Uncovered);

    // Bytes the planes of a width x height G-buffer take.
    static size_t bytes_for(int width, int height, bool with_barycentrics, bool with_tangents = false);
};

// Writes the G-buffer as a multi-channel float OpenEXR file with channels P.X P.Y P.Z,
// N.X N.Y N.Z, UV.U UV.V, A (1 where covered) and material, and with tangents T.X T.Y T.Z
// T.W. Written to a temporary file
// and renamed, so the file is whole or absent. Throws InputError when it cannot write.
void write_gbuffer_exr(const GBuffer& gbuffer, const std::filesystem::path& file);

// Reads a G-buffer from an OpenEXR file with the channels above (`material` may be
// absent: 0 where covered; UV may be absent: 0; T.X T.Y T.Z T.W optional, all four or
// none: without them the G-buffer has no tangent planes). A pixel is covered where A >= 0.5.
// Throws InputError naming the file and what is missing or wrong.
GBuffer read_gbuffer_exr(const std::filesystem::path& file, size_t max_bytes);

} // namespace clshade
