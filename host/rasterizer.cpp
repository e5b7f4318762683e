#include "host/rasterizer.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <thread>

#include "host/errors.h"

namespace clshade {
namespace {

constexpr int kTile = 64;             // rasterizer tile side in pixels
constexpr int64_t kSubpixel = 256;    // vertices snap to 1/256 pixel (8 bits, as llvmpipe)
constexpr uint32_t kClipped = 0x80000000u; // bin entry flag: a clipped sub-triangle
constexpr uint32_t kNone = 0xFFFFFFFFu;

// A vertex during clipping: clip-space position and its barycentric coordinates with
// respect to the original triangle, so clipped pieces resolve to the original triangle.
struct ClipVertex {
    glm::dvec4 clip;
    glm::dvec3 beta;
};

struct ClippedTriangle {
    ClipVertex v[3];
    uint32_t triangle;
};

// Signed distances to the clipping planes: near (z >= -w) and a guard band |x|, |y| <=
// g*w far outside the viewport, which keeps snapped window coordinates within 2^21 pixels
// so that edge functions fit in 64-bit integers. Inside when >= 0.
constexpr int kPlanes = 5;
double plane_distance(const glm::dvec4& c, int plane, double guard)
{
    switch (plane) {
    case 0: return c.z + c.w;
    case 1: return guard * c.w + c.x;
    case 2: return guard * c.w - c.x;
    case 3: return guard * c.w + c.y;
    default: return guard * c.w - c.y;
    }
}

// Sutherland-Hodgman: clips a convex polygon against every plane. Returns the count.
int clip_polygon(ClipVertex* poly, int count, double guard)
{
    ClipVertex scratch[16];
    for (int plane = 0; plane < kPlanes && count > 0; ++plane) {
        int out = 0;
        for (int i = 0; i < count; ++i) {
            const ClipVertex& a = poly[i];
            const ClipVertex& b = poly[(i + 1) % count];
            double da = plane_distance(a.clip, plane, guard);
            double db = plane_distance(b.clip, plane, guard);
            if (da >= 0)
                scratch[out++] = a;
            if ((da >= 0) != (db >= 0)) {
                double t = da / (da - db);
                scratch[out++] = {a.clip + t * (b.clip - a.clip), a.beta + t * (b.beta - a.beta)};
            }
        }
        count = out;
        std::copy(scratch, scratch + count, poly);
    }
    return count;
}

int64_t floor_div(int64_t a, int64_t b) { return a >= 0 ? a / b : -((-a + b - 1) / b); }

// A triangle ready to rasterize: snapped window coordinates (row 0 at the top).
struct Setup {
    int64_t x[3], y[3];
    double inv_w[3];
    double z[3];
    glm::dvec3 beta[3];
    int64_t min_x, max_x, min_y, max_y; // pixel bounds, inclusive, clamped to the viewport
};

class Rasterizer {
public:
    Rasterizer(const RasterMesh& mesh, const glm::dmat4& projection, GBuffer& out,
               const FragmentMask* mask)
        : mesh_(mesh), out_(out), mask_(mask)
    {
        guard_ = std::ldexp(1.0, 20) / std::max(out.width, out.height);
        tiles_x_ = (out.width + kTile - 1) / kTile;
        tiles_y_ = (out.height + kTile - 1) / kTile;
        clip_.resize(mesh.positions.size());
        projection_ = projection;
    }

    RasterStats run(int threads)
    {
        threads_ = threads;
        bins_.assign(threads, std::vector<std::vector<uint32_t>>(tiles_x_ * tiles_y_));
        clipped_.assign(threads, {});
        clipped_count_.assign(threads, 0);
        covered_.assign(threads, 0);

        parallel([&](int t) { transform(t); });
        parallel([&](int t) { bin(t); });
        std::atomic<int> next{0};
        parallel([&](int t) {
            for (int tile = next++; tile < tiles_x_ * tiles_y_; tile = next++)
                raster_tile(tile, t);
        });

        RasterStats stats;
        stats.triangles_in = mesh_.triangle_count();
        for (int t = 0; t < threads; ++t) {
            stats.triangles_clipped += clipped_count_[t];
            stats.pixels_covered += covered_[t];
        }
        return stats;
    }

private:
    template <typename Work>
    void parallel(Work work)
    {
        std::vector<std::thread> pool;
        for (int t = 1; t < threads_; ++t)
            pool.emplace_back(work, t);
        work(0);
        for (auto& thread : pool)
            thread.join();
    }

    std::pair<size_t, size_t> share(size_t n, int t) const
    {
        return {n * t / threads_, n * (t + 1) / threads_};
    }

