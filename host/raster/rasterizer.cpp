#include "host/raster/rasterizer.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <limits>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "host/common/errors.h"
#include "host/common/parallel.h"

namespace clshade {
namespace {

constexpr int kTile = 64;                  // rasterizer tile side in pixels
constexpr int64_t kSubpixel = 256;         // vertices snap to 1/256 pixel (8 bits, as llvmpipe)
constexpr uint32_t kClipped = 0x80000000u; // bin entry and visibility flag: a clipped piece
constexpr uint32_t kNone = 0xFFFFFFFFu;
// Triangles whose vertices span at most this much in x and in y (the most common kind by
// far) are drawn four pixels at a time with 32-bit edge functions. Over the pixels of
// their bounds widened to four-pixel groups (at most 64 + 8 pixels from a vertex) an edge
// function is at most 2 * (64 * 256) * (72 * 256) < 2^31 in magnitude: exact.
constexpr int64_t kSmallExtent = 64 * kSubpixel;
// The longest row segment the resolve writes: a tile, or the last tile of a row with the
// row's padding (the stride rounds the width up to kChunk, which divides kTile).
constexpr int kRowMax = kTile;
static_assert(kTile % kChunk == 0, "a row's padding stays within its last tile");

// Four lanes of a pixel group, with GCC/Clang vector extensions (SSE2 on x86-64, NEON on
// ARM, plain code elsewhere). Comparisons give 0 or -1 per lane.
typedef int32_t I4 __attribute__((vector_size(16)));
typedef float F4 __attribute__((vector_size(16)));

F4 load_f4(const float* p)
{
    F4 v;
    std::memcpy(&v, p, sizeof v);
    return v;
}
I4 load_i4(const uint32_t* p)
{
    I4 v;
    std::memcpy(&v, p, sizeof v);
    return v;
}
void store(float* p, F4 v) { std::memcpy(p, &v, sizeof v); }
void store(uint32_t* p, I4 v) { std::memcpy(p, &v, sizeof v); }

// Writes `bytes` (a multiple of 16) from src to a 16-byte-aligned dst with streaming
// stores: the G-buffer is far larger than the caches and is read next by the shading
// pass, so the stores skip reading the lines first. store_fence() orders them before
// another thread reads the planes.
void stream_row(void* dst, const void* src, size_t bytes)
{
#if defined(__SSE2__)
    if ((reinterpret_cast<uintptr_t>(dst) & 15) == 0 && bytes % 64 == 0) {
        auto* d = static_cast<__m128i*>(dst);
        const auto* s = static_cast<const __m128i*>(src);
        for (size_t i = 0; i < bytes / 16; i += 4) {
            const __m128i a = _mm_loadu_si128(s + i), b = _mm_loadu_si128(s + i + 1);
            const __m128i c = _mm_loadu_si128(s + i + 2), e = _mm_loadu_si128(s + i + 3);
            _mm_stream_si128(d + i, a);
            _mm_stream_si128(d + i + 1, b);
            _mm_stream_si128(d + i + 2, c);
            _mm_stream_si128(d + i + 3, e);
        }
        return;
    }
#endif
    std::memcpy(dst, src, bytes);
}

// Writes four pixels' eight attributes (pixel by pixel in `pixels`, 16-byte aligned) to
// eight planes at index `at`, transposing on the way; `aligned`: every planes[j] + at is
// 16-byte aligned (then with streaming stores).
inline void stream_transposed(float* const planes[8], size_t at, const float (*pixels)[8], bool aligned)
{
#if defined(__SSE2__)
    if (aligned) {
        for (int h = 0; h < 8; h += 4) {
            __m128 r0 = _mm_load_ps(pixels[0] + h), r1 = _mm_load_ps(pixels[1] + h);
            __m128 r2 = _mm_load_ps(pixels[2] + h), r3 = _mm_load_ps(pixels[3] + h);
            _MM_TRANSPOSE4_PS(r0, r1, r2, r3);
            _mm_stream_ps(planes[h] + at, r0);
            _mm_stream_ps(planes[h + 1] + at, r1);
            _mm_stream_ps(planes[h + 2] + at, r2);
            _mm_stream_ps(planes[h + 3] + at, r3);
        }
        return;
    }
#endif
    (void)aligned;
    for (int j = 0; j < 8; ++j)
        for (int p = 0; p < 4; ++p)
            planes[j][at + p] = pixels[p][j];
}

void store_fence()
{
#if defined(__SSE2__)
    _mm_sfence();
#endif
}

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

int64_t floor_div(int64_t a, int64_t b) { return a >= 0 ? a / b : -((-a + b - 1) / b); } // b > 0
int64_t ceil_div(int64_t a, int64_t b) { return -floor_div(-a, b); }                     // b > 0

// Window coordinates of a clip-space point inside the guard band: snapped x and y (1/256
// pixel, row 0 at the top; |x|, |y| < 2^29), NDC depth and 1/w. The one place that
// snaps, so a vertex shared by clipped and unclipped triangles lands on the same point.
struct Projected {
    int64_t x, y;
    double z, inv_w;
};
// Rounds to the nearest integer, ties to even, for |v| < 2^51 (adding and taking away
// 1.5 * 2^52 leaves no fraction bits; compilers keep it without fast-math). llround is a
// library call, a large share of the transform of a million vertices.
int64_t round_to_int(double v)
{
    constexpr double kMagic = 6755399441055744.0;
    return static_cast<int64_t>((v + kMagic) - kMagic);
}

Projected project(const glm::dvec4& c, double width, double height)
{
    const double inv_w = 1.0 / c.w;
    return {round_to_int((c.x * inv_w + 1.0) * 0.5 * width * kSubpixel),
            round_to_int((1.0 - c.y * inv_w) * 0.5 * height * kSubpixel), c.z * inv_w, inv_w};
}

// Pixel bounds of a triangle, inclusive, clamped to the viewport.
struct Bounds {
    int64_t min_x, max_x, min_y, max_y;
};

// Pixel i has its centre at i*256 + 128: the bounds hold the first centre at or after the
// vertices' least coordinate and the last at or before their greatest (the shifts are floor
// divisions by 256 of signed values). False when they hold no pixel.
bool pixel_bounds(int64_t lo_x, int64_t hi_x, int64_t lo_y, int64_t hi_y, int width, int height, Bounds& b)
{
    static_assert(kSubpixel == 256, "the bounds divide by shifting");
    b.min_x = std::max<int64_t>(0, -((kSubpixel / 2 - lo_x) >> 8));
    b.max_x = std::min<int64_t>(width - 1, (hi_x - kSubpixel / 2) >> 8);
    b.min_y = std::max<int64_t>(0, -((kSubpixel / 2 - lo_y) >> 8));
    b.max_y = std::min<int64_t>(height - 1, (hi_y - kSubpixel / 2) >> 8);
    return (b.min_x <= b.max_x) & (b.min_y <= b.max_y);
}

// A triangle ready to rasterize: snapped window coordinates, oriented so that its area in
// image coordinates is positive.
struct Setup {
    int64_t x[3], y[3];
    double z[3], inv_w[3];
    int order[3];                 // original vertex of each (0 1 2, or 0 2 1 when flipped)
    const ClippedTriangle* piece; // the clipped piece, or null for a whole triangle
    Bounds box;
    bool small; // vertex extent within kSmallExtent
};

// Edge functions of a setup from a reference pixel on: E_k(p) = (b - a) x (p - a) for the
// edge a -> b opposite vertex k, in 1/256 pixel units, biased by the top-left rule so that
// a pixel is inside when all three are >= 0; and depth as a plane over pixels.
struct Edges {
    int64_t value[3];  // biased, at the reference pixel's centre
    int64_t step_x[3]; // per pixel to the right
    int64_t step_y[3]; // per pixel down
    int64_t bias[3];
    double z0, zdx, zdy; // NDC depth at the reference pixel and its steps (large triangles)
    // Depth from the biased edge functions, as z_base + E_1 dz1 + E_2 dz2: no cancellation
    // inside the triangle, however thin (small triangles, in float).
    double z_base, dz1, dz2;
};

Edges edges_at(const Setup& s, int64_t ref_x, int64_t ref_y)
{
    Edges e;
    const int64_t px = ref_x * kSubpixel + kSubpixel / 2, py = ref_y * kSubpixel + kSubpixel / 2;
    int64_t area = 0;
    for (int k = 0; k < 3; ++k) {
        const int a = (k + 1) % 3, b = (k + 2) % 3;
        const int64_t dx = s.x[b] - s.x[a], dy = s.y[b] - s.y[a];
        e.step_x[k] = -dy * kSubpixel;
        e.step_y[k] = dx * kSubpixel;
        // Top-left rule: pixels exactly on a top or left edge are inside, on others not.
        const bool top_left = dy < 0 || (dy == 0 && dx > 0);
        e.bias[k] = top_left ? 0 : -1;
        const int64_t v = dx * (py - s.y[a]) - dy * (px - s.x[a]);
        area += v; // the unbiased functions sum to twice the area everywhere
        e.value[k] = v + e.bias[k];
    }
    // Depth is linear in the unbiased edge functions: z = sum E_k z_k / sum E_k
    // = z_0 + (E_1 (z_1 - z_0) + E_2 (z_2 - z_0)) / sum E_k.
    const double inv_area = 1.0 / static_cast<double>(area);
    e.dz1 = (s.z[1] - s.z[0]) * inv_area;
    e.dz2 = (s.z[2] - s.z[0]) * inv_area;
    e.z_base = s.z[0] - static_cast<double>(e.bias[1]) * e.dz1 - static_cast<double>(e.bias[2]) * e.dz2;
    e.z0 = e.z_base + static_cast<double>(e.value[1]) * e.dz1 + static_cast<double>(e.value[2]) * e.dz2;
    e.zdx = static_cast<double>(e.step_x[1]) * e.dz1 + static_cast<double>(e.step_x[2]) * e.dz2;
    e.zdy = static_cast<double>(e.step_y[1]) * e.dz1 + static_cast<double>(e.step_y[2]) * e.dz2;
    return e;
}

// The edge functions and depth plane of a small triangle in 32 bits (see kSmallExtent).
struct SmallEdges {
    int32_t value[3], step_x[3], step_y[3];
    float z_base, dz1, dz2; // as in Edges
};

// A vertex inside the near plane and the guard band, projected once per frame. Triangles
// whose three vertices are inside use these directly; the others are clipped from
// clip-space coordinates.
struct WindowVertex {
    int32_t x, y;
    float z, inv_w;
};

// Per-vertex outcode bits: outside one of the frustum's planes (bits 0-5: near, the four
// sides at the viewport, far), outside the near plane or the guard band (kNeedsClip), and
// not finite (kInvalid: a view-space position that overflowed float; its triangles draw
// nothing).
constexpr uint8_t kNeedsClip = 0x40;
constexpr uint8_t kInvalid = 0x80;

// Each thread bins its share of the triangles into a flat array sorted by tile (a
// counting sort), so binning allocates nothing per triangle.
struct ThreadBins {
    struct Item {
        uint32_t entry;              // triangle index, or kClipped | piece index
        uint16_t tx0, ty0, tx1, ty1; // tiles the bounds touch, inclusive
    };
    std::vector<Item> items;
    std::vector<uint32_t> offsets; // per tile + 1, into entries
    std::vector<uint32_t> entries;
    std::vector<ClippedTriangle> clipped;
    size_t clipped_base = 0; // index of clipped[0] among every thread's pieces
    size_t clipped_count = 0;
    size_t covered = 0;
    uint32_t max_material = 0; // of the covered pixels
};

// The resolve's view of the triangle that covers a pixel, kept while neighbouring pixels
// share it: edge functions of its (unoriented) vertices as a*px + b*py + c, its vertices'
// 1/w and attributes, and for a clipped piece the piece vertices' barycentrics.
struct Covering {
    uint32_t id = kNone;
    uint32_t triangle = 0, material = 0;
    int64_t a[3] = {}, b[3] = {}, c[3] = {};
    double inv_w[3] = {};
    const ClippedTriangle* piece = nullptr;
    // The eight attributes (position, normal, uv) in two groups of four: vertex 0's, and
    // the differences of vertices 1 and 2 from it that their weights multiply; a third
    // group holds the tangent (xyz, handedness) when the mesh has tangents.
    F4 attr[3] = {}, d1[3] = {}, d2[3] = {};
};

class Rasterizer {
public:
    Rasterizer(const RasterMesh& mesh, const glm::dmat4& projection, GBuffer& out, const FragmentMask* mask,
               CoverageIndex* coverage)
        : mesh_(mesh), out_(out), mask_(mask), coverage_(coverage)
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
        if (coverage_ != nullptr)
            coverage_->reset(out_);

