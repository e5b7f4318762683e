// The host rasterizer against OpenGL's rules, checked analytically:
//  - fill rule: triangles sharing edges cover every pixel exactly once (counted by
//    rasterizing each triangle on its own), also with edges and vertices exactly on pixel
//    centres and at odd image sizes;
//  - a closed mesh leaves no holes: every pixel whose view ray hits the sphere inscribed
//    in a tessellated sphere is covered (exactly once by the front faces), none whose ray
//    misses the circumscribed one;
//  - near-plane clipping: a triangle crossing the plane is clipped, not dropped;
//  - perspective-correct interpolation: positions lie on the triangle's plane and
//    project back onto the pixel centre; UVs match the ray-plane intersection;
//  - depth test LESS, back-face culling, and results independent of the thread count.
#include <cmath>
#include <iostream>

#include <glm/gtc/matrix_transform.hpp>
#include <gtest/gtest.h>

#include "host/common/errors.h"
#include "host/raster/rasterizer.h"
#include "tests/test_support.h"

namespace clshade {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Vertices snap to 1/256 pixel, so a snapped vertex is within 1/512 pixel of the exact
// one in x and y; a reprojected position may be off by about that much.
constexpr double kSnapPixels = 1.0 / 256;

// `mesh` placed in view space by `model_view`, one material, culling as asked.
RasterMesh place(const Mesh& mesh, const glm::dmat4& model_view = glm::dmat4(1), bool cull_back = false)
{
    RasterMesh r;
    const glm::dmat3 normal_matrix = glm::transpose(glm::inverse(glm::dmat3(model_view)));
    for (size_t i = 0; i < mesh.positions.size(); ++i) {
        r.positions.emplace_back(glm::dvec3(model_view * glm::dvec4(glm::dvec3(mesh.positions[i]), 1)));
        r.normals.emplace_back(normal_matrix * glm::dvec3(mesh.normals[i]));
        r.uvs.push_back(mesh.uvs[i]);
    }
    r.indices = mesh.indices;
    r.triangle_material.assign(mesh.triangle_count(), 0);
    r.triangle_cull_back.assign(mesh.triangle_count(), cull_back ? 1 : 0);
    return r;
}

// Triangle t of `mesh` alone.
RasterMesh single_triangle(const RasterMesh& mesh, size_t t)
{
    RasterMesh r;
    for (int k = 0; k < 3; ++k) {
        const uint32_t i = mesh.indices[3 * t + k];
        r.positions.push_back(mesh.positions[i]);
        r.normals.push_back(mesh.normals[i]);
        r.uvs.push_back(mesh.uvs[i]);
        r.indices.push_back(static_cast<uint32_t>(k));
    }
    r.triangle_material = {mesh.triangle_material[t]};
    r.triangle_cull_back = {mesh.triangle_cull_back[t]};
    return r;
}

GBuffer raster(const RasterMesh& mesh, const glm::dmat4& projection, int w, int h, int threads = 1)
{
    GBuffer g;
    g.allocate(w, h, false, size_t(1) << 30);
    rasterize(mesh, projection, g, threads);
    return g;
}

// How many triangles cover each pixel (row-major, w x h) when each is drawn on its own.
std::vector<int> coverage_counts(const RasterMesh& mesh, const glm::dmat4& projection, int w, int h)
{
    std::vector<int> counts(static_cast<size_t>(w) * h, 0);
    GBuffer g;
    for (size_t t = 0; t < mesh.triangle_count(); ++t) {
        g.allocate(w, h, false, size_t(1) << 30);
        rasterize(single_triangle(mesh, t), projection, g, 1);
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x)
                counts[static_cast<size_t>(y) * w + x] += g.covered(g.index(x, y));
    }
    return counts;
}

// An orthographic projection under which the view-space point (x, y, -0.5) lands exactly
// on window coordinates (x, y), row 0 at the top: vertices can sit exactly on pixel
// centres (x + 0.5, y + 0.5).
glm::dmat4 window_projection(int w, int h) { return glm::ortho(0.0, double(w), double(h), 0.0, 0.0, 1.0); }