    void transform(int t)
    {
        auto [begin, end] = share(mesh_.positions.size(), t);
        for (size_t i = begin; i < end; ++i)
            clip_[i] = projection_ * glm::dvec4(glm::dvec3(mesh_.positions[i]), 1.0);
    }

    // Sorts the triangles of thread t's share into the tiles their bounds touch.
    void bin(int t)
    {
        auto [begin, end] = share(mesh_.triangle_count(), t);
        for (size_t tri = begin; tri < end; ++tri) {
            ClipVertex v[3];
            for (int k = 0; k < 3; ++k)
                v[k] = {clip_[mesh_.indices[3 * tri + k]], glm::dvec3(k == 0, k == 1, k == 2)};
            // Outside one frustum plane entirely (screen sides, near, far): nothing to draw.
            bool rejected = false;
            bool inside_all = true;
            for (int plane = 0; plane < 6 && !rejected; ++plane) {
                int outside = 0;
                for (const auto& vertex : v) {
                    const glm::dvec4& c = vertex.clip;
                    double d = plane == 5 ? c.w - c.z : plane_distance(c, plane, 1.0);
                    outside += d < 0;
                }
                rejected = outside == 3;
            }
            if (rejected)
                continue;
            for (int plane = 0; plane < kPlanes; ++plane)
                for (const auto& vertex : v)
                    inside_all = inside_all && plane_distance(vertex.clip, plane, guard_) >= 0;
            if (inside_all) {
                Setup s;
                if (setup(v, s, static_cast<uint32_t>(tri)))
                    add_to_bins(t, s, static_cast<uint32_t>(tri));
                continue;
            }
            ClipVertex poly[16] = {v[0], v[1], v[2]};
            int count = clip_polygon(poly, 3, guard_);
            if (count >= 3)
                ++clipped_count_[t];
            for (int k = 1; k + 1 < count; ++k) {
                ClippedTriangle piece{{poly[0], poly[k], poly[k + 1]}, static_cast<uint32_t>(tri)};
                Setup s;
                if (!setup(piece.v, s, piece.triangle))
                    continue;
                clipped_[t].push_back(piece);
                add_to_bins(t, s, kClipped | static_cast<uint32_t>(clipped_[t].size() - 1));
            }
        }
    }

    void add_to_bins(int t, const Setup& s, uint32_t entry)
    {
        for (int64_t ty = s.min_y / kTile; ty <= s.max_y / kTile; ++ty)
            for (int64_t tx = s.min_x / kTile; tx <= s.max_x / kTile; ++tx)
                bins_[t][ty * tiles_x_ + tx].push_back(entry);
    }

    // Projects, snaps and orients a triangle; false when it covers no pixel centre's
    // neighbourhood (zero area, culled, or outside the viewport).
    bool setup(const ClipVertex* v, Setup& s, uint32_t triangle) const
    {
        const double w = out_.width, h = out_.height;
        for (int k = 0; k < 3; ++k) {
            const glm::dvec4& c = v[k].clip;
            double inv_w = 1.0 / c.w;
            double x = (c.x * inv_w + 1.0) * 0.5 * w;
            double y = (1.0 - c.y * inv_w) * 0.5 * h;
            s.x[k] = static_cast<int64_t>(std::llround(x * kSubpixel));
            s.y[k] = static_cast<int64_t>(std::llround(y * kSubpixel));
            s.inv_w[k] = inv_w;
            s.z[k] = c.z * inv_w;
            s.beta[k] = v[k].beta;
        }
        int64_t area = (s.x[1] - s.x[0]) * (s.y[2] - s.y[0]) - (s.y[1] - s.y[0]) * (s.x[2] - s.x[0]);
        if (area == 0)
            return false;
        // In image coordinates (y down) counter-clockwise in OpenGL's window coordinates
        // (y up), the front face, has negative area.
        if (area > 0 && mesh_.triangle_cull_back[triangle])
            return false;
        if (area < 0) {
            std::swap(s.x[1], s.x[2]);
            std::swap(s.y[1], s.y[2]);
            std::swap(s.inv_w[1], s.inv_w[2]);
            std::swap(s.z[1], s.z[2]);
            std::swap(s.beta[1], s.beta[2]);
        }
        int64_t lo_x = std::min({s.x[0], s.x[1], s.x[2]}), hi_x = std::max({s.x[0], s.x[1], s.x[2]});
        int64_t lo_y = std::min({s.y[0], s.y[1], s.y[2]}), hi_y = std::max({s.y[0], s.y[1], s.y[2]});
        // Pixel i has its centre at i*256 + 128.
        s.min_x = std::max<int64_t>(0, -floor_div(-(lo_x - kSubpixel / 2), kSubpixel));
        s.max_x = std::min<int64_t>(out_.width - 1, floor_div(hi_x - kSubpixel / 2, kSubpixel));
        s.min_y = std::max<int64_t>(0, -floor_div(-(lo_y - kSubpixel / 2), kSubpixel));
        s.max_y = std::min<int64_t>(out_.height - 1, floor_div(hi_y - kSubpixel / 2, kSubpixel));
        return s.min_x <= s.max_x && s.min_y <= s.max_y;
    }