        parallel([&](int t) { transform(t); });
        parallel([&](int t) { bin(t); });
        size_t pieces = 0;
        for (ThreadBins& b : bins_) {
            b.clipped_base = pieces;
            pieces += b.clipped.size();
        }
        pieces_.clear();
        pieces_.reserve(pieces);
        for (const ThreadBins& b : bins_)
            pieces_.insert(pieces_.end(), b.clipped.begin(), b.clipped.end());
        std::atomic<int> next{0};
        parallel([&](int t) {
            for (int tile = next++; tile < tiles_x_ * tiles_y_; tile = next++)
                raster_tile(tile, t);
            store_fence();
        });

        RasterStats stats;
        stats.triangles_in = mesh_.triangle_count();
        for (const ThreadBins& b : bins_) {
            stats.triangles_clipped += b.clipped_count;
            stats.pixels_covered += b.covered;
        }
        if (coverage_ != nullptr) {
            coverage_->pixels_covered = stats.pixels_covered;
            for (const ThreadBins& b : bins_)
                coverage_->max_material = std::max(coverage_->max_material, b.max_material);
        }
        return stats;
    }

private:
    template <typename Work>
    void parallel(Work work)
    {
        run_parallel(threads_, work);
    }

    std::pair<size_t, size_t> share(size_t n, int t) const { return {n * t / threads_, n * (t + 1) / threads_}; }