// A perspective camera as the renderer builds it, and the view ray through a pixel centre.
struct Perspective {
    int w, h;
    double fovy_deg = 45, near_plane = 0.1, far_plane = 100;

    glm::dmat4 matrix() const
    {
        return glm::perspective(glm::radians(fovy_deg), double(w) / h, near_plane, far_plane);
    }
    glm::dvec3 ray(int x, int y) const // from the eye at the origin, z = -1
    {
        const double t = std::tan(glm::radians(fovy_deg) / 2);
        const double nx = (x + 0.5) / w * 2 - 1, ny = 1 - (y + 0.5) / h * 2;
        return {nx * t * w / h, ny * t, -1.0};
    }
    // Window coordinates of a view-space point.
    glm::dvec2 window(const glm::dvec3& p) const
    {
        glm::dvec4 c = matrix() * glm::dvec4(p, 1);
        return {(c.x / c.w + 1) * 0.5 * w, (1 - c.y / c.w) * 0.5 * h};
    }
};

// --- Fill rule -------------------------------------------------------------------------

// Two triangles whose corners are the image corners: every pixel exactly once. With the
// window projection the corners are exact and, in a square image, the shared diagonal
// passes exactly through the pixel centres (i + 0.5, i + 0.5); with a perspective camera
// the quad fills the frustum at z = -2 (corners within float rounding of the image's).
TEST(FillRule, ScreenQuadOfTwoTrianglesCoversEveryPixelExactlyOnce)
{
    const std::pair<int, int> sizes[] = {{64, 64}, {37, 23}, {23, 37}, {1, 1}, {320, 240}};
    for (auto [w, h] : sizes) {
        SCOPED_TRACE(testing::Message() << w << "x" << h);
        Mesh window_quad = test::make_quad(0, 0, float(w), float(h));
        const RasterMesh exact = place(window_quad, glm::translate(glm::dmat4(1), glm::dvec3(0, 0, -0.5)));
        Perspective cam{w, h};
        const double half_h = 2 * std::tan(glm::radians(cam.fovy_deg) / 2), half_w = half_h * w / h;
        const RasterMesh frustum = place(test::make_quad(float(-half_w), float(-half_h), float(half_w),
                                                         float(half_h)),
                                         glm::translate(glm::dmat4(1), glm::dvec3(0, 0, -2)));
        for (const auto& [mesh, projection] : {std::make_pair(exact, window_projection(w, h)),
                                               std::make_pair(frustum, cam.matrix())}) {
            ASSERT_EQ(mesh.triangle_count(), 2u);
            std::vector<int> counts = coverage_counts(mesh, projection, w, h);
            int wrong = 0;
            for (int c : counts)
                wrong += c != 1;
            EXPECT_EQ(wrong, 0) << "pixels not covered exactly once";
            GBuffer both = raster(mesh, projection, w, h);
            size_t covered = 0;
            for (int y = 0; y < h; ++y)
                for (int x = 0; x < w; ++x)
                    covered += both.covered(both.index(x, y));
            EXPECT_EQ(covered, static_cast<size_t>(w) * h) << "the union is the whole image";
        }
    }
}

// A 37x23 image tiled by a grid of triangles whose vertices are all pixel centres
// (x = 0.5 + 6i, y = 0.5 + 2j), the diagonals alternating: edges run through pixel
// centres horizontally, vertically and diagonally, and interior vertices are pixel
// centres shared by up to eight triangles. The top-left rule gives every pixel whose
// centre is inside or on a top or left edge exactly one triangle: all pixels except the
// last column and the last row (their centres lie on the hull's right and bottom edges).
TEST(FillRule, EdgesAndVerticesOnPixelCentresBelongToExactlyOneTriangle)
{
    const int w = 37, h = 23, nx = 6, ny = 11; // (w - 1) / nx = 6, (h - 1) / ny = 2 pixels
    Mesh grid;
    for (int j = 0; j <= ny; ++j)
        for (int i = 0; i <= nx; ++i) {
            grid.positions.emplace_back(0.5f + 6.0f * i, 0.5f + 2.0f * j, -0.5f);
            grid.normals.emplace_back(0, 0, 1);
            grid.uvs.emplace_back(0, 0);
        }
    auto at = [&](int i, int j) { return static_cast<uint32_t>(j * (nx + 1) + i); };
    for (int j = 0; j < ny; ++j)
        for (int i = 0; i < nx; ++i) {
            if ((i + j) % 2 == 0)
                grid.indices.insert(grid.indices.end(),
                                    {at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j), at(i + 1, j + 1), at(i, j + 1)});
            else
                grid.indices.insert(grid.indices.end(),
                                    {at(i, j), at(i + 1, j), at(i, j + 1), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)});
        }
    const RasterMesh mesh = place(grid);
    std::vector<int> counts = coverage_counts(mesh, window_projection(w, h), w, h);
    int wrong = 0;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const int expected = x < w - 1 && y < h - 1 ? 1 : 0;
            const int got = counts[static_cast<size_t>(y) * w + x];
            if (got != expected && ++wrong <= 10)
                ADD_FAILURE() << "pixel (" << x << ", " << y << ") covered " << got << " times, expected "
                              << expected;
        }
    EXPECT_EQ(wrong, 0);
}

