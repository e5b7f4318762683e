// The rasterizer's drawing paths against a brute-force reference. Triangles with a small
// vertex extent (at most 64 pixels) are drawn four pixels at a time with 32-bit edge
// functions, larger ones by exact row spans in 64 bits, those of masked materials pixel by
// pixel: whichever path draws a triangle, it must cover exactly the pixels the reference
// covers (every pixel centre tested against the snapped triangle with the top-left rule),
// the nearest triangle must win, and the resolved attributes must match the reference's
// barycentric interpolation.
#include <gtest/gtest.h>

#include <random>

#include <glm/gtc/matrix_transform.hpp>

#include "host/gbuffer/gbuffer.h"
#include "host/raster/rasterizer.h"

namespace clshade {
namespace {

// A triangle in window coordinates (pixels, row 0 at the top) at a constant depth.
struct WindowTriangle {
    glm::dvec2 p[3];
    double depth; // view-space z, in (-1, 0)
};

// Random triangles of every size at vertex positions on a 1/64-pixel grid (exact in
// float and after snapping to 1/256), some vertices exactly on pixel centres; each at its
// own depth, so that the nearest one at a pixel is never in doubt.
std::vector<WindowTriangle> random_triangles(int w, int h, int count, uint32_t seed)
{
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    auto grid = [&](double v) { return std::round(v * 64) / 64; };
    std::vector<WindowTriangle> out;
    for (int i = 0; i < count; ++i) {
        // Extents from a fraction of a pixel to several times the image.
        const double size = std::pow(2.0, -1.0 + 10.0 * unit(rng));
        const glm::dvec2 centre(unit(rng) * w, unit(rng) * h);
        WindowTriangle t;
        for (auto& p : t.p) {
            p = centre + size * glm::dvec2(unit(rng) - 0.5, unit(rng) - 0.5);
            if (unit(rng) < 0.2) // on a pixel centre
                p = glm::floor(p) + 0.5;
            p = glm::dvec2(grid(p.x), grid(p.y));
        }
        t.depth = -0.05 - 0.9 * (i + 0.5) / count;
        out.push_back(t);
    }
    std::shuffle(out.begin(), out.end(), rng);
    return out;
}

// The mesh of the triangles under glm::ortho(0, w, h, 0, 0, 1), which maps the view-space
// point (x, y, z) to window coordinates (x, y); uv carries the window position / 1024.
RasterMesh mesh_of(const std::vector<WindowTriangle>& triangles)
{
    RasterMesh m;
    for (const WindowTriangle& t : triangles) {
        for (const glm::dvec2& p : t.p) {
            m.indices.push_back(static_cast<uint32_t>(m.positions.size()));
            m.positions.emplace_back(p.x, p.y, t.depth);
            m.normals.emplace_back(0, 0, 1);
            m.uvs.emplace_back(p.x / 1024, p.y / 1024);
        }
        m.triangle_material.push_back(static_cast<uint32_t>(m.triangle_material.size()));
        m.triangle_cull_back.push_back(0);
    }
    return m;
}

// Whether the pixel centre c is inside t (snapped to 1/256 pixel) by OpenGL's rules: the
// edge functions of the triangle oriented to a positive area, a centre on an edge inside
// only when the edge is a top edge (horizontal, the interior below it) or a left edge.
bool reference_covers(const WindowTriangle& t, glm::dvec2 c, glm::dvec3* weights)
{
    int64_t x[3], y[3];
    for (int k = 0; k < 3; ++k)
        x[k] = std::llround(t.p[k].x * 256), y[k] = std::llround(t.p[k].y * 256);
    int64_t area = (x[1] - x[0]) * (y[2] - y[0]) - (y[1] - y[0]) * (x[2] - x[0]);
    if (area == 0)
        return false;
    int order[3] = {0, 1, 2};
    if (area < 0)
        std::swap(order[1], order[2]), area = -area;
    const int64_t px = std::llround(c.x * 256), py = std::llround(c.y * 256);
    double e[3];
    for (int k = 0; k < 3; ++k) {
        const int a = order[(k + 1) % 3], b = order[(k + 2) % 3];
        const int64_t dx = x[b] - x[a], dy = y[b] - y[a];
        const int64_t v = dx * (py - y[a]) - dy * (px - x[a]);
        const bool top_left = dy < 0 || (dy == 0 && dx > 0);
        if (v < 0 || (v == 0 && !top_left))
            return false;
        e[order[k]] = static_cast<double>(v);
    }
    *weights = glm::dvec3(e[0], e[1], e[2]) / static_cast<double>(area);
    return true;
}

// The rasterizer's coverage index counts, per 16-pixel chunk, the pixels its material
// plane covers (padding included), and the largest material among them.
void expect_index_matches_planes(const GBuffer& g, const CoverageIndex& index)
{
    ASSERT_TRUE(index.fits(g));
    size_t total = 0, wrong = 0;
    uint32_t max_material = 0;
    for (int y = 0; y < g.height; ++y)
        for (int x0 = 0; x0 < g.stride; x0 += kChunk) {
            int covered = 0;
            for (int k = 0; k < kChunk; ++k) {
                const uint32_t m = g.material[g.index(x0 + k, y)];
                if (m != kNoMaterial)
                    ++covered, max_material = std::max(max_material, m);
            }
            total += covered;
            if (index.covered[index.chunk(x0, y)] != covered && ++wrong <= 5)
                ADD_FAILURE() << "chunk at (" << x0 << ", " << y << "): index "
                              << int(index.covered[index.chunk(x0, y)]) << ", planes " << covered;
        }
    EXPECT_EQ(wrong, 0u);
    EXPECT_EQ(index.pixels_covered, total);
    EXPECT_EQ(index.max_material, max_material);
    EXPECT_GT(total, 0u);
}

void expect_matches_reference(int w, int h, int count, uint32_t seed, const FragmentMask* mask)
{
    const std::vector<WindowTriangle> triangles = random_triangles(w, h, count, seed);
    const RasterMesh mesh = mesh_of(triangles);
    GBuffer g;
    g.allocate(w, h, true, size_t(1) << 30);
    CoverageIndex coverage;
    rasterize(mesh, glm::ortho(0.0, double(w), double(h), 0.0, 0.0, 1.0), g, 2, mask, &coverage);
    expect_index_matches_planes(g, coverage);
    size_t wrong = 0, covered = 0;
    double max_uv = 0;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            // The nearest covering triangle (depths are distinct).
            uint32_t nearest = kNoMaterial;
            glm::dvec3 weights(0), wk;
            for (size_t t = 0; t < triangles.size(); ++t)
                if (reference_covers(triangles[t], glm::dvec2(x + 0.5, y + 0.5), &wk) &&
                    (nearest == kNoMaterial || triangles[t].depth > triangles[nearest].depth))
                    nearest = static_cast<uint32_t>(t), weights = wk;
            const size_t i = g.index(x, y);
            if (g.material[i] != nearest) {
                if (++wrong <= 5)
                    ADD_FAILURE() << "pixel (" << x << ", " << y << "): triangle " << g.material[i] << ", expected "
                                  << nearest;
                continue;
            }
            if (nearest == kNoMaterial)
                continue;
            ++covered;
            EXPECT_EQ(g.triangle[i], nearest);
            glm::dvec2 uv(0);
            for (int k = 0; k < 3; ++k)
                uv += weights[k] * glm::dvec2(mesh.uvs[3 * nearest + k]);
            max_uv = std::max({max_uv, std::fabs(g.u[i] - uv.x), std::fabs(g.v[i] - uv.y)});
            EXPECT_NEAR(g.pz[i], triangles[nearest].depth, 1e-6);
        }
    EXPECT_EQ(wrong, 0u) << "pixels whose triangle differs from the reference's";
    EXPECT_GT(covered, static_cast<size_t>(w) * h / 2);
    // uv spans about 1 over 1024 pixels: 1e-6 is a thousandth of a pixel.
    EXPECT_LT(max_uv, 1e-6);
}

TEST(RasterPaths, SmallAndLargeTrianglesMatchTheReference)
{
    // Odd sizes: partial tiles and row padding.
    expect_matches_reference(203, 157, 400, 1, nullptr);
    expect_matches_reference(64, 64, 150, 2, nullptr);
}

// A mask that never discards takes the per-pixel path for every triangle: the same image.
TEST(RasterPaths, MaskedPathMatchesTheReference)
{
    FragmentMask keep;
    keep.has_mask.assign(400, 1);
    keep.discard = [](uint32_t, float, float) { return false; };
    expect_matches_reference(203, 157, 400, 1, &keep);
}

// A mask that discards half the fragments: the index counts what is left.
TEST(RasterPaths, CoverageIndexCountsWhatMasksLeave)
{
    const int w = 203, h = 157;
    const RasterMesh mesh = mesh_of(random_triangles(w, h, 300, 3));
    FragmentMask half;
    half.has_mask.assign(300, 1);
    half.discard = [](uint32_t material, float u, float) { return (material + static_cast<int>(u * 4096)) % 2 == 0; };
    GBuffer g;
    g.allocate(w, h, false, size_t(1) << 30);
    CoverageIndex coverage;
    rasterize(mesh, glm::ortho(0.0, double(w), double(h), 0.0, 0.0, 1.0), g, 2, &half, &coverage);
    expect_index_matches_planes(g, coverage);
    GBuffer unmasked;
    unmasked.allocate(w, h, false, size_t(1) << 30);
    CoverageIndex unmasked_coverage;
    rasterize(mesh, glm::ortho(0.0, double(w), double(h), 0.0, 0.0, 1.0), unmasked, 2, nullptr, &unmasked_coverage);
    // Discarded fragments let deeper triangles through, but some pixels have none left.
    EXPECT_LT(coverage.pixels_covered, unmasked_coverage.pixels_covered);
    // And index_coverage builds the same index from the planes alone.
    const CoverageIndex rebuilt = index_coverage(g);
    EXPECT_EQ(rebuilt.covered, coverage.covered);
    EXPECT_EQ(rebuilt.max_material, coverage.max_material);
    EXPECT_EQ(rebuilt.pixels_covered, coverage.pixels_covered);
}

} // namespace
} // namespace clshade