    glm::dvec4 clip_of(uint32_t vertex) const
    {
        return projection_ * glm::dvec4(glm::dvec3(mesh_.positions[vertex]), 1.0);
    }

    // Projects thread t's share of the vertices: outcodes for every vertex, window
    // coordinates for those inside the near plane and the guard band.
    void transform(int t)
    {
        auto [begin, end] = share(mesh_.positions.size(), t);
        for (size_t i = begin; i < end; ++i) {
            const glm::dvec4 c = clip_of(static_cast<uint32_t>(i));
            if (!(std::isfinite(c.x) && std::isfinite(c.y) && std::isfinite(c.z) && std::isfinite(c.w))) {
                outcode_[i] = kInvalid;
                continue;
            }
            uint8_t code = 0;
            for (int plane = 0; plane < kPlanes; ++plane) {
                code |= static_cast<uint8_t>((plane_distance(c, plane, 1.0) < 0) << plane);
                if (plane_distance(c, plane, guard_) < 0)
                    code |= kNeedsClip;
            }
            code |= static_cast<uint8_t>((c.w - c.z < 0) << 5);
            outcode_[i] = code;
            if (!(code & kNeedsClip)) {
                const Projected p = project(c, out_.width, out_.height);
                window_[i] = {static_cast<int32_t>(p.x), static_cast<int32_t>(p.y), static_cast<float>(p.z),
                              static_cast<float>(p.inv_w)};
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
        auto add = [&](const Bounds& s, uint32_t entry) {
            ThreadBins::Item item{entry, static_cast<uint16_t>(s.min_x / kTile), static_cast<uint16_t>(s.min_y / kTile),
                                  static_cast<uint16_t>(s.max_x / kTile), static_cast<uint16_t>(s.max_y / kTile)};
            b.items.push_back(item);
            if (item.tx0 == item.tx1 && item.ty0 == item.ty1) { // the common case
                ++counts[static_cast<size_t>(item.ty0) * tiles_x_ + item.tx0];
                return;
            }
            for (int ty = item.ty0; ty <= item.ty1; ++ty)
                for (int tx = item.tx0; tx <= item.tx1; ++tx)
                    ++counts[static_cast<size_t>(ty) * tiles_x_ + tx];
        };
        for (size_t tri = begin; tri < end; ++tri) {
            const uint32_t* idx = &mesh_.indices[3 * tri];
            const uint8_t c0 = outcode_[idx[0]], c1 = outcode_[idx[1]], c2 = outcode_[idx[2]];
            // Outside one frustum plane entirely (screen sides, near, far): nothing to draw.
            if ((c0 & c1 & c2 & 0x3F) || ((c0 | c1 | c2) & kInvalid))
                continue;
            if (!((c0 | c1 | c2) & kNeedsClip)) {
                Bounds box;
                if (window_bounds(idx, static_cast<uint32_t>(tri), box))
                    add(box, static_cast<uint32_t>(tri));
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
                if (!setup(piece, s))
                    continue;
                b.clipped.push_back(piece);
                add(s.box, kClipped | static_cast<uint32_t>(b.clipped.size() - 1));
            }
        }
        // Counting sort of the entries by tile.
        b.offsets.assign(counts.size(), 0);
        for (size_t i = 1; i < counts.size(); ++i)
            b.offsets[i] = b.offsets[i - 1] + counts[i - 1];
        b.entries.resize(b.offsets.back());
        std::vector<uint32_t> fill(b.offsets.begin(), b.offsets.end() - 1);
        for (const ThreadBins::Item& item : b.items) {
            if (item.tx0 == item.tx1 && item.ty0 == item.ty1) {
                b.entries[fill[static_cast<size_t>(item.ty0) * tiles_x_ + item.tx0]++] = item.entry;
                continue;
            }
            for (int ty = item.ty0; ty <= item.ty1; ++ty)
                for (int tx = item.tx0; tx <= item.tx1; ++tx)
                    b.entries[fill[static_cast<size_t>(ty) * tiles_x_ + tx]++] = item.entry;
        }
        b.items = {};
    }

    // Orients the snapped triangle in s and computes its pixel bounds; false when it
    // covers no pixel centre's neighbourhood (zero area, culled, or outside the viewport).
    bool finish_setup(Setup& s, uint32_t triangle) const
    {
        const int64_t area = (s.x[1] - s.x[0]) * (s.y[2] - s.y[0]) - (s.y[1] - s.y[0]) * (s.x[2] - s.x[0]);
        // In image coordinates (y down) counter-clockwise in OpenGL's window coordinates
        // (y up), the front face, has negative area.
        if (area == 0 || ((area > 0) & (mesh_.triangle_cull_back[triangle] != 0)))
            return false;
        // Front and back faces alternate unpredictably in a closed mesh: swap vertices 1
        // and 2 of a back face with selects rather than a branch.
        const bool flip = area < 0;
        auto swap_if = [flip](auto& a, auto& b) {
            const auto first = flip ? b : a, second = flip ? a : b;
            a = first, b = second;
        };
        swap_if(s.x[1], s.x[2]);
        swap_if(s.y[1], s.y[2]);
        swap_if(s.inv_w[1], s.inv_w[2]);
        swap_if(s.z[1], s.z[2]);
        s.order[0] = 0, s.order[1] = flip ? 2 : 1, s.order[2] = flip ? 1 : 2;
        const int64_t lo_x = std::min({s.x[0], s.x[1], s.x[2]}), hi_x = std::max({s.x[0], s.x[1], s.x[2]});
        const int64_t lo_y = std::min({s.y[0], s.y[1], s.y[2]}), hi_y = std::max({s.y[0], s.y[1], s.y[2]});
        s.small = (hi_x - lo_x <= kSmallExtent) & (hi_y - lo_y <= kSmallExtent);
        return pixel_bounds(lo_x, hi_x, lo_y, hi_y, out_.width, out_.height, s.box);
    }

    // What binning needs of an unclipped triangle: its pixel bounds, or false when it
    // covers no pixel (zero area, culled, outside the viewport) as finish_setup decides.
    bool window_bounds(const uint32_t* idx, uint32_t triangle, Bounds& box) const
    {
        const WindowVertex &v0 = window_[idx[0]], &v1 = window_[idx[1]], &v2 = window_[idx[2]];
        const int64_t area = int64_t(v1.x - v0.x) * (v2.y - v0.y) - int64_t(v1.y - v0.y) * (v2.x - v0.x);
        if (area == 0 || ((area > 0) & (mesh_.triangle_cull_back[triangle] != 0)))
            return false;
        return pixel_bounds(std::min({v0.x, v1.x, v2.x}), std::max({v0.x, v1.x, v2.x}), std::min({v0.y, v1.y, v2.y}),
                            std::max({v0.y, v1.y, v2.y}), out_.width, out_.height, box);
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
        }
        s.piece = nullptr;
        return finish_setup(s, triangle);
    }

    // Setup of a clipped piece from clip-space vertices.
    bool setup(const ClippedTriangle& piece, Setup& s) const
    {
        for (int k = 0; k < 3; ++k) {
            const Projected p = project(piece.v[k].clip, out_.width, out_.height);
            s.x[k] = p.x;
            s.y[k] = p.y;
            s.inv_w[k] = p.inv_w;
            s.z[k] = p.z;
        }
        s.piece = &piece;
        return finish_setup(s, piece.triangle);
    }

    bool masked(uint32_t triangle) const
    {
        if (mask_ == nullptr)
            return false;
        const uint32_t material = mesh_.triangle_material[triangle];
        return material < mask_->has_mask.size() && mask_->has_mask[material];
    }

    void raster_tile(int tile, int thread)
    {
        const int x0 = (tile % tiles_x_) * kTile, y0 = (tile / tiles_x_) * kTile;
        const int x1 = std::min(x0 + kTile, out_.width), y1 = std::min(y0 + kTile, out_.height);
        // The tile's visibility buffer: nearest depth and what covers each pixel (a
        // triangle, or kClipped | the index of a clipped piece in pieces_).
        alignas(16) float depth[kTile * kTile];
        alignas(16) uint32_t owner[kTile * kTile];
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
                uint32_t triangle, id;
                if (entry & kClipped) {
                    const size_t local = entry & ~kClipped;
                    const ClippedTriangle& piece = pieces_[b.clipped_base + local];
                    triangle = piece.triangle;
                    id = kClipped | static_cast<uint32_t>(b.clipped_base + local);
                    if (!setup(piece, s))
                        continue;
                } else {
                    triangle = id = entry;
                    if (!masked(triangle) && draw_small_window(triangle, id, x0, y0, x1, y1, depth, owner))
                        continue;
                    if (!setup_window(&mesh_.indices[3 * triangle], s, triangle))
                        continue;
                }
                const int64_t bx0 = std::max<int64_t>(s.box.min_x, x0), bx1 = std::min<int64_t>(s.box.max_x, x1 - 1);
                const int64_t by0 = std::max<int64_t>(s.box.min_y, y0), by1 = std::min<int64_t>(s.box.max_y, y1 - 1);
                if (bx0 > bx1 || by0 > by1)
                    continue;
                if (masked(triangle))
                    draw_masked(s, id, triangle, mesh_.triangle_material[triangle], x0, y0, bx0, bx1, by0, by1, depth,
                                owner);
                else if (s.small)
                    draw_small(s, id, x0, y0, bx0, bx1, by0, by1, depth, owner);
                else
                    draw_large(s, id, x0, y0, bx0, bx1, by0, by1, depth, owner);
            }
        }
        resolve(x0, y0, x1, y1, any ? owner : nullptr, thread);
    }