// The largest sphere inside a tessellated sphere (convex, vertices on radius r): the
// smallest distance from the centre to a triangle's plane.
double inscribed_radius(const Mesh& sphere)
{
    double r = HUGE_VAL;
    for (size_t t = 0; t < sphere.triangle_count(); ++t) {
        glm::dvec3 a(sphere.positions[sphere.indices[3 * t]]), b(sphere.positions[sphere.indices[3 * t + 1]]),
            c(sphere.positions[sphere.indices[3 * t + 2]]);
        glm::dvec3 n = glm::normalize(glm::cross(b - a, c - a));
        r = std::min(r, std::fabs(glm::dot(n, a)));
    }
    return r;
}

// Whether the ray o + t d (t > 0) meets the sphere of radius r at c; *entry receives the
// distance along the ray (unit d) where it enters.
bool ray_hits_sphere(const glm::dvec3& o, const glm::dvec3& d, const glm::dvec3& c, double r,
                     double* entry = nullptr)
{
    const glm::dvec3 u = glm::normalize(d);
    const double along = glm::dot(c - o, u);
    const double off2 = glm::dot(c - o, c - o) - along * along;
    if (entry != nullptr)
        *entry = along - std::sqrt(std::max(0.0, r * r - off2));
    return along > 0 && off2 < r * r;
}