    void raster_tile(int tile, int thread)
    {
        const int x0 = (tile % tiles_x_) * kTile, y0 = (tile / tiles_x_) * kTile;
        const int x1 = std::min(x0 + kTile, out_.width), y1 = std::min(y0 + kTile, out_.height);
        float depth[kTile * kTile];
        uint32_t owner[kTile * kTile];
        float beta1[kTile * kTile], beta2[kTile * kTile];
        std::fill(depth, depth + kTile * kTile, std::numeric_limits<float>::infinity());
        std::fill(owner, owner + kTile * kTile, kNone);

        for (int t = 0; t < threads_; ++t) {
            for (uint32_t entry : bins_[t][tile]) {
                Setup s;
                uint32_t triangle;
                if (entry & kClipped) {
                    const ClippedTriangle& piece = clipped_[t][entry & ~kClipped];
                    triangle = piece.triangle;
                    if (!setup(piece.v, s, triangle))
                        continue;
                } else {
                    triangle = entry;
                    ClipVertex v[3];
                    for (int k = 0; k < 3; ++k)
                        v[k] = {clip_[mesh_.indices[3 * triangle + k]],
                                glm::dvec3(k == 0, k == 1, k == 2)};
                    if (!setup(v, s, triangle))
                        continue;
                }
                draw(s, triangle, x0, y0, x1, y1, depth, owner, beta1, beta2);
            }
        }
        resolve(x0, y0, x1, y1, owner, beta1, beta2, thread);
    }

    void draw(const Setup& s, uint32_t triangle, int x0, int y0, int x1, int y1, float* depth,
              uint32_t* owner, float* beta1, float* beta2) const
    {
        int64_t bx0 = std::max<int64_t>(s.min_x, x0), bx1 = std::min<int64_t>(s.max_x, x1 - 1);
        int64_t by0 = std::max<int64_t>(s.min_y, y0), by1 = std::min<int64_t>(s.max_y, y1 - 1);
        if (bx0 > bx1 || by0 > by1)
            return;
        // Edge k is opposite vertex k: E_k(p) = (b - a) x (p - a) for the edge a -> b.
        int64_t ex[3], ey[3], bias[3], row[3];
        const int64_t px = bx0 * kSubpixel + kSubpixel / 2, py = by0 * kSubpixel + kSubpixel / 2;
        for (int k = 0; k < 3; ++k) {
            int a = (k + 1) % 3, b = (k + 2) % 3;
            int64_t dx = s.x[b] - s.x[a], dy = s.y[b] - s.y[a];
            ex[k] = -dy * kSubpixel; // step in x
            ey[k] = dx * kSubpixel;  // step in y
            // Top-left rule: pixels exactly on a top or left edge are inside, on others not.
            bool top_left = dy < 0 || (dy == 0 && dx > 0);
            bias[k] = top_left ? 0 : -1;
            row[k] = dx * (py - s.y[a]) - dy * (px - s.x[a]) + bias[k];
        }
        const double inv_area = 1.0 / static_cast<double>(row[0] - bias[0] + row[1] - bias[1] +
                                                          row[2] - bias[2]);
        const uint32_t material = mesh_.triangle_material[triangle];
        const bool masked = mask_ != nullptr && material < mask_->has_mask.size() &&
                            mask_->has_mask[material];
        for (int64_t y = by0; y <= by1; ++y) {
            int64_t e[3] = {row[0], row[1], row[2]};
            for (int64_t x = bx0; x <= bx1; ++x) {
                if ((e[0] | e[1] | e[2]) >= 0) {
                    double l0 = (e[0] - bias[0]) * inv_area, l1 = (e[1] - bias[1]) * inv_area,
                           l2 = (e[2] - bias[2]) * inv_area;
                    double z = l0 * s.z[0] + l1 * s.z[1] + l2 * s.z[2];
                    size_t i = static_cast<size_t>(y - y0) * kTile + static_cast<size_t>(x - x0);
                    if (z < depth[i] && z >= -1.0 && z <= 1.0) {
                        double q0 = l0 * s.inv_w[0], q1 = l1 * s.inv_w[1], q2 = l2 * s.inv_w[2];
                        double inv_q = 1.0 / (q0 + q1 + q2);
                        glm::dvec3 beta = (q0 * inv_q) * s.beta[0] + (q1 * inv_q) * s.beta[1] +
                                          (q2 * inv_q) * s.beta[2];
                        if (!masked || !discard(triangle, material, beta)) {
                            depth[i] = static_cast<float>(z);
                            owner[i] = triangle;
                            beta1[i] = static_cast<float>(beta.y);
                            beta2[i] = static_cast<float>(beta.z);
                        }
                    }
                }
                for (int k = 0; k < 3; ++k)
                    e[k] += ex[k];
            }
            for (int k = 0; k < 3; ++k)
                row[k] += ey[k];
        }
    }