    // A small triangle (here a clipped piece; see draw_small_window for the rest), four
    // pixels at a time, branch-free: the edge functions and the depth test LESS, within
    // [-1, 1], decide per lane.
    static void draw_small(const Setup& s, uint32_t id, int x0, int y0, int64_t bx0, int64_t bx1, int64_t by0,
                           int64_t by1, float* depth, uint32_t* owner)
    {
        const int64_t gx0 = bx0 & ~int64_t(3);
        const Edges e = edges_at(s, gx0, by0);
        SmallEdges se;
        for (int k = 0; k < 3; ++k) {
            se.value[k] = static_cast<int32_t>(e.value[k]);
            se.step_x[k] = static_cast<int32_t>(e.step_x[k]);
            se.step_y[k] = static_cast<int32_t>(e.step_y[k]);
        }
        se.z_base = static_cast<float>(e.z_base);
        se.dz1 = static_cast<float>(e.dz1), se.dz2 = static_cast<float>(e.dz2);
        draw_groups(se, id, static_cast<int>(gx0 - x0), static_cast<int>(by0 - y0),
                    static_cast<int>((bx1 - gx0) / 4) + 1, static_cast<int>(by1 - by0) + 1, depth, owner);
    }

    // The four-pixel loop of small triangles over `rows` rows of `groups` groups from the
    // tile pixel (gx, gy), e's reference pixel; the groups stay within the tile's rows.
    static void draw_groups(const SmallEdges& e, uint32_t id, int gx, int gy, int groups, int rows, float* depth,
                            uint32_t* owner)
    {
        const I4 lane = {0, 1, 2, 3};
        I4 row[3], group_step[3];
        for (int k = 0; k < 3; ++k) {
            row[k] = e.value[k] + lane * e.step_x[k];
            group_step[k] = I4{} + 4 * e.step_x[k];
        }
        const I4 ids = I4{} + static_cast<int32_t>(id);
        for (int r = 0; r < rows; ++r) {
            I4 e0 = row[0], e1 = row[1], e2 = row[2];
            const size_t base = static_cast<size_t>(gy + r) * kTile + static_cast<size_t>(gx);
            for (int g = 0; g < groups; ++g) {
                float* d = depth + base + 4 * g;
                uint32_t* o = owner + base + 4 * g;
                const F4 z =
                    e.z_base + __builtin_convertvector(e1, F4) * e.dz1 + __builtin_convertvector(e2, F4) * e.dz2;
                const F4 old_z = load_f4(d);
                const I4 old_id = load_i4(o);
                const I4 pass = ((e0 | e1 | e2) >= 0) & (z < old_z) & (z >= -1.0f) & (z <= 1.0f);
                store(d,
                      reinterpret_cast<F4>((reinterpret_cast<I4>(z) & pass) | (reinterpret_cast<I4>(old_z) & ~pass)));
                store(o, (ids & pass) | (old_id & ~pass));
                e0 += group_step[0], e1 += group_step[1], e2 += group_step[2];
            }
            row[0] += e.step_y[0], row[1] += e.step_y[1], row[2] += e.step_y[2];
        }
    }

