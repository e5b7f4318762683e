// The tiled host rasterizer gives the same G-buffer, bit for bit, whatever the number of
// threads: tiles are resolved independently and each tile sees the triangles in
// submission order, so the depth test's ties break the same way.
#include <gtest/gtest.h>

#include <cstring>

#include <glm/gtc/matrix_transform.hpp>

#include "host/gbuffer/gbuffer.h"
#include "host/raster/rasterizer.h"
#include "tests/test_support.h"

namespace clshade {
namespace {

// Appends `m` placed by `model` (view space) to `out` with material `material`.
void append_object(RasterMesh& out, const Mesh& m, const glm::dmat4& model, uint32_t material, bool cull = false)
{
    const uint32_t first = static_cast<uint32_t>(out.positions.size());
    for (size_t i = 0; i < m.positions.size(); ++i) {
        out.positions.emplace_back(glm::dvec3(model * glm::dvec4(glm::dvec3(m.positions[i]), 1)));
        out.normals.emplace_back(glm::dmat3(model) * glm::dvec3(m.normals[i]));
        out.uvs.push_back(m.uvs[i]);
    }
    for (uint32_t index : m.indices)
        out.indices.push_back(first + index);
    out.triangle_material.insert(out.triangle_material.end(), m.triangle_count(), material);
    out.triangle_cull_back.insert(out.triangle_cull_back.end(), m.triangle_count(), cull ? 1 : 0);
}

// Spheres that overlap in depth, one culled, a floor crossing the near plane (clipped)
// and a quad far outside the guard band on one side.
RasterMesh scene()
{
    RasterMesh mesh;
    const Mesh sphere = make_uv_sphere(48, 96);
    append_object(mesh, sphere, glm::translate(glm::dmat4(1), glm::dvec3(0, 0, -4)), 0);
    append_object(mesh, sphere, glm::scale(glm::translate(glm::dmat4(1), glm::dvec3(0.8, 0.3, -4.5)), glm::dvec3(0.7)),
                  1);
    append_object(mesh, sphere,
                  glm::scale(glm::translate(glm::dmat4(1), glm::dvec3(-1.2, -0.5, -3.5)), glm::dvec3(0.5)), 2, true);
    const Mesh floor = test::make_quad(-20, -20, 20, 20, 8);
    append_object(
        mesh, floor,
        glm::rotate(glm::translate(glm::dmat4(1), glm::dvec3(0, -1.2, 0)), glm::radians(-90.0), glm::dvec3(1, 0, 0)),
        3);
    const Mesh far_quad = test::make_quad(-1, -1, 1, 1, 1);
    append_object(mesh, far_quad, glm::translate(glm::dmat4(1), glm::dvec3(1e6, 0, -3)), 4);
    return mesh;
}

template <typename Plane>
size_t differing(const Plane& a, const Plane& b)
{
    EXPECT_EQ(a.size(), b.size());
    size_t n = 0;
    for (size_t i = 0; i < a.size() && i < b.size(); ++i)
        n += std::memcmp(&a[i], &b[i], sizeof a[i]) != 0;
    return n;
}

// The planes of `g` (those it has), for bit-for-bit comparisons and garbage fills.
std::vector<PlaneVector<float>*> float_planes(GBuffer& g)
{
    return {&g.px, &g.py, &g.pz, &g.nx, &g.ny, &g.nz, &g.u, &g.v, &g.b1, &g.b2, &g.tx, &g.ty, &g.tz, &g.tw};
}

TEST(HostRasterParallel, OneAndSeveralThreadsGiveIdenticalGBuffers)
{
    const RasterMesh mesh = scene();
    const glm::dmat4 projection = glm::perspective(glm::radians(50.0), 333.0 / 211.0, 0.1, 100.0);
    for (bool barycentrics : {false, true}) {
        GBuffer one;
        one.allocate(333, 211, barycentrics, size_t(1) << 30);
        const RasterStats s1 = rasterize(mesh, projection, one, 1);
        EXPECT_GT(s1.pixels_covered, 333u * 211u / 2);
        EXPECT_GT(s1.triangles_clipped, 0u);
        for (int threads : {2, 3, 5}) {
            GBuffer many;
            many.allocate(333, 211, barycentrics, size_t(1) << 30, false, PlaneFill::Unwritten);
            // Start from garbage: the rasterizer must overwrite every pixel of every plane
            // (what PlaneFill::Unwritten relies on).
            for (PlaneVector<float>* plane : float_planes(many))
                std::fill(plane->begin(), plane->end(), 7.0f);
            for (auto* plane : {&many.material, &many.triangle})
                std::fill(plane->begin(), plane->end(), 3u);
            const RasterStats sn = rasterize(mesh, projection, many, threads);
            EXPECT_EQ(sn.pixels_covered, s1.pixels_covered) << threads << " threads";
            EXPECT_EQ(sn.triangles_clipped, s1.triangles_clipped) << threads << " threads";
            for (auto [a, b] : {std::pair{&one.px, &many.px}, {&one.py, &many.py}, {&one.pz, &many.pz},
                                {&one.nx, &many.nx}, {&one.ny, &many.ny}, {&one.nz, &many.nz},
                                {&one.u, &many.u}, {&one.v, &many.v}})
                EXPECT_EQ(differing(*a, *b), 0u) << threads << " threads";
            EXPECT_EQ(differing(one.material, many.material), 0u) << threads << " threads";
            if (barycentrics) {
                EXPECT_EQ(differing(one.triangle, many.triangle), 0u);
                EXPECT_EQ(differing(one.b1, many.b1), 0u);
                EXPECT_EQ(differing(one.b2, many.b2), 0u);
            }
        }
    }
}

// rasterize() writes every element of every plane, which PlaneFill::Unwritten relies on:
// planes that start from garbage end as those of a filled G-buffer, for sizes that are and
// are not multiples of a tile (64) or of a chunk (16), with tangent and barycentric planes,
// and for a mesh with no triangle.
TEST(HostRasterParallel, EveryElementOfEveryPlaneIsWritten)
{
    RasterMesh mesh = scene();
    mesh.tangents.assign(mesh.positions.size(), glm::vec4(0.6f, -0.8f, 0.0f, -1.0f));
    const RasterMesh empty;
    for (const RasterMesh* m : {static_cast<const RasterMesh*>(&mesh), &empty})
        for (auto [w, h] : {std::pair{64, 64}, {15, 1}, {130, 70}, {333, 211}})
            for (bool barycentrics : {false, true}) {
                const bool tangents = m == &mesh;
                const glm::dmat4 projection = glm::perspective(glm::radians(50.0), double(w) / h, 0.1, 100.0);
                GBuffer filled, garbage;
                filled.allocate(w, h, barycentrics, size_t(1) << 30, tangents);
                garbage.allocate(w, h, barycentrics, size_t(1) << 30, tangents, PlaneFill::Unwritten);
                for (PlaneVector<float>* plane : float_planes(garbage))
                    std::fill(plane->begin(), plane->end(), -7.5f);
                for (PlaneVector<uint32_t>* plane : {&garbage.material, &garbage.triangle})
                    std::fill(plane->begin(), plane->end(), 5u);
                rasterize(*m, projection, filled, 2);
                rasterize(*m, projection, garbage, 2);
                const std::string where = std::to_string(w) + "x" + std::to_string(h) + (m == &empty ? " empty" : "") +
                                          (barycentrics ? " barycentrics" : "");
                const std::vector<PlaneVector<float>*> a = float_planes(filled), b = float_planes(garbage);
                for (size_t k = 0; k < a.size(); ++k)
                    EXPECT_EQ(differing(*a[k], *b[k]), 0u) << where << ", float plane " << k;
                EXPECT_EQ(differing(filled.material, garbage.material), 0u) << where;
                EXPECT_EQ(differing(filled.triangle, garbage.triangle), 0u) << where;
                EXPECT_EQ(garbage.tx.size(), tangents ? garbage.plane_size() : 0u) << where;
            }
}

} // namespace
} // namespace clshade