// A closed convex mesh, back faces culled: its front faces tile its silhouette, so every
// pixel whose ray hits the inscribed sphere is covered exactly once (a hole along a
// shared edge would be 0, an overlap 2), and no pixel whose ray misses the circumscribed
// sphere is covered. The margin (0.02 pixel) covers vertex snapping (1/512 pixel).
// Perspective at odd sizes, and the window projection with the sphere centred on a pixel
// centre and a radius of whole pixels, so the silhouette's vertices at the poles and the
// equator lie exactly on pixel centres.
TEST(FillRule, ClosedSphereHasNoHolesAndNoOverlaps)
{
    const Mesh sphere = make_uv_sphere(12, 24, 1.0f);
    const double r_in = inscribed_radius(sphere);
    ASSERT_GT(r_in, 0.97);
    struct Case {
        int w, h;
        bool window;
    };
    for (Case c : {Case{37, 23, false}, Case{64, 48, false}, Case{101, 77, false}, Case{37, 23, true},
                   Case{64, 48, true}}) {
        SCOPED_TRACE(testing::Message() << c.w << "x" << c.h << (c.window ? " window projection" : " perspective"));
        Perspective cam{c.w, c.h};
        glm::dvec3 centre;
        double scale, pixel; // sphere radius in view units, and one pixel in view units at the sphere
        glm::dmat4 projection;
        if (c.window) {
            scale = std::floor(std::min(c.w, c.h) / 2) - 1; // whole pixels
            centre = glm::dvec3(std::floor(c.w / 2) + 0.5, std::floor(c.h / 2) + 0.5, -30);
            projection = glm::ortho(0.0, double(c.w), double(c.h), 0.0, 1.0, 100.0);
            pixel = 1;
        } else {
            scale = 1;
            centre = glm::dvec3(0.1, -0.05, -3.2);
            projection = cam.matrix();
            pixel = 2 * 3.2 * std::tan(glm::radians(cam.fovy_deg) / 2) / c.h;
        }
        const glm::dmat4 model_view = glm::scale(glm::translate(glm::dmat4(1), centre), glm::dvec3(scale));
        const RasterMesh mesh = place(sphere, model_view, true);
        std::vector<int> counts = coverage_counts(mesh, projection, c.w, c.h);
        int holes = 0, overlaps = 0, outside = 0, inside_pixels = 0;
        for (int y = 0; y < c.h; ++y)
            for (int x = 0; x < c.w; ++x) {
                glm::dvec3 o(0), d;
                if (c.window)
                    o = glm::dvec3(x + 0.5, y + 0.5, 0), d = glm::dvec3(0, 0, -1);
                else
                    d = cam.ray(x, y);
                const int n = counts[static_cast<size_t>(y) * c.w + x];
                const bool inside = ray_hits_sphere(o, d, centre, scale * r_in - 0.02 * pixel);
                const bool maybe = ray_hits_sphere(o, d, centre, scale + 0.02 * pixel);
                inside_pixels += inside;
                holes += inside && n == 0;
                overlaps += n > 1;
                outside += !maybe && n > 0;
            }
        EXPECT_GT(inside_pixels, c.w * c.h / 10);
        EXPECT_EQ(holes, 0) << "pixels inside the silhouette left uncovered";
        EXPECT_EQ(overlaps, 0) << "pixels covered by two front faces";
        EXPECT_EQ(outside, 0) << "pixels outside the sphere covered";

        // All faces at once, no culling: the same pixels, and the depth test keeps the
        // surface where the ray enters: between its entries into the two spheres.
        const RasterMesh both_sides = place(sphere, model_view, false);
        GBuffer g = raster(both_sides, projection, c.w, c.h, 2);
        int front_errors = 0;
        for (int y = 0; y < c.h; ++y)
            for (int x = 0; x < c.w; ++x) {
                const size_t i = g.index(x, y);
                if (counts[static_cast<size_t>(y) * c.w + x] != static_cast<int>(g.covered(i)))
                    ++front_errors;
                if (!g.covered(i))
                    continue;
                glm::dvec3 o(0), d = cam.ray(x, y);
                if (c.window)
                    o = glm::dvec3(x + 0.5, y + 0.5, 0), d = glm::dvec3(0, 0, -1);
                double outer_entry = 0, inner_entry = 0;
                ray_hits_sphere(o, d, centre, scale, &outer_entry);
                if (!ray_hits_sphere(o, d, centre, scale * r_in, &inner_entry))
                    continue; // near the silhouette: no inner bound
                const glm::dvec3 p(g.px[i], g.py[i], g.pz[i]);
                const double along = glm::dot(p - o, glm::normalize(d));
                if (along < outer_entry - 1e-5 * scale || along > inner_entry + 1e-5 * scale)
                    ++front_errors;
            }
        EXPECT_EQ(front_errors, 0) << "coverage or depth of the two-sided sphere";
    }
}

// --- Near-plane clipping ---------------------------------------------------------------