    // The common case in one pass: an unclipped triangle whose vertices span at most
    // kSmallExtent, set up in 32-bit integers and floats straight from its window
    // vertices (the same verdicts as finish_setup). False when it is not small: the
    // caller takes the general path.
    bool draw_small_window(uint32_t triangle, uint32_t id, int x0, int y0, int x1, int y1, float* depth,
                           uint32_t* owner) const
    {
        const uint32_t* idx = &mesh_.indices[3 * static_cast<size_t>(triangle)];
        const WindowVertex& v0 = window_[idx[0]];
        const WindowVertex& a1 = window_[idx[1]];
        const WindowVertex& a2 = window_[idx[2]];
        const int32_t lo_x = std::min({v0.x, a1.x, a2.x}), hi_x = std::max({v0.x, a1.x, a2.x});
        const int32_t lo_y = std::min({v0.y, a1.y, a2.y}), hi_y = std::max({v0.y, a1.y, a2.y});
        if ((hi_x - lo_x > kSmallExtent) | (hi_y - lo_y > kSmallExtent))
            return false;
        // Within 2^14 of each other: every product below fits in 32 bits.
        const int32_t area = (a1.x - v0.x) * (a2.y - v0.y) - (a1.y - v0.y) * (a2.x - v0.x);
        if (area == 0 || ((area > 0) & (mesh_.triangle_cull_back[triangle] != 0)))
            return true;
        const bool flip = area < 0;
        const WindowVertex& v1 = flip ? a2 : a1;
        const WindowVertex& v2 = flip ? a1 : a2;
        const int32_t bx0 = std::max(x0, -((static_cast<int32_t>(kSubpixel / 2) - lo_x) >> 8));
        const int32_t bx1 = std::min(x1 - 1, (hi_x - static_cast<int32_t>(kSubpixel / 2)) >> 8);
        const int32_t by0 = std::max(y0, -((static_cast<int32_t>(kSubpixel / 2) - lo_y) >> 8));
        const int32_t by1 = std::min(y1 - 1, (hi_y - static_cast<int32_t>(kSubpixel / 2)) >> 8);
        if ((bx0 > bx1) | (by0 > by1))
            return true;
        // Groups of four from bx0, moved left where the last would leave the tile's row.
        const int32_t groups = (bx1 - bx0) / 4 + 1;
        const int32_t gx0 = std::min(bx0, x0 + kTile - 4 * groups);
        const int32_t px = gx0 * 256 + 128, py = by0 * 256 + 128;
        const int32_t xs[3] = {v0.x, v1.x, v2.x}, ys[3] = {v0.y, v1.y, v2.y};
        SmallEdges e;
        int32_t unbias[3]; // 1 where the top-left rule took 1 away
        for (int k = 0; k < 3; ++k) {
            const int a = (k + 1) % 3, b = (k + 2) % 3;
            const int32_t dx = xs[b] - xs[a], dy = ys[b] - ys[a];
            e.step_x[k] = -dy * 256;
            e.step_y[k] = dx * 256;
            // Top-left rule: pixels exactly on a top or left edge are inside, on others not.
            // A top or left edge has dy < 0, or dy == 0 and dx > 0: dy * 2^32 - dx < 0.
            const int64_t key = static_cast<int64_t>(static_cast<uint64_t>(static_cast<int64_t>(dy)) << 32) - dx;
            unbias[k] = 1 - static_cast<int32_t>(static_cast<uint64_t>(key) >> 63);
            e.value[k] = dx * (py - ys[a]) - dy * (px - xs[a]) - unbias[k];
        }
        // As edges_at: z = z_0 + (E_1 (z_1 - z_0) + E_2 (z_2 - z_0)) / area, unbiased E_k.
        const float inv_area = 1.0f / static_cast<float>(flip ? -area : area);
        e.dz1 = (v1.z - v0.z) * inv_area;
        e.dz2 = (v2.z - v0.z) * inv_area;
        e.z_base = v0.z + static_cast<float>(unbias[1]) * e.dz1 + static_cast<float>(unbias[2]) * e.dz2;
        draw_groups(e, id, gx0 - x0, by0 - y0, groups, by1 - by0 + 1, depth, owner);
        return true;
    }