    bool discard(uint32_t triangle, uint32_t material, const glm::dvec3& beta) const
    {
        const uint32_t* idx = &mesh_.indices[3 * triangle];
        glm::dvec2 uv = beta.x * glm::dvec2(mesh_.uvs[idx[0]]) + beta.y * glm::dvec2(mesh_.uvs[idx[1]]) +
                        beta.z * glm::dvec2(mesh_.uvs[idx[2]]);
        return mask_->discard(material, static_cast<float>(uv.x), static_cast<float>(uv.y));
    }

    // Writes the tile's visible surfaces into the G-buffer planes.
    void resolve(int x0, int y0, int x1, int y1, const uint32_t* owner, const float* beta1,
                 const float* beta2, int thread)
    {
        GBuffer& g = out_;
        const bool bary = g.has_barycentrics();
        size_t covered = 0;
        for (int y = y0; y < y1; ++y) {
            for (int x = x0; x < x1; ++x) {
                size_t t = static_cast<size_t>(y - y0) * kTile + (x - x0);
                size_t i = g.index(x, y);
                uint32_t tri = owner[t];
                if (tri == kNone) {
                    g.material[i] = kNoMaterial;
                    g.px[i] = g.py[i] = g.pz[i] = g.nx[i] = g.ny[i] = g.nz[i] = g.u[i] = g.v[i] = 0;
                    if (bary) {
                        g.triangle[i] = kNoMaterial;
                        g.b1[i] = g.b2[i] = 0;
                    }
                    continue;
                }
                ++covered;
                const uint32_t* idx = &mesh_.indices[3 * tri];
                float w1 = beta1[t], w2 = beta2[t], w0 = 1.0f - w1 - w2;
                glm::vec3 p = w0 * mesh_.positions[idx[0]] + w1 * mesh_.positions[idx[1]] +
                              w2 * mesh_.positions[idx[2]];
                glm::vec3 n = w0 * mesh_.normals[idx[0]] + w1 * mesh_.normals[idx[1]] +
                              w2 * mesh_.normals[idx[2]];
                glm::vec2 uv = w0 * mesh_.uvs[idx[0]] + w1 * mesh_.uvs[idx[1]] + w2 * mesh_.uvs[idx[2]];
                g.px[i] = p.x;
                g.py[i] = p.y;
                g.pz[i] = p.z;
                g.nx[i] = n.x;
                g.ny[i] = n.y;
                g.nz[i] = n.z;
                g.u[i] = uv.x;
                g.v[i] = uv.y;
                g.material[i] = mesh_.triangle_material[tri];
                if (bary) {
                    g.triangle[i] = tri;
                    g.b1[i] = w1;
                    g.b2[i] = w2;
                }
            }
        }
        covered_[thread] += covered;
    }

    const RasterMesh& mesh_;
    GBuffer& out_;
    const FragmentMask* mask_;
    glm::dmat4 projection_;
    double guard_ = 1;
    int tiles_x_ = 0, tiles_y_ = 0;
    int threads_ = 1;
    std::vector<glm::dvec4> clip_;
    std::vector<std::vector<std::vector<uint32_t>>> bins_; // [thread][tile] -> entries
    std::vector<std::vector<ClippedTriangle>> clipped_;    // [thread]
    std::vector<size_t> clipped_count_;
    std::vector<size_t> covered_;
};

} // namespace

RasterStats rasterize(const RasterMesh& mesh, const glm::dmat4& projection, GBuffer& out,
                      int threads, const FragmentMask* mask)
{
    CLS_CHECK(out.width > 0 && out.height > 0 && out.material.size() == out.plane_size());
    CLS_CHECK_OP(mesh.triangle_material.size(), ==, mesh.triangle_count());
    CLS_CHECK_OP(mesh.triangle_cull_back.size(), ==, mesh.triangle_count());
    CLS_CHECK(mesh.normals.size() == mesh.positions.size() && mesh.uvs.size() == mesh.positions.size());
    if (threads <= 0)
        threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
    Rasterizer r(mesh, projection, out, mask);
    return r.run(threads);
}

} // namespace clshade