// A floor triangle (y = -0.2) with one or two vertices behind the eye, near = 1, so the
// cut along the near plane is inside the image. Pixels whose ray meets the floor inside
// the triangle at z <= -near are covered, with the position on the floor, in front of
// the near plane, on the pixel's ray; the others are not covered.
TEST(NearClip, TriangleCrossingTheNearPlaneIsClippedNotDropped)
{
    Perspective cam{96, 64, 60, 1.0, 100};
    const float y0 = -0.2f;
    const glm::vec3 one_behind[3] = {{-3, y0, -8}, {3, y0, -8}, {0, y0, 2}};
    const glm::vec3 two_behind[3] = {{-3, y0, 2}, {0, y0, -8}, {3, y0, 2}};
    for (const glm::vec3* tri : {one_behind, two_behind}) {
        SCOPED_TRACE(tri == one_behind ? "one vertex behind the eye" : "two vertices behind the eye");
        Mesh m;
        m.positions.assign(tri, tri + 3);
        m.normals.assign(3, glm::vec3(0, 1, 0));
        m.uvs.assign(3, glm::vec2(0));
        m.indices = {0, 1, 2};
        GBuffer g = raster(place(m), cam.matrix(), cam.w, cam.h);
        const glm::dvec3 a(tri[0]), b(tri[1]), c(tri[2]);
        int covered = 0, wrong = 0, clipped_rows = 0;
        for (int y = 0; y < cam.h; ++y) {
            bool row_has_floor_in_triangle = false;
            for (int x = 0; x < cam.w; ++x) {
                const size_t i = g.index(x, y);
                const glm::dvec3 d = cam.ray(x, y);
                // The ray meets the floor at t * d where t * d.y = y0.
                const bool down = d.y < 0;
                const glm::dvec3 hit = down ? d * (y0 / d.y) : glm::dvec3(0, 0, 1);
                // Barycentric coordinates of the hit in the floor's (x, z) plane.
                auto edge = [](glm::dvec3 p, glm::dvec3 q, glm::dvec3 s) {
                    return (q.x - p.x) * (s.z - p.z) - (q.z - p.z) * (s.x - p.x);
                };
                const double area = edge(a, b, c);
                const double l0 = edge(b, c, hit) / area, l1 = edge(c, a, hit) / area, l2 = edge(a, b, hit) / area;
                const double inside_margin = std::min({l0, l1, l2});
                const bool in_triangle = down && inside_margin > 1e-3;
                row_has_floor_in_triangle = row_has_floor_in_triangle || in_triangle;
                const bool must = in_triangle && hit.z < -cam.near_plane * (1 + 1e-3);
                const bool may = down && inside_margin > -1e-3 && hit.z < -cam.near_plane * (1 - 1e-3);
                if (!g.covered(i)) {
                    wrong += must;
                    continue;
                }
                ++covered;
                wrong += !may;
                const glm::dvec3 p(g.px[i], g.py[i], g.pz[i]);
                EXPECT_LE(p.z, -cam.near_plane * (1 - 1e-6)) << x << "," << y;
                EXPECT_NEAR(p.y, y0, 1e-6) << x << "," << y;
                const glm::dvec2 back = cam.window(p);
                EXPECT_NEAR(back.x, x + 0.5, 2 * kSnapPixels) << x << "," << y;
                EXPECT_NEAR(back.y, y + 0.5, 2 * kSnapPixels) << x << "," << y;
            }
            // Rows whose floor lies in the triangle but behind the near plane: all empty.
            bool any = false;
            for (int x = 0; x < cam.w; ++x)
                any = any || g.covered(g.index(x, y));
            clipped_rows += row_has_floor_in_triangle && !any;
        }
        EXPECT_GT(covered, cam.w * cam.h / 16) << "the triangle is drawn";
        EXPECT_GT(clipped_rows, 0) << "the near plane cuts the triangle inside the image";
        EXPECT_EQ(wrong, 0) << "pixels whose coverage disagrees with the clipped triangle";
    }
}

TEST(NearClip, TriangleBehindTheEyeOrBeforeTheNearPlaneDrawsNothing)
{
    Perspective cam{64, 48, 60, 0.5, 100};
    const glm::vec3 cases[][3] = {
        {{-1, -1, 1}, {1, -1, 1}, {0, 1, 2}},        // behind the eye
        {{-1, -1, -0.2f}, {1, -1, -0.2f}, {0, 1, -0.4f}}, // between the eye and the near plane
        {{-5, -1, 0.3f}, {5, -1, 0.3f}, {0, 1, -0.45f}}, // straddles the eye, never past the near plane
    };
    for (const auto& tri : cases) {
        Mesh m;
        m.positions.assign(tri, tri + 3);
        m.normals.assign(3, glm::vec3(0, 0, 1));
        m.uvs.assign(3, glm::vec2(0));
        m.indices = {0, 1, 2};
        GBuffer g = raster(place(m), cam.matrix(), cam.w, cam.h);
        size_t covered = 0;
        for (size_t i = 0; i < g.plane_size(); ++i)
            covered += g.covered(i);
        EXPECT_EQ(covered, 0u) << "triangle at z " << tri[0].z << ", " << tri[1].z << ", " << tri[2].z;
    }
}