    // A large triangle (64-bit edge functions): each row's span of covered pixels comes
    // from the three edges by exact division, then the depth test runs over the span.
    static void draw_large(const Setup& s, uint32_t id, int x0, int y0, int64_t bx0, int64_t bx1, int64_t by0,
                           int64_t by1, float* depth, uint32_t* owner)
    {
        const Edges e = edges_at(s, bx0, by0);
        int64_t row[3] = {e.value[0], e.value[1], e.value[2]};
        for (int64_t y = by0; y <= by1; ++y) {
            // E_k + i * step_x_k >= 0 for i in [lo, hi].
            int64_t lo = 0, hi = bx1 - bx0;
            for (int k = 0; k < 3; ++k) {
                const int64_t a = e.step_x[k];
                if (a > 0)
                    lo = std::max(lo, ceil_div(-row[k], a));
                else if (a < 0)
                    hi = std::min(hi, floor_div(row[k], -a));
                else if (row[k] < 0)
                    hi = -1;
            }
            const size_t base = static_cast<size_t>(y - y0) * kTile + static_cast<size_t>(bx0 - x0);
            float* const d = depth + base;
            uint32_t* const o = owner + base;
            const double z_row = e.z0 + static_cast<double>(y - by0) * e.zdy;
            for (int64_t i = lo; i <= hi; ++i) {
                const float z = static_cast<float>(z_row + static_cast<double>(i) * e.zdx);
                const bool pass = (z < d[i]) & (z >= -1.0f) & (z <= 1.0f);
                d[i] = pass ? z : d[i];
                o[i] = pass ? id : o[i];
            }
            for (int k = 0; k < 3; ++k)
                row[k] += e.step_y[k];
        }
    }

    // A triangle of a masked material: pixel by pixel, asking the mask at each fragment
    // that passes the depth test (its perspective-correct texture coordinates in double).
    void draw_masked(const Setup& s, uint32_t id, uint32_t triangle, uint32_t material, int x0, int y0, int64_t bx0,
                     int64_t bx1, int64_t by0, int64_t by1, float* depth, uint32_t* owner) const
    {
        const Edges e = edges_at(s, bx0, by0);
        const double inv_area =
            1.0 / static_cast<double>(e.value[0] - e.bias[0] + e.value[1] - e.bias[1] + e.value[2] - e.bias[2]);
        const double zk[3] = {s.z[0] * inv_area, s.z[1] * inv_area, s.z[2] * inv_area};
        const double wk[3] = {s.inv_w[0] * inv_area, s.inv_w[1] * inv_area, s.inv_w[2] * inv_area};
        const uint32_t* idx = &mesh_.indices[3 * triangle];
        int64_t row[3] = {e.value[0], e.value[1], e.value[2]};
        for (int64_t y = by0; y <= by1; ++y) {
            int64_t e0 = row[0], e1 = row[1], e2 = row[2];
            size_t i = static_cast<size_t>(y - y0) * kTile + static_cast<size_t>(bx0 - x0);
            for (int64_t x = bx0; x <= bx1; ++x, ++i, e0 += e.step_x[0], e1 += e.step_x[1], e2 += e.step_x[2]) {
                if ((e0 | e1 | e2) < 0)
                    continue;
                const double l0 = static_cast<double>(e0 - e.bias[0]), l1 = static_cast<double>(e1 - e.bias[1]),
                             l2 = static_cast<double>(e2 - e.bias[2]);
                const double z = l0 * zk[0] + l1 * zk[1] + l2 * zk[2];
                if (!(z < depth[i] && z >= -1.0 && z <= 1.0))
                    continue;
                const double q[3] = {l0 * wk[0], l1 * wk[1], l2 * wk[2]};
                const double inv_q = 1.0 / (q[0] + q[1] + q[2]);
                // Barycentrics of the original triangle's vertices.
                glm::dvec3 beta(0.0);
                for (int k = 0; k < 3; ++k) {
                    if (s.piece != nullptr)
                        beta += (q[k] * inv_q) * s.piece->v[s.order[k]].beta;
                    else
                        beta[s.order[k]] += q[k] * inv_q;
                }
                const glm::dvec2 uv = beta.x * glm::dvec2(mesh_.uvs[idx[0]]) + beta.y * glm::dvec2(mesh_.uvs[idx[1]]) +
                                      beta.z * glm::dvec2(mesh_.uvs[idx[2]]);
                if (mask_->discard(material, static_cast<float>(uv.x), static_cast<float>(uv.y)))
                    continue;
                depth[i] = static_cast<float>(z);
                owner[i] = id;
            }
            for (int k = 0; k < 3; ++k)
                row[k] += e.step_y[k];
        }
    }

