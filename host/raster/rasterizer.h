// The host rasterizer: triangles in view space -> G-buffer, following OpenGL's rules.
//
// Pixel centres at (x + 0.5, y + 0.5); vertices snapped to 1/256 pixel and edges tested
// with exact integer arithmetic under the top-left fill rule (in image coordinates, row 0
// at the top), so a pixel on an edge shared by two triangles belongs to exactly one;
// perspective-correct barycentrics; clipping against the near plane (and a guard band
// far outside the image, which changes no pixel); depth test LESS on NDC depth (float), with
// fragments beyond the far plane discarded; optional back-face culling per triangle
// (front faces are counter-clockwise in OpenGL's window coordinates).
//
// Work is binned into 64x64-pixel screen tiles and the tiles are shared by the worker
// threads (taken one at a time, so both cores stay busy). Each tile keeps a small
// visibility buffer (depth and what covers each pixel): triangles whose vertices span at
// most 64 pixels (nearly all of a detailed mesh) are drawn four pixels at a time with
// 32-bit edge functions, larger ones by exact 64-bit row spans, masked ones pixel by
// pixel. The tile is then resolved: the perspective-correct barycentrics of each visible
// pixel come from its triangle's exact edge functions, and every plane is written exactly
// once per pixel (streaming stores, row by row). Nothing is allocated per pixel or per
// triangle; the result does not depend on the thread count.
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

#include <glm/glm.hpp>

#include "host/raster/coverage.h"
#include "host/gbuffer/gbuffer.h"

namespace clshade {

// Every object of a scene in one indexed triangle list, in view space.
struct RasterMesh {
    std::vector<glm::vec3> positions; // view space
    std::vector<glm::vec3> normals;   // view space (normal matrix applied), any length
    std::vector<glm::vec2> uvs;
    // Empty, or per vertex: the tangent in view space (the model-view matrix's upper 3x3
    // applied) and its handedness in w (host/mesh/tangents.h). Interpolated into the
    // G-buffer's tangent planes when it has them.
    std::vector<glm::vec4> tangents;
    std::vector<uint32_t> indices;           // three per triangle
    std::vector<uint32_t> triangle_material; // one per triangle
    std::vector<uint8_t> triangle_cull_back; // one per triangle: 1 culls its back face

    size_t triangle_count() const { return indices.size() / 3; }
};

// Decides per fragment whether a masked material discards it (GLSL's discard): called
// with the material index and the fragment's interpolated texture coordinates; returns
// true to discard. Materials without a mask are never asked (see has_mask).
struct FragmentMask {
    std::vector<uint8_t> has_mask; // per material
    std::function<bool(uint32_t material, float u, float v)> discard;
};

struct RasterStats {
    size_t triangles_in = 0;      // triangles submitted
    size_t triangles_clipped = 0; // triangles that crossed the near plane or guard band
    size_t pixels_covered = 0;
};

// Rasterizes `mesh` with `projection` (view space -> clip space) into `out`, which must be
// allocated (its size is the viewport) and is overwritten, every element of every plane
// (so it may be allocated with PlaneFill::Unwritten); a G-buffer with tangent planes
// needs a mesh with tangents. `threads` workers (0: all
// cores). `mask` may be null. `coverage`, when not null, receives the coverage index of
// `out` (host/raster/coverage.h), built as the planes are written.
RasterStats rasterize(const RasterMesh& mesh, const glm::dmat4& projection, GBuffer& out, int threads = 0,
                      const FragmentMask* mask = nullptr, CoverageIndex* coverage = nullptr);

} // namespace clshade