// --- Perspective-correct interpolation --------------------------------------------------

// The unit quad [-1, 1]^2 tilted 60 degrees away about X at distance 3: at every covered
// pixel the G-buffer position lies on the quad's plane and projects back onto the pixel
// centre (within the vertex snapping), and the UV equals the one at the exact
// intersection of the pixel's ray with the quad (within 1e-4). Affine (screen-space)
// interpolation would be off by more than 0.02 here, so the check has teeth.
TEST(PerspectiveCorrect, PositionsOnPlaneAndRayAndUvsMatchTheRayIntersection)
{
    Perspective cam{160, 120, 45, 0.1, 100};
    const glm::dmat4 model_view = glm::rotate(glm::translate(glm::dmat4(1), glm::dvec3(0.2, 0, -3)),
                                              glm::radians(-60.0), glm::dvec3(1, 0, 0));
    const Mesh quad = test::make_quad(-1, -1, 1, 1, 1);
    const RasterMesh mesh = place(quad, model_view);
    GBuffer g = raster(mesh, cam.matrix(), cam.w, cam.h);
    const glm::dvec3 origin(model_view * glm::dvec4(-1, -1, 0, 1));
    const glm::dvec3 axis_u(model_view * glm::dvec4(2, 0, 0, 0)), axis_v(model_view * glm::dvec4(0, 2, 0, 0));
    const glm::dvec3 normal = glm::normalize(glm::cross(axis_u, axis_v));
    double max_plane = 0, max_ray = 0, max_uv = 0, max_affine = 0;
    int covered = 0;
    for (int y = 0; y < cam.h; ++y)
        for (int x = 0; x < cam.w; ++x) {
            const size_t i = g.index(x, y);
            if (!g.covered(i))
                continue;
            ++covered;
            const glm::dvec3 p(g.px[i], g.py[i], g.pz[i]);
            max_plane = std::max(max_plane, std::fabs(glm::dot(p - origin, normal)));
            const glm::dvec2 back = cam.window(p);
            max_ray = std::max({max_ray, std::fabs(back.x - (x + 0.5)), std::fabs(back.y - (y + 0.5))});
            // Exact intersection of the ray with the plane, in the quad's (s, t) = uv.
            const glm::dvec3 d = cam.ray(x, y);
            const double t = glm::dot(origin, normal) / glm::dot(d, normal);
            const glm::dvec3 q = t * d - origin;
            const glm::dvec2 uv(glm::dot(q, axis_u) / glm::dot(axis_u, axis_u),
                                glm::dot(q, axis_v) / glm::dot(axis_v, axis_v));
            max_uv = std::max({max_uv, std::fabs(g.u[i] - uv.x), std::fabs(g.v[i] - uv.y)});
            // What affine interpolation in window space would give: the uv of the window
            // point in the quad's projected image, as if the quad were flat on the screen.
            const glm::dvec2 w00 = cam.window(origin), w10 = cam.window(origin + axis_u),
                             w01 = cam.window(origin + axis_v);
            const glm::dvec2 s(x + 0.5, y + 0.5);
            const glm::dmat2 basis(w10 - w00, w01 - w00);
            const glm::dvec2 affine = glm::inverse(basis) * (s - w00);
            // Linear over the corners (0,0), (1,0), (0,1): compare inside that triangle.
            if (affine.x >= 0 && affine.y >= 0 && affine.x + affine.y <= 1)
                max_affine = std::max({max_affine, std::fabs(affine.x - uv.x), std::fabs(affine.y - uv.y)});
        }
    std::cout << "[ perspective ] " << covered << " pixels: |P . n - d| max " << max_plane
              << ", reprojection max " << max_ray << " px, uv max error " << max_uv
              << " (affine interpolation would err by " << max_affine << ")\n";
    EXPECT_GT(covered, 2000);
    EXPECT_LT(max_plane, 1e-6);
    EXPECT_LT(max_ray, 2 * kSnapPixels);
    EXPECT_LT(max_uv, 1e-4);
    EXPECT_GT(max_affine, 0.02);
}

// --- Depth test, culling, threads -------------------------------------------------------