    // Loads what the resolve needs of the triangle or piece `id` into c.
    void load_covering(uint32_t id, Covering& c) const
    {
        c.id = id;
        int64_t x[3], y[3];
        if (id & kClipped) {
            c.piece = &pieces_[id & ~kClipped];
            c.triangle = c.piece->triangle;
            for (int k = 0; k < 3; ++k) {
                const Projected p = project(c.piece->v[k].clip, out_.width, out_.height);
                x[k] = p.x, y[k] = p.y, c.inv_w[k] = p.inv_w;
            }
        } else {
            c.piece = nullptr;
            c.triangle = id;
            for (int k = 0; k < 3; ++k) {
                const WindowVertex& v = window_[mesh_.indices[3 * static_cast<size_t>(id) + k]];
                x[k] = v.x, y[k] = v.y, c.inv_w[k] = v.inv_w;
            }
        }
        float attr[3][8];
        for (int k = 0; k < 3; ++k) {
            const int a = (k + 1) % 3, b = (k + 2) % 3;
            const int64_t dx = x[b] - x[a], dy = y[b] - y[a];
            c.a[k] = -dy;
            c.b[k] = dx;
            c.c[k] = dy * x[a] - dx * y[a];
            const uint32_t v = mesh_.indices[3 * static_cast<size_t>(c.triangle) + k];
            const glm::vec3 &p = mesh_.positions[v], &n = mesh_.normals[v];
            const glm::vec2& uv = mesh_.uvs[v];
            const float values[8] = {p.x, p.y, p.z, n.x, n.y, n.z, uv.x, uv.y};
            std::copy(values, values + 8, attr[k]);
        }
        for (int h = 0; h < 2; ++h) {
            const F4 a0 = load_f4(attr[0] + 4 * h), a1 = load_f4(attr[1] + 4 * h), a2 = load_f4(attr[2] + 4 * h);
            c.attr[h] = a0;
            c.d1[h] = a1 - a0;
            c.d2[h] = a2 - a0;
        }
        if (!mesh_.tangents.empty()) {
            F4 t[3];
            for (int k = 0; k < 3; ++k)
                t[k] = load_f4(&mesh_.tangents[mesh_.indices[3 * static_cast<size_t>(c.triangle) + k]].x);
            c.attr[2] = t[0];
            c.d1[2] = t[1] - t[0];
            c.d2[2] = t[2] - t[0];
        }
        c.material = mesh_.triangle_material[c.triangle];
    }

    // Writes the tile's visible surfaces into the G-buffer planes: each plane's row
    // segment is assembled (covered pixels interpolated with perspective-correct
    // barycentrics from the exact edge functions, the others uncovered) and streamed out
    // once. owner is null when no triangle touched the tile.
    void resolve(int x0, int y0, int x1, int y1, const uint32_t* owner, int thread)
    {
        if (out_.has_barycentrics())
            resolve_tile<true>(x0, y0, x1, y1, owner, thread);
        else
            resolve_tile<false>(x0, y0, x1, y1, owner, thread);
    }

