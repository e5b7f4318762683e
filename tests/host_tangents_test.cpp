// Tangent frames (host/mesh/tangents.h) against layouts whose tangents are known by hand,
// the G-buffer's tangent planes through the rasterizer, and their EXR channels.
#include <gtest/gtest.h>

#include <cmath>

#include <glm/gtc/matrix_transform.hpp>

#include "host/gbuffer/gbuffer.h"
#include "host/mesh/tangents.h"
#include "host/raster/rasterizer.h"
#include "host/testing/shapes.h"
#include "tests/test_support.h"

namespace clshade {
namespace {

TEST(Tangents, PlaneWithUAlongXHasTangentXAndRightHandedness)
{
    // make_quad: u grows with x and v with y, normal +z: T = dP/du = (1, 0, 0) exactly and
    // B = cross(N, T) = (0, 1, 0) = dP/dv, so w = +1.
    const Mesh m = with_tangents(test::make_quad(-1, -0.5f, 2, 1.5f, 3));
    ASSERT_EQ(m.positions.size(), 16u); // no vertex split
    for (const glm::vec4& t : m.tangents)
        EXPECT_EQ(t, glm::vec4(1, 0, 0, 1));
}

TEST(Tangents, RotatedUvsGiveTheRotatedTangent)
{
    // u along +y and v along -x: T = (0, 1, 0); B = cross(z, y) = (-1, 0, 0) = dP/dv: w = +1.
    Mesh q = test::make_quad(0, 0, 1, 1, 2);
    for (size_t i = 0; i < q.positions.size(); ++i)
        q.uvs[i] = glm::vec2(q.positions[i].y, 1 - q.positions[i].x);
    const Mesh m = with_tangents(q);
    for (const glm::vec4& t : m.tangents) {
        EXPECT_NEAR(t.x, 0, 1e-7);
        EXPECT_NEAR(t.y, 1, 1e-7);
        EXPECT_EQ(t.z, 0);
        EXPECT_EQ(t.w, 1);
    }
}

// Two unit squares side by side, x in [-1, 1], y in [0, 1], with u = |x| (the left half
// mirrored) and v = y.
Mesh mirrored_strip()
{
    Mesh m;
    for (int y = 0; y <= 1; ++y)
        for (int x = -1; x <= 1; ++x) {
            m.positions.emplace_back(float(x), float(y), 0.0f);
            m.normals.emplace_back(0.0f, 0.0f, 1.0f);
            m.uvs.emplace_back(std::fabs(float(x)), float(y));
        }
    // Vertex (x, y) is at index (y * 3 + x + 1); counter-clockwise seen from +z.
    m.indices = {0, 1, 4, 0, 4, 3, 1, 2, 5, 1, 5, 4};
    m.has_normals = m.has_uvs = true;
    return m;
}

TEST(Tangents, MirroredUvsGiveNegativeHandednessAndSplitTheMirrorLine)
{
    const Mesh m = with_tangents(mirrored_strip());
    // The two vertices on x = 0 (indices 1 and 4) touch faces of both handednesses: each
    // gets a copy, appended after the six originals.
    ASSERT_EQ(m.positions.size(), 8u);
    EXPECT_EQ(m.positions[6], glm::vec3(0, 0, 0));
    EXPECT_EQ(m.positions[7], glm::vec3(0, 1, 0));
    // Left half: u decreases with x, so T = dP/du = (-1, 0, 0); dP/dv = (0, 1, 0) and
    // cross(N, T) = (0, -1, 0): the bitangent needs w = -1.
    for (uint32_t v : {0u, 3u}) {
        EXPECT_EQ(m.tangents[v], glm::vec4(-1, 0, 0, -1)) << v;
    }
    // Right half: T = (1, 0, 0), w = +1.
    for (uint32_t v : {2u, 5u}) {
        EXPECT_EQ(m.tangents[v], glm::vec4(1, 0, 0, 1)) << v;
    }
    // Each face refers to the copy of its handedness: the left faces (0 and 1) to the
    // copies with w = -1, the right ones to the originals with w = +1.
    for (int f = 0; f < 4; ++f)
        for (int k = 0; k < 3; ++k) {
            const glm::vec4& t = m.tangents[m.indices[3 * f + k]];
            EXPECT_EQ(t.w, f < 2 ? -1.0f : 1.0f) << "face " << f;
            EXPECT_EQ(t.x, f < 2 ? -1.0f : 1.0f) << "face " << f;
        }
}

TEST(Tangents, SphereTangentsAreUnitAndOrthogonalToTheNormals)
{
    const Mesh m = with_tangents(make_uv_sphere(24, 48));
    ASSERT_EQ(m.tangents.size(), m.positions.size());
    for (size_t v = 0; v < m.positions.size(); ++v) {
        const glm::dvec3 t(m.tangents[v]), n(m.normals[v]);
        EXPECT_NEAR(glm::length(t), 1.0, 1e-6) << v;
        EXPECT_NEAR(glm::dot(t, n), 0.0, 1e-6) << v;
        EXPECT_TRUE(m.tangents[v].w == 1 || m.tangents[v].w == -1) << v;
    }
    // Away from the poles and the seam (u = 0 or 1, faces on one side only, whose chords
    // tilt the tangent by up to half a segment's angle) the tangent is the direction of
    // growing longitude: horizontal and orthogonal to the radius (the faces on either side
    // of a vertex tilt it by opposite amounts).
    for (size_t v = 0; v < m.positions.size(); ++v) {
        const glm::dvec3 p(m.positions[v]);
        if (std::fabs(p.y) > 0.5 || m.uvs[v].x == 0 || m.uvs[v].x == 1)
            continue;
        const glm::dvec3 t(m.tangents[v]);
        EXPECT_NEAR(t.y, 0.0, 1e-6) << v;                         // horizontal
        EXPECT_NEAR(t.x * p.x + t.z * p.z, 0.0, 1e-6) << v;       // orthogonal to the radius
    }
}

TEST(Tangents, VertexWithoutUsableFaceGetsAnOrthogonalUnitTangent)
{
    Mesh q = test::make_quad(0, 0, 1, 1, 1);
    for (glm::vec2& uv : q.uvs)
        uv = glm::vec2(0.5f, 0.5f); // every face degenerate (det = 0)
    const Mesh m = with_tangents(q);
    ASSERT_EQ(m.positions.size(), 4u);
    for (const glm::vec4& t : m.tangents) {
        EXPECT_NEAR(glm::length(glm::vec3(t)), 1.0f, 1e-6f);
        EXPECT_EQ(t.z, 0.0f); // orthogonal to N = +z
        EXPECT_EQ(t.w, 1.0f);
    }
}

TEST(TangentPlanes, OnlyAllocatedWhenAskedAndCountedInTheBudget)
{
    GBuffer g;
    g.allocate(40, 20, false, size_t(1) << 30);
    EXPECT_FALSE(g.has_tangents());
    EXPECT_EQ(GBuffer::bytes_for(40, 20, false), size_t(48) * 20 * 9 * 4); // unchanged without tangents
    EXPECT_EQ(GBuffer::bytes_for(40, 20, false, true), size_t(48) * 20 * 13 * 4);
    g.allocate(40, 20, false, size_t(1) << 30, true);
    EXPECT_TRUE(g.has_tangents());
    EXPECT_EQ(g.tw.size(), g.plane_size());
}

TEST(TangentPlanes, RasterizerInterpolatesTheTangentsOfAPlane)
{
    // A plane facing the camera at z = -3 with tangents (0.6, 0.8, 0, -1) at every vertex:
    // every covered pixel gets exactly that (the weights sum to one up to rounding).
    RasterMesh r;
    const Mesh q = test::make_quad(-1, -1, 1, 1, 2);
    for (size_t i = 0; i < q.positions.size(); ++i) {
        r.positions.push_back(q.positions[i] + glm::vec3(0, 0, -3));
        r.normals.push_back(q.normals[i]);
        r.uvs.push_back(q.uvs[i]);
        r.tangents.emplace_back(0.6f, 0.8f, 0.0f, -1.0f);
    }
    r.indices = q.indices;
    r.triangle_material.assign(q.triangle_count(), 0);
    r.triangle_cull_back.assign(q.triangle_count(), 0);
    GBuffer g;
    g.allocate(64, 48, false, size_t(1) << 30, true);
    rasterize(r, glm::perspective(glm::radians(45.0), 64.0 / 48, 0.1, 10.0), g);
    size_t covered = 0;
    for (size_t i = 0; i < g.plane_size(); ++i) {
        if (!g.covered(i)) {
            EXPECT_EQ(g.tx[i], 0.0f);
            continue;
        }
        ++covered;
        EXPECT_NEAR(g.tx[i], 0.6f, 1e-6f);
        EXPECT_NEAR(g.ty[i], 0.8f, 1e-6f);
        EXPECT_NEAR(g.tz[i], 0.0f, 1e-6f);
        EXPECT_NEAR(g.tw[i], -1.0f, 1e-6f);
    }
    EXPECT_GT(covered, 500u);
}

TEST(TangentPlanes, GBufferExrRoundTripsTheTangentChannels)
{
    GBuffer g;
    g.allocate(19, 7, false, size_t(1) << 30, true);
    for (int y = 0; y < g.height; ++y)
        for (int x = 0; x < g.width; ++x) {
            const size_t i = g.index(x, y);
            if ((x + y) % 3 == 0)
                continue; // uncovered
            g.material[i] = 0;
            g.pz[i] = -2, g.nz[i] = 1;
            g.tx[i] = 0.25f * x, g.ty[i] = -0.125f * y, g.tz[i] = 1.0f / (x + 1), g.tw[i] = x % 2 ? 1.0f : -1.0f;
        }
    const auto dir = test::temp_dir();
    const auto file = dir / "gb.exr";
    write_gbuffer_exr(g, file);
    const GBuffer back = read_gbuffer_exr(file, size_t(1) << 30);
    ASSERT_TRUE(back.has_tangents());
    for (int y = 0; y < g.height; ++y)
        for (int x = 0; x < g.width; ++x) {
            const size_t i = g.index(x, y);
            ASSERT_EQ(back.covered(i), g.covered(i));
            if (!g.covered(i))
                continue;
            EXPECT_EQ(back.tx[i], g.tx[i]);
            EXPECT_EQ(back.ty[i], g.ty[i]);
            EXPECT_EQ(back.tz[i], g.tz[i]);
            EXPECT_EQ(back.tw[i], g.tw[i]);
        }
    // Without tangent planes the file has no T channels, and reads back without them.
    GBuffer plain;
    plain.allocate(5, 3, false, size_t(1) << 30);
    write_gbuffer_exr(plain, dir / "plain.exr");
    EXPECT_FALSE(read_gbuffer_exr(dir / "plain.exr", size_t(1) << 30).has_tangents());
}

} // namespace
} // namespace clshade