TEST(DepthTest, NearerSurfaceWinsInEitherOrder)
{
    Perspective cam{64, 48};
    Mesh near_quad = test::make_quad(-1, -1, 0.5f, 0.5f), far_quad = test::make_quad(-0.5f, -0.5f, 1, 1);
    for (bool near_first : {true, false}) {
        Mesh both = near_first ? near_quad : far_quad;
        const Mesh& second = near_first ? far_quad : near_quad;
        const float second_z = near_first ? -3.0f : -2.0f, first_z = near_first ? -2.0f : -3.0f;
        for (auto& p : both.positions)
            p.z = first_z;
        const uint32_t base = static_cast<uint32_t>(both.positions.size());
        for (size_t i = 0; i < second.positions.size(); ++i) {
            both.positions.push_back(second.positions[i] + glm::vec3(0, 0, second_z));
            both.normals.push_back(second.normals[i]);
            both.uvs.push_back(second.uvs[i]);
        }
        for (uint32_t index : second.indices)
            both.indices.push_back(base + index);
        GBuffer g = raster(place(both), cam.matrix(), cam.w, cam.h);
        // The image centre is in both quads: the one at z = -2 is in front.
        const size_t centre = g.index(cam.w / 2, cam.h / 2);
        ASSERT_TRUE(g.covered(centre));
        EXPECT_NEAR(g.pz[centre], -2.0, 1e-6) << (near_first ? "near drawn first" : "far drawn first");
    }
}

TEST(Culling, BackFacesAreCulledOnlyWhenAsked)
{
    Perspective cam{64, 48};
    const Mesh quad = test::make_quad(-1, -1, 1, 1); // counter-clockwise seen from +Z
    const glm::dmat4 facing = glm::translate(glm::dmat4(1), glm::dvec3(0, 0, -3));
    const glm::dmat4 away = glm::rotate(facing, kPi, glm::dvec3(0, 1, 0));
    auto covered = [&](const glm::dmat4& mv, bool cull) {
        GBuffer g = raster(place(quad, mv, cull), cam.matrix(), cam.w, cam.h);
        size_t n = 0;
        for (size_t i = 0; i < g.plane_size(); ++i)
            n += g.covered(i);
        return n;
    };
    const size_t front = covered(facing, false);
    EXPECT_GT(front, 500u);
    EXPECT_EQ(covered(facing, true), front);
    EXPECT_EQ(covered(away, false), front); // the mirror image covers the same pixels
    EXPECT_EQ(covered(away, true), 0u);
}

TEST(Rasterizer, ResultDoesNotDependOnTheThreadCount)
{
    Perspective cam{150, 100};
    const RasterMesh mesh = place(make_uv_sphere(20, 40), glm::translate(glm::dmat4(1), glm::dvec3(0, 0, -2.5)));
    GBuffer one = raster(mesh, cam.matrix(), cam.w, cam.h, 1);
    GBuffer two = raster(mesh, cam.matrix(), cam.w, cam.h, 2);
    GBuffer three = raster(mesh, cam.matrix(), cam.w, cam.h, 3);
    for (const GBuffer* g : {&two, &three}) {
        EXPECT_EQ(g->material, one.material);
        EXPECT_EQ(g->px, one.px);
        EXPECT_EQ(g->pz, one.pz);
        EXPECT_EQ(g->nx, one.nx);
        EXPECT_EQ(g->u, one.u);
    }
}

// The G-buffer refuses a size beyond the memory limit before allocating anything.
TEST(GBufferAllocation, RefusesBeyondTheMemoryLimitBeforeAllocating)
{
    GBuffer g;
    try {
        g.allocate(30000, 30000, false, size_t(8) << 30);
        ADD_FAILURE() << "no error";
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("30000x30000"), std::string::npos) << e.what();
        EXPECT_NE(std::string(e.what()).find("--max-memory"), std::string::npos) << e.what();
    }
    EXPECT_TRUE(g.px.empty());
    EXPECT_TRUE(g.material.empty());
    EXPECT_EQ(GBuffer::bytes_for(17, 3, false), size_t(32) * 3 * 9 * 4); // rows padded to 16 pixels
}

} // namespace
} // namespace clshade