    template <bool bary>
    void resolve_tile(int x0, int y0, int x1, int y1, const uint32_t* owner, int thread)
    {
        GBuffer& g = out_;
        float* const planes[8] = {g.px.data(), g.py.data(), g.pz.data(), g.nx.data(),
                                  g.ny.data(), g.nz.data(), g.u.data(),  g.v.data()};
        const int n = x1 - x0;
        // The last tile of a row also writes the row's padding (uncovered), so that every
        // pixel of every plane is written; a row segment is a multiple of 16 pixels.
        const int fill = x1 == g.width ? g.stride - x0 : n;
        static const float zeros[kRowMax] = {};
        static const struct NoneRow {
            uint32_t v[kRowMax];
            NoneRow() { std::fill(v, v + kRowMax, kNone); }
        } none;
        alignas(16) float values[kRowMax][8]; // pixel by pixel
        alignas(16) uint32_t material[kRowMax], triangle[kRowMax];
        alignas(16) float b1[kRowMax], b2[kRowMax];
        const bool tangents = g.has_tangents();
        alignas(16) float tangent[kRowMax][4]; // with tangent planes
        // The triangles of the last rows, kept for the next (a triangle covers a few rows
        // of a few pixels each): a small cache indexed by the id's low bits.
        constexpr uint32_t kCached = 32;
        Covering cache[kCached];
        const Covering* cp = cache;
        size_t covered = 0;
        uint32_t max_material = 0;
        for (int y = y0; y < y1; ++y) {
            const size_t row = g.index(x0, y);
            const size_t bytes = static_cast<size_t>(fill) * 4;
            const uint32_t* o = owner != nullptr ? owner + static_cast<size_t>(y - y0) * kTile : nullptr;
            bool any = false;
            for (int k = 0; o != nullptr && k < n; ++k)
                any = any || o[k] != kNone;
            if (!any) {
                for (float* plane : planes)
                    stream_row(plane + row, zeros, bytes);
                stream_row(g.material.data() + row, none.v, bytes);
                if (tangents)
                    for (float* plane : {g.tx.data(), g.ty.data(), g.tz.data(), g.tw.data()})
                        stream_row(plane + row, zeros, bytes);
                if (bary) {
                    stream_row(g.triangle.data() + row, none.v, bytes);
                    stream_row(g.b1.data() + row, zeros, bytes);
                    stream_row(g.b2.data() + row, zeros, bytes);
                }
                continue;
            }
            const int64_t py = static_cast<int64_t>(y) * kSubpixel + kSubpixel / 2;
            for (int k = 0; k < fill; ++k) {
                const uint32_t id = k < n ? o[k] : kNone;
                if (id == kNone) {
                    store(values[k], F4{});
                    store(values[k] + 4, F4{});
                    if (tangents)
                        store(tangent[k], F4{});
                    material[k] = kNone;
                    if (bary) {
                        triangle[k] = kNone;
                        b1[k] = b2[k] = 0.0f;
                    }
                    continue;
                }
                ++covered;
                if (id != cp->id) {
                    Covering& slot = cache[id % kCached];
                    if (slot.id != id)
                        load_covering(id, slot);
                    cp = &slot;
                }
                const Covering& c = *cp;
                const int64_t px = static_cast<int64_t>(x0 + k) * kSubpixel + kSubpixel / 2;
                double q[3];
                for (int j = 0; j < 3; ++j)
                    q[j] = static_cast<double>(c.a[j] * px + c.b[j] * py + c.c[j]) * c.inv_w[j];
                const double inv_q = 1.0 / (q[0] + q[1] + q[2]);
                double beta1, beta2;
                if (c.piece == nullptr) {
                    beta1 = q[1] * inv_q, beta2 = q[2] * inv_q;
                } else {
                    const glm::dvec3 beta = (q[0] * inv_q) * c.piece->v[0].beta + (q[1] * inv_q) * c.piece->v[1].beta +
                                            (q[2] * inv_q) * c.piece->v[2].beta;
                    beta1 = beta.y, beta2 = beta.z;
                }
                const float w1 = static_cast<float>(beta1), w2 = static_cast<float>(beta2);
                store(values[k], c.attr[0] + w1 * c.d1[0] + w2 * c.d2[0]);
                store(values[k] + 4, c.attr[1] + w1 * c.d1[1] + w2 * c.d2[1]);
                if (tangents)
                    store(tangent[k], c.attr[2] + w1 * c.d1[2] + w2 * c.d2[2]);
                material[k] = c.material;
                if (bary) {
                    triangle[k] = c.triangle;
                    b1[k] = w1, b2[k] = w2;
                }
            }
            bool aligned = true; // always, with page-aligned planes and rows of 16 pixels
            for (float* plane : planes)
                aligned = aligned && (reinterpret_cast<uintptr_t>(plane + row) & 15) == 0;
            for (int k = 0; k < fill; k += 4)
                stream_transposed(planes, row + k, values + k, aligned);
            stream_row(g.material.data() + row, material, bytes);
            if (tangents) {
                float* const t_planes[4] = {g.tx.data(), g.ty.data(), g.tz.data(), g.tw.data()};
                for (int k = 0; k < fill; ++k)
                    for (int a = 0; a < 4; ++a)
                        t_planes[a][row + k] = tangent[k][a];
            }
            if (coverage_ != nullptr) {
                uint8_t* counts = &coverage_->covered[coverage_->chunk(x0, y)];
                for (int k = 0; k < fill; k += kChunk) {
                    const ChunkScan c = scan_chunk(material + k);
                    counts[k / kChunk] = static_cast<uint8_t>(c.covered);
                    max_material = std::max(max_material, c.max_material);
                }
            }
            if (bary) {
                stream_row(g.triangle.data() + row, triangle, bytes);
                stream_row(g.b1.data() + row, b1, bytes);
                stream_row(g.b2.data() + row, b2, bytes);
            }
        }
        bins_[thread].covered += covered;
        bins_[thread].max_material = std::max(bins_[thread].max_material, max_material);
    }

    const RasterMesh& mesh_;
    GBuffer& out_;
    const FragmentMask* mask_;
    CoverageIndex* coverage_; // filled in the resolve when not null
    glm::dmat4 projection_;
    double guard_ = 1;
    int tiles_x_ = 0, tiles_y_ = 0;
    int threads_ = 1;
    std::vector<WindowVertex> window_;
    std::vector<uint8_t> outcode_;
    std::vector<ThreadBins> bins_;        // per thread
    std::vector<ClippedTriangle> pieces_; // every thread's clipped pieces, in thread order
};

} // namespace

RasterStats rasterize(const RasterMesh& mesh, const glm::dmat4& projection, GBuffer& out, int threads,
                      const FragmentMask* mask, CoverageIndex* coverage)
{
    CLS_CHECK(out.width > 0 && out.height > 0 && out.material.size() == out.plane_size());
    CLS_CHECK_OP(out.stride, ==, (out.width + kChunk - 1) / kChunk * kChunk); // as GBuffer::allocate
    CLS_CHECK_OP(mesh.triangle_material.size(), ==, mesh.triangle_count());
    CLS_CHECK_OP(mesh.triangle_cull_back.size(), ==, mesh.triangle_count());
    CLS_CHECK_OP(mesh.triangle_count(), <, size_t(kClipped));
    CLS_CHECK(mesh.normals.size() == mesh.positions.size() && mesh.uvs.size() == mesh.positions.size());
    CLS_CHECK(!out.has_tangents() || mesh.tangents.size() == mesh.positions.size());
    if (threads <= 0)
        threads = worker_threads();
    Rasterizer r(mesh, projection, out, mask, coverage);
    return r.run(threads);
}

} // namespace clshade
