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

// A vertex inside the near plane and the guard band, projected once per frame: snapped
// window coordinates (1/256 pixel, row 0 at the top; |x|, |y| < 2^29 inside the guard
// band), NDC depth and 1/w. Triangles whose three vertices are inside use these directly;
// the others are clipped from clip-space coordinates.
struct WindowVertex {
    int32_t x, y;
    double z, inv_w;
};

// Per-vertex outcode bits: outside one of the frustum's planes (bits 0-5: near, the four
// sides at the viewport, far), and outside the near plane or the guard band (kNeedsClip).
constexpr uint8_t kNeedsClip = 0x40;

// Each thread bins its share of the triangles into a flat array sorted by tile (a
// counting sort), so binning allocates nothing per triangle.
struct ThreadBins {
    struct Item {
        uint32_t entry;               // triangle index, or kClipped | piece index
        uint16_t tx0, ty0, tx1, ty1;  // tiles the bounds touch, inclusive
    };
    std::vector<Item> items;
    std::vector<uint32_t> offsets; // per tile + 1, into entries
    std::vector<uint32_t> entries;
    std::vector<ClippedTriangle> clipped;
    size_t clipped_count = 0;
    size_t covered = 0;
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
        window_.resize(mesh.positions.size());
        outcode_.resize(mesh.positions.size());
        projection_ = projection;
    }

    RasterStats run(int threads)
    {
        threads_ = threads;
        bins_.assign(threads, {});

        parallel([&](int t) { transform(t); });
        parallel([&](int t) { bin(t); });
        std::atomic<int> next{0};
        parallel([&](int t) {
            for (int tile = next++; tile < tiles_x_ * tiles_y_; tile = next++)
                raster_tile(tile, t);
        });

        RasterStats stats;
        stats.triangles_in = mesh_.triangle_count();
        for (const ThreadBins& b : bins_) {
            stats.triangles_clipped += b.clipped_count;
            stats.pixels_covered += b.covered;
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

    glm::dvec4 clip_of(uint32_t vertex) const
    {
        return projection_ * glm::dvec4(glm::dvec3(mesh_.positions[vertex]), 1.0);
    }

    // Projects thread t's share of the vertices: outcodes for every vertex, window
    // coordinates for those inside the near plane and the guard band.
    void transform(int t)
    {
        auto [begin, end] = share(mesh_.positions.size(), t);
        const double w = out_.width, h = out_.height;
        for (size_t i = begin; i < end; ++i) {
            const glm::dvec4 c = clip_of(static_cast<uint32_t>(i));
            uint8_t code = 0;
            for (int plane = 0; plane < kPlanes; ++plane) {
                code |= static_cast<uint8_t>((plane_distance(c, plane, 1.0) < 0) << plane);
                if (plane_distance(c, plane, guard_) < 0)
                    code |= kNeedsClip;
            }
            code |= static_cast<uint8_t>((c.w - c.z < 0) << 5);
            outcode_[i] = code;
            if (!(code & kNeedsClip)) {
                WindowVertex& v = window_[i];
                v.inv_w = 1.0 / c.w;
                v.x = static_cast<int32_t>(std::llround((c.x * v.inv_w + 1.0) * 0.5 * w * kSubpixel));
                v.y = static_cast<int32_t>(std::llround((1.0 - c.y * v.inv_w) * 0.5 * h * kSubpixel));
                v.z = c.z * v.inv_w;
            }
        }
    }

    // Sorts the triangles of thread t's share into the tiles their bounds touch.
    void bin(int t)
    {
        ThreadBins& b = bins_[t];
        auto [begin, end] = share(mesh_.triangle_count(), t);
        b.items.reserve(end - begin);
        std::vector<uint32_t> counts(static_cast<size_t>(tiles_x_) * tiles_y_ + 1, 0);
        auto add = [&](const Setup& s, uint32_t entry) {
            ThreadBins::Item item{entry, static_cast<uint16_t>(s.min_x / kTile),
                                  static_cast<uint16_t>(s.min_y / kTile), static_cast<uint16_t>(s.max_x / kTile),
                                  static_cast<uint16_t>(s.max_y / kTile)};
            for (int ty = item.ty0; ty <= item.ty1; ++ty)
                for (int tx = item.tx0; tx <= item.tx1; ++tx)
                    ++counts[static_cast<size_t>(ty) * tiles_x_ + tx];
            b.items.push_back(item);
        };
        for (size_t tri = begin; tri < end; ++tri) {
            const uint32_t* idx = &mesh_.indices[3 * tri];
            const uint8_t c0 = outcode_[idx[0]], c1 = outcode_[idx[1]], c2 = outcode_[idx[2]];
            // Outside one frustum plane entirely (screen sides, near, far): nothing to draw.
            if (c0 & c1 & c2 & 0x3F)
                continue;
            if (!((c0 | c1 | c2) & kNeedsClip)) {
                Setup s;
                if (setup_window(idx, s, static_cast<uint32_t>(tri)))
                    add(s, static_cast<uint32_t>(tri));
                continue;
            }
            ClipVertex poly[16];
            for (int k = 0; k < 3; ++k)
                poly[k] = {clip_of(idx[k]), glm::dvec3(k == 0, k == 1, k == 2)};
            int count = clip_polygon(poly, 3, guard_);
            if (count >= 3)
                ++b.clipped_count;
            for (int k = 1; k + 1 < count; ++k) {
                ClippedTriangle piece{{poly[0], poly[k], poly[k + 1]}, static_cast<uint32_t>(tri)};
                Setup s;
                if (!setup(piece.v, s, piece.triangle))
                    continue;
                b.clipped.push_back(piece);
                add(s, kClipped | static_cast<uint32_t>(b.clipped.size() - 1));
            }
        }
        // Counting sort of the entries by tile.
        b.offsets.assign(counts.size(), 0);
        for (size_t i = 1; i < counts.size(); ++i)
            b.offsets[i] = b.offsets[i - 1] + counts[i - 1];
        b.entries.resize(b.offsets.back());
        std::vector<uint32_t> fill(b.offsets.begin(), b.offsets.end() - 1);
        for (const ThreadBins::Item& item : b.items)
            for (int ty = item.ty0; ty <= item.ty1; ++ty)
                for (int tx = item.tx0; tx <= item.tx1; ++tx)
                    b.entries[fill[static_cast<size_t>(ty) * tiles_x_ + tx]++] = item.entry;
        b.items = {};
    }

    // Orients the snapped triangle in s and computes its pixel bounds; false when it
    // covers no pixel centre's neighbourhood (zero area, culled, or outside the viewport).
    bool finish_setup(Setup& s, uint32_t triangle) const
    {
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

    // Setup of an unclipped triangle from its vertices' window coordinates.
    bool setup_window(const uint32_t* idx, Setup& s, uint32_t triangle) const
    {
        for (int k = 0; k < 3; ++k) {
            const WindowVertex& v = window_[idx[k]];
            s.x[k] = v.x;
            s.y[k] = v.y;
            s.inv_w[k] = v.inv_w;
            s.z[k] = v.z;
            s.beta[k] = glm::dvec3(k == 0, k == 1, k == 2);
        }
        return finish_setup(s, triangle);
    }

    // Setup of a clipped piece from clip-space vertices (same arithmetic as transform).
    bool setup(const ClipVertex* v, Setup& s, uint32_t triangle) const
    {
        const double w = out_.width, h = out_.height;
        for (int k = 0; k < 3; ++k) {
            const glm::dvec4& c = v[k].clip;
            double inv_w = 1.0 / c.w;
            s.x[k] = std::llround((c.x * inv_w + 1.0) * 0.5 * w * kSubpixel);
            s.y[k] = std::llround((1.0 - c.y * inv_w) * 0.5 * h * kSubpixel);
            s.inv_w[k] = inv_w;
            s.z[k] = c.z * inv_w;
            s.beta[k] = v[k].beta;
        }
        return finish_setup(s, triangle);
    }

    void raster_tile(int tile, int thread)
    {
        const int x0 = (tile % tiles_x_) * kTile, y0 = (tile / tiles_x_) * kTile;
        const int x1 = std::min(x0 + kTile, out_.width), y1 = std::min(y0 + kTile, out_.height);
        float depth[kTile * kTile];
        uint32_t owner[kTile * kTile];
        float beta1[kTile * kTile], beta2[kTile * kTile];
        bool any = false;
        for (int t = 0; t < threads_; ++t)
            any = any || bins_[t].offsets[tile] != bins_[t].offsets[tile + 1];
        if (any) {
            std::fill(depth, depth + kTile * kTile, std::numeric_limits<float>::infinity());
            std::fill(owner, owner + kTile * kTile, kNone);
        }
        for (int t = 0; t < threads_; ++t) {
            const ThreadBins& b = bins_[t];
            for (uint32_t k = b.offsets[tile]; k < b.offsets[tile + 1]; ++k) {
                const uint32_t entry = b.entries[k];
                Setup s;
                uint32_t triangle;
                if (entry & kClipped) {
                    const ClippedTriangle& piece = b.clipped[entry & ~kClipped];
                    triangle = piece.triangle;
                    if (!setup(piece.v, s, triangle))
                        continue;
                } else {
                    triangle = entry;
                    if (!setup_window(&mesh_.indices[3 * triangle], s, triangle))
                        continue;
                }
                draw(s, triangle, x0, y0, x1, y1, depth, owner, beta1, beta2);
            }
        }
        resolve(x0, y0, x1, y1, any ? owner : nullptr, beta1, beta2, thread);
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
        // Depth and the perspective weights are linear in the (unbiased) edge values.
        const double zk[3] = {s.z[0] * inv_area, s.z[1] * inv_area, s.z[2] * inv_area};
        const double wk[3] = {s.inv_w[0] * inv_area, s.inv_w[1] * inv_area, s.inv_w[2] * inv_area};
        const uint32_t material = mesh_.triangle_material[triangle];
        const bool masked = mask_ != nullptr && material < mask_->has_mask.size() &&
                            mask_->has_mask[material];
        for (int64_t y = by0; y <= by1; ++y) {
            int64_t e0 = row[0], e1 = row[1], e2 = row[2];
            size_t i = static_cast<size_t>(y - y0) * kTile + static_cast<size_t>(bx0 - x0);
            for (int64_t x = bx0; x <= bx1; ++x, ++i, e0 += ex[0], e1 += ex[1], e2 += ex[2]) {
                if ((e0 | e1 | e2) < 0)
                    continue;
                const double l0 = static_cast<double>(e0 - bias[0]), l1 = static_cast<double>(e1 - bias[1]),
                             l2 = static_cast<double>(e2 - bias[2]);
                const double z = l0 * zk[0] + l1 * zk[1] + l2 * zk[2];
                if (!(z < depth[i] && z >= -1.0 && z <= 1.0))
                    continue;
                const double q0 = l0 * wk[0], q1 = l1 * wk[1], q2 = l2 * wk[2];
                const double inv_q = 1.0 / (q0 + q1 + q2);
                const glm::dvec3 beta = (q0 * inv_q) * s.beta[0] + (q1 * inv_q) * s.beta[1] +
                                        (q2 * inv_q) * s.beta[2];
                if (masked && discard(triangle, material, beta))
                    continue;
                depth[i] = static_cast<float>(z);
                owner[i] = triangle;
                beta1[i] = static_cast<float>(beta.y);
                beta2[i] = static_cast<float>(beta.z);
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

    // Writes the tile's visible surfaces into the G-buffer planes: each row segment of
    // every plane is first filled with the uncovered values (vectorised), then the covered
    // pixels are written. owner is null when no triangle touched the tile.
    void resolve(int x0, int y0, int x1, int y1, const uint32_t* owner, const float* beta1,
                 const float* beta2, int thread)
    {
        GBuffer& g = out_;
        const bool bary = g.has_barycentrics();
        float* const __restrict px = g.px.data();
        float* const __restrict py = g.py.data();
        float* const __restrict pz = g.pz.data();
        float* const __restrict nx = g.nx.data();
        float* const __restrict ny = g.ny.data();
        float* const __restrict nz = g.nz.data();
        float* const __restrict u = g.u.data();
        float* const __restrict v = g.v.data();
        uint32_t* const __restrict material = g.material.data();
        const glm::vec3* const positions = mesh_.positions.data();
        const glm::vec3* const normals = mesh_.normals.data();
        const glm::vec2* const uvs = mesh_.uvs.data();
        const uint32_t* const indices = mesh_.indices.data();
        const uint32_t* const triangle_material = mesh_.triangle_material.data();
        const size_t n = static_cast<size_t>(x1 - x0);
        // The last tile of a row also clears the row's padding, so that every pixel of
        // every plane is written.
        const size_t fill = x1 == g.width ? static_cast<size_t>(g.stride - x0) : n;
        size_t covered = 0;
        for (int y = y0; y < y1; ++y) {
            const size_t row = g.index(x0, y);
            for (float* plane : {px, py, pz, nx, ny, nz, u, v})
                std::fill_n(plane + row, fill, 0.0f);
            std::fill_n(material + row, fill, kNoMaterial);
            if (bary) {
                std::fill_n(g.triangle.data() + row, fill, kNoMaterial);
                std::fill_n(g.b1.data() + row, fill, 0.0f);
                std::fill_n(g.b2.data() + row, fill, 0.0f);
            }
            if (owner == nullptr)
                continue;
            const size_t t0 = static_cast<size_t>(y - y0) * kTile;
            for (size_t k = 0; k < n; ++k) {
                const uint32_t tri = owner[t0 + k];
                if (tri == kNone)
                    continue;
                ++covered;
                const size_t i = row + k, t = t0 + k;
                const uint32_t* idx = &indices[3 * tri];
                const float w1 = beta1[t], w2 = beta2[t], w0 = 1.0f - w1 - w2;
                const glm::vec3 p = w0 * positions[idx[0]] + w1 * positions[idx[1]] + w2 * positions[idx[2]];
                const glm::vec3 nn = w0 * normals[idx[0]] + w1 * normals[idx[1]] + w2 * normals[idx[2]];
                const glm::vec2 uv = w0 * uvs[idx[0]] + w1 * uvs[idx[1]] + w2 * uvs[idx[2]];
                px[i] = p.x;
                py[i] = p.y;
                pz[i] = p.z;
                nx[i] = nn.x;
                ny[i] = nn.y;
                nz[i] = nn.z;
                u[i] = uv.x;
                v[i] = uv.y;
                material[i] = triangle_material[tri];
                if (bary) {
                    g.triangle[i] = tri;
                    g.b1[i] = w1;
                    g.b2[i] = w2;
                }
            }
        }
        bins_[thread].covered += covered;
    }

    const RasterMesh& mesh_;
    GBuffer& out_;
    const FragmentMask* mask_;
    glm::dmat4 projection_;
    double guard_ = 1;
    int tiles_x_ = 0, tiles_y_ = 0;
    int threads_ = 1;
    std::vector<WindowVertex> window_;
    std::vector<uint8_t> outcode_;
    std::vector<ThreadBins> bins_; // per thread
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
