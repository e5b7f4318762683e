#include "host/shade/pixel_shader.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstring>
#include <exception>
#include <iterator>
#include <limits>

#include <time.h>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "host/common/timing.h"
#include "host/image/rgba8.h"
#include "host/common/errors.h"
#include "host/common/parallel.h"
#include "host/opencl/shade_pixels_launch.h"
#include "host/texture/texture.h"

namespace clshade {
namespace {

// Point lights with a finite range in structure-of-arrays form, padded to a multiple of
// 4 with lights that reach nothing, for testing four at a time against boxes.
struct SphereSet {
    std::vector<float> x, y, z, r2;
    std::vector<uint32_t> index; // the light's index in the scene
    void clear() { x.clear(), y.clear(), z.clear(), r2.clear(), index.clear(); }
    void add(float cx, float cy, float cz, float cr2, uint32_t i)
    {
        x.push_back(cx), y.push_back(cy), z.push_back(cz), r2.push_back(cr2), index.push_back(i);
    }
    void pad()
    {
        while (x.size() % 4 != 0)
            add(0, 0, 0, -1, 0); // a negative squared radius reaches nothing
    }
};

// Calls found(k) for each sphere k of `set` that reaches the box [lo, hi] (the squared
// distance from its centre to the box at most its r2), in order.
template <typename Found>
void spheres_reaching_box(const SphereSet& set, const float* lo, const float* hi, Found found)
{
    const size_t n = set.x.size();
#if defined(__SSE2__)
    const __m128 zero = _mm_setzero_ps();
    const __m128 lx = _mm_set1_ps(lo[0]), ly = _mm_set1_ps(lo[1]), lz = _mm_set1_ps(lo[2]);
    const __m128 hx = _mm_set1_ps(hi[0]), hy = _mm_set1_ps(hi[1]), hz = _mm_set1_ps(hi[2]);
    for (size_t k = 0; k < n; k += 4) {
        const __m128 cx = _mm_loadu_ps(&set.x[k]), cy = _mm_loadu_ps(&set.y[k]), cz = _mm_loadu_ps(&set.z[k]);
        const __m128 dx = _mm_max_ps(_mm_max_ps(_mm_sub_ps(lx, cx), _mm_sub_ps(cx, hx)), zero);
        const __m128 dy = _mm_max_ps(_mm_max_ps(_mm_sub_ps(ly, cy), _mm_sub_ps(cy, hy)), zero);
        const __m128 dz = _mm_max_ps(_mm_max_ps(_mm_sub_ps(lz, cz), _mm_sub_ps(cz, hz)), zero);
        const __m128 d2 = _mm_add_ps(_mm_add_ps(_mm_mul_ps(dx, dx), _mm_mul_ps(dy, dy)), _mm_mul_ps(dz, dz));
        int bits = _mm_movemask_ps(_mm_cmple_ps(d2, _mm_loadu_ps(&set.r2[k])));
        for (int j = 0; bits != 0; ++j, bits >>= 1)
            if (bits & 1)
                found(k + j);
    }
#else
    for (size_t k = 0; k < n; ++k) {
        const float c[3] = {set.x[k], set.y[k], set.z[k]};
        float d2 = 0;
        for (int a = 0; a < 3; ++a) {
            const float d = std::max({lo[a] - c[a], 0.0f, c[a] - hi[a]});
            d2 += d * d;
        }
        if (d2 <= set.r2[k])
            found(k);
    }
#endif
}

[[maybe_unused]] bool finite_bits(float v)
{
    uint32_t bits;
    std::memcpy(&bits, &v, 4);
    return (bits & 0x7F800000u) != 0x7F800000u;
}

// The widest chunk the preparation pass handles (PixelShader::set_chunk_pixels).
constexpr int kMaxChunk = 64;

// Fills `count` pixels (a multiple of 16) of `out` from `base` with the background
// (background_rgba8: the same packed as RGBA8). Non-temporal stores where available: the
// lines are written whole, so they need not be read first (half the memory traffic of a
// plain fill; the caller fences before the kernel and the caller's reads).
void fill_background(Image& out, size_t base, int count, const ClsFrame& frame, uint32_t background_rgba8)
{
#if defined(__SSE2__)
    if (out.format == PixelFormat::Rgba8) {
        const __m128i v = _mm_set1_epi32(static_cast<int>(background_rgba8));
        auto* p = reinterpret_cast<__m128i*>(&out.rgba8[base]); // 64-byte aligned: page-aligned plane
        for (int i = 0; i < count / 4; ++i)
            _mm_stream_si128(p + i, v);
    } else {
        PlaneVector<float>* planes[4] = {&out.r, &out.g, &out.b, &out.a};
        for (int c = 0; c < 4; ++c) {
            const __m128 v = _mm_set1_ps(frame.background[c]);
            float* p = planes[c]->data() + base;
            for (int i = 0; i < count; i += 4)
                _mm_stream_ps(p + i, v);
        }
    }
#else
    if (out.format == PixelFormat::Rgba8) {
        std::fill_n(&out.rgba8[base], count, background_rgba8);
    } else {
        std::fill_n(&out.r[base], count, frame.background[0]);
        std::fill_n(&out.g[base], count, frame.background[1]);
        std::fill_n(&out.b[base], count, frame.background[2]);
        std::fill_n(&out.a[base], count, frame.background[3]);
    }
#endif
}

// Grows the box [lo, hi] (3 floats each) by the positions of the covered pixels of
// [base, base + count) whose position is finite (count a multiple of 16). Pixels whose
// normal is not finite are shaded as the background, but counting them only widens the
// box: light lists stay conservative.
void grow_bounds(const GBuffer& g, size_t base, int count, float* lo, float* hi)
{
    const float* planes[3] = {&g.px[base], &g.py[base], &g.pz[base]};
    const uint32_t* m = &g.material[base];
#if defined(__SSE2__)
    const __m128 inf = _mm_set1_ps(std::numeric_limits<float>::infinity());
    const __m128 minus_inf = _mm_set1_ps(-std::numeric_limits<float>::infinity());
    const __m128i exponent = _mm_set1_epi32(0x7F800000), none = _mm_set1_epi32(-1);
    __m128 vlo[3] = {inf, inf, inf}, vhi[3] = {minus_inf, minus_inf, minus_inf};
    for (int k = 0; k < count; k += 4) {
        // Lanes kept: covered, and every coordinate finite (exponent bits not all ones).
        __m128i keep =
            _mm_xor_si128(_mm_cmpeq_epi32(_mm_load_si128(reinterpret_cast<const __m128i*>(m + k)), none), none);
        __m128 p[3];
        for (int a = 0; a < 3; ++a) {
            p[a] = _mm_load_ps(planes[a] + k);
            const __m128i e = _mm_and_si128(_mm_castps_si128(p[a]), exponent);
            keep = _mm_andnot_si128(_mm_cmpeq_epi32(e, exponent), keep);
        }
        const __m128 mask = _mm_castsi128_ps(keep);
        for (int a = 0; a < 3; ++a) {
            // Dropped lanes become +inf for the minimum and -inf for the maximum.
            vlo[a] = _mm_min_ps(vlo[a], _mm_or_ps(_mm_and_ps(mask, p[a]), _mm_andnot_ps(mask, inf)));
            vhi[a] = _mm_max_ps(vhi[a], _mm_or_ps(_mm_and_ps(mask, p[a]), _mm_andnot_ps(mask, minus_inf)));
        }
    }
    for (int a = 0; a < 3; ++a) {
        alignas(16) float l[4], h[4];
        _mm_store_ps(l, vlo[a]);
        _mm_store_ps(h, vhi[a]);
        lo[a] = std::min({lo[a], l[0], l[1], l[2], l[3]});
        hi[a] = std::max({hi[a], h[0], h[1], h[2], h[3]});
    }
#else
    for (int k = 0; k < count; ++k) {
        const float p[3] = {planes[0][k], planes[1][k], planes[2][k]};
        if (m[k] == kNoMaterial || !finite_bits(p[0]) || !finite_bits(p[1]) || !finite_bits(p[2]))
            continue;
        for (int a = 0; a < 3; ++a) {
            lo[a] = std::min(lo[a], p[a]);
            hi[a] = std::max(hi[a], p[a]);
        }
    }
#endif
}

// The preparation pass over rows [y0, y1), from the coverage index: lists the chunks of
// `chunk` pixels that hold a covered pixel (returns their count), fills the others of `out` with the background
// (runs of uncovered chunks at once) and, when lo/hi are given, grows each light tile's
// bounds by the positions it shades. Bands start on tile rows, so no two bands share a
// tile. Only the index is read for coverage (1 byte per 16 pixels); the kernel tests the
// inputs for finiteness itself (the background for the others, and their count).
size_t scan_band(const GBuffer& g, const CoverageIndex& coverage, int chunk, int y0, int y1, uint32_t tiles_x,
                 const ClsFrame& frame, uint32_t background_rgba8, Image& out, float* lo, float* hi,
                 std::vector<uint32_t>& chunks)
{
    // Room for every chunk of the band (kept between calls); the list is the first
    // entries, as many as the returned count.
    chunks.resize(std::max(chunks.size(), static_cast<size_t>(y1 - y0) * (g.stride / chunk)));
    uint32_t* next = chunks.data();
    const int per_chunk = chunk / kChunk; // index entries per chunk
    for (int y = y0; y < y1; ++y) {
        const uint8_t* counts = &coverage.covered[coverage.chunk(0, y)];
        int empty_from = -1; // first pixel of the current run of uncovered chunks
        for (int x0 = 0; x0 < g.stride; x0 += chunk) {
            // Eight empty chunks at once (the common case in an empty part of the frame).
            if (per_chunk == 1 && empty_from >= 0 && x0 + 8 * kChunk <= g.stride) {
                uint64_t eight;
                std::memcpy(&eight, counts + x0 / kChunk, 8);
                if (eight == 0) {
                    x0 += 7 * kChunk;
                    continue;
                }
            }
            int covered = 0;
            for (int k = 0; k < per_chunk; ++k)
                covered += counts[x0 / kChunk + k];
            if (covered == 0) {
                if (empty_from < 0)
                    empty_from = x0;
                continue;
            }
            if (empty_from >= 0) {
                fill_background(out, g.index(empty_from, y), x0 - empty_from, frame, background_rgba8);
                empty_from = -1;
            }
            const size_t base = g.index(x0, y);
            *next++ = static_cast<uint32_t>(base);
            if (lo != nullptr) {
                // Grow the light tile's bounds by the chunk's shaded positions (a chunk lies
                // in one tile: 16 divides the tile side).
                const size_t t =
                    (static_cast<size_t>(y / kLightTile) * tiles_x + static_cast<size_t>(x0 / kLightTile)) * 3;
                grow_bounds(g, base, chunk, &lo[t], &hi[t]);
            }
        }
        if (empty_from >= 0)
            fill_background(out, g.index(empty_from, y), g.stride - empty_from, frame, background_rgba8);
    }
#if defined(__SSE2__)
    _mm_sfence(); // the background's non-temporal stores are visible before anyone reads them
#endif
    return static_cast<size_t>(next - chunks.data());
}

// Throws the error for the first covered pixel whose material is not below
// material_count (the coverage index says there is one).
[[noreturn]] void throw_bad_material(const GBuffer& g, size_t material_count)
{
    for (int y = 0; y < g.height; ++y)
        for (int x = 0; x < g.stride; ++x) {
            const uint32_t m = g.material[g.index(x, y)];
            if (m != kNoMaterial && m >= material_count)
                throw input_error("G-buffer pixel (", x, ", ", y, "): material ", m,
                                  ", expected an index below the scene's ", material_count, " materials");
        }
    throw input_error("G-buffer: its coverage index names material ", material_count,
                      " or above, which no pixel has (a stale index)");
}

// Lights per tile (tiled deferred shading). A light goes into a tile's list when it is
// directional, has no finite range, or its range reaches the tile's box of shaded
// positions. Lights are first culled against blocks of kBlock x kBlock tiles, so the
// per-tile test only sees the few lights near the block; blocks rows are shared by the
// threads. offsets gets tiles + 1 entries, indices the lists in tile order.
void build_light_lists(const std::vector<ClsLight>& lights, const std::vector<float>& lo, const std::vector<float>& hi,
                       uint32_t tiles_x, uint32_t tiles_y, int threads, std::vector<uint32_t>& offsets,
                       std::vector<uint32_t>& indices)
{
    constexpr uint32_t kBlock = 8;
    const uint32_t blocks_x = (tiles_x + kBlock - 1) / kBlock;
    const uint32_t blocks_y = (tiles_y + kBlock - 1) / kBlock;
    std::vector<uint32_t> always; // directional lights and lights without a range
    // The others, with squared ranges widened by 1e-5 so that rounding never drops a light
    // the kernel's own test (d <= range) keeps: the lists stay conservative.
    SphereSet ranged;
    for (uint32_t i = 0; i < lights.size(); ++i) {
        const ClsLight& l = lights[i];
        const float r = l.attenuation[3];
        if (l.position[3] == 0 || !std::isfinite(r))
            always.push_back(i);
        else
            ranged.add(l.position[0], l.position[1], l.position[2], r * r * 1.00001f, i);
    }
    ranged.pad();
    struct BlockRow {
        std::vector<uint32_t> counts;  // per tile of the block row, row-major
        std::vector<uint32_t> indices; // the lists in the same order
    };
    std::vector<BlockRow> rows(blocks_y);
    std::atomic<uint32_t> next{0};
    run_parallel(threads, [&](int) {
        std::vector<uint32_t> candidates;
        std::vector<SphereSet> block_lights(blocks_x);
        for (uint32_t by = next++; by < blocks_y; by = next++) {
            const uint32_t ty0 = by * kBlock, ty1 = std::min(tiles_y, ty0 + kBlock);
            // The block's bounds, then the lights that reach them.
            for (uint32_t bx = 0; bx < blocks_x; ++bx) {
                float blo[3] = {INFINITY, INFINITY, INFINITY}, bhi[3] = {-INFINITY, -INFINITY, -INFINITY};
                const uint32_t tx0 = bx * kBlock, tx1 = std::min(tiles_x, tx0 + kBlock);
                for (uint32_t ty = ty0; ty < ty1; ++ty)
                    for (uint32_t tx = tx0; tx < tx1; ++tx)
                        for (int a = 0; a < 3; ++a) {
                            const size_t t = (static_cast<size_t>(ty) * tiles_x + tx) * 3 + a;
                            blo[a] = std::min(blo[a], lo[t]);
                            bhi[a] = std::max(bhi[a], hi[t]);
                        }
                SphereSet& near = block_lights[bx];
                near.clear();
                if (blo[0] > bhi[0])
                    continue; // nothing shaded in the block
                spheres_reaching_box(ranged, blo, bhi, [&](size_t k) {
                    near.add(ranged.x[k], ranged.y[k], ranged.z[k], ranged.r2[k], ranged.index[k]);
                });
                near.pad();
            }
            BlockRow& row = rows[by];
            row.counts.assign(static_cast<size_t>(ty1 - ty0) * tiles_x, 0);
            row.indices.clear();
            for (uint32_t ty = ty0; ty < ty1; ++ty)
                for (uint32_t tx = 0; tx < tiles_x; ++tx) {
                    const size_t t = static_cast<size_t>(ty) * tiles_x + tx;
                    if (!(lo[3 * t] <= hi[3 * t]))
                        continue; // nothing shaded in the tile
                    const size_t before = row.indices.size();
                    // Merge the always-on lights and the block's candidates in index order.
                    const SphereSet& near = block_lights[tx / kBlock];
                    candidates.clear();
                    spheres_reaching_box(near, &lo[3 * t], &hi[3 * t],
                                         [&](size_t k) { candidates.push_back(near.index[k]); });
                    std::merge(always.begin(), always.end(), candidates.begin(), candidates.end(),
                               std::back_inserter(row.indices));
                    row.counts[static_cast<size_t>(ty - ty0) * tiles_x + tx] =
                        static_cast<uint32_t>(row.indices.size() - before);
                }
        }
    });
    offsets.assign(1, 0);
    offsets.reserve(static_cast<size_t>(tiles_x) * tiles_y + 1);
    indices.clear();
    for (const BlockRow& row : rows) {
        for (uint32_t c : row.counts)
            offsets.push_back(offsets.back() + c);
        indices.insert(indices.end(), row.indices.begin(), row.indices.end());
    }
}

} // namespace

void premultiply(ClsMaterial& m, std::vector<ClsLight>& lights, ClsFrame& frame, bool scale_255)
{
    const double scale = scale_255 ? 255.0 : 1.0;
    for (ClsLight& l : lights)
        for (int c = 0; c < 4; ++c) {
            l.diffuse[c] = static_cast<float>(scale * l.diffuse[c] * m.kd[c]);
            l.specular[c] = static_cast<float>(scale * l.specular[c] * m.ks[c]);
        }
    for (int c = 0; c < 4; ++c) {
        frame.ambient_sum[c] = static_cast<float>(scale * frame.ambient_sum[c] * m.ka[c]);
        m.ke[c] = static_cast<float>(scale * m.ke[c]);
    }
}

namespace {

// Whether shade() tries per-tile light lists, before it knows whether they pay: more than
// one light and some point light with a finite range (after the cutoff), or as forced.
bool tries_light_lists(const ShadingInputs& inputs, const std::vector<float>& ranges, const ShadeOptions& options)
{
    if (options.light_lists >= 0)
        return options.light_lists == 1;
    bool finite_range = false;
    for (size_t i = 0; i < inputs.lights.size(); ++i)
        finite_range = finite_range || (inputs.lights[i].position[3] != 0 && std::isfinite(ranges[i]));
    return finite_range && inputs.lights.size() > 1;
}

// The kernel variant shade() runs: the scene's (choose_variant), the chunk width, every
// term kept when asked, and the single material premultiplied where it can be.
KernelVariant shading_variant(const ShadingInputs& inputs, bool float_output, bool lists, int chunk,
                              const ShadeOptions& options)
{
    KernelVariant variant = choose_variant(inputs, float_output, lists);
    variant.chunk_pixels = chunk;
    if (!options.skip_terms)
        variant.keep_every_term();
    if (variant.can_premultiply()) {
        variant.premultiplied = true;
        variant.scale_255 = !float_output && !variant.textures;
    }
    return variant;
}

} // namespace

ShadeStats PixelShader::shade(const GBuffer& g, const ShadingInputs& inputs, Image& out, const CoverageIndex* coverage,
                              const ShadeOptions& options)
{
    const auto start = Clock::now();
    CLS_CHECK(!inputs.materials.empty());
    ShadeStats stats;
    ClsFrame frame = inputs.frame;
    frame.width = static_cast<uint32_t>(g.width);
    frame.height = static_cast<uint32_t>(g.height);
    frame.stride = static_cast<uint32_t>(g.stride);
    frame.tiles_x = static_cast<uint32_t>((g.stride + kLightTile - 1) / kLightTile);
    out.allocate(g.width, g.height, g.stride, out.format);

    // Kernel-side lights carry the effective range (own range shortened by the cutoff).
    std::vector<ClsLight> lights = inputs.lights;
    const std::vector<float> ranges = effective_ranges(inputs);
    for (size_t i = 0; i < lights.size(); ++i)
        lights[i].attenuation[3] = ranges[i];
    bool lists = tries_light_lists(inputs, ranges, options);

    // The coverage index: the rasterizer's, or one pass over the material plane.
    CoverageIndex own;
    if (coverage == nullptr) {
        own = index_coverage(g);
        coverage = &own;
    }
    CLS_CHECK(coverage->fits(g));
    if (coverage->pixels_covered > 0 && coverage->max_material >= inputs.materials.size())
        throw_bad_material(g, inputs.materials.size());
    if (kernel_maps_surfaces(inputs.textures.get()) && !g.has_tangents())
        throw input_error("G-buffer: no tangent planes (T.X T.Y T.Z T.W), but a material of the scene has a "
                          "mapping; expected a G-buffer rasterized from meshes with texture coordinates "
                          "(clshade render --gbuffer-out writes them)");

    // Chunks wider than the kernel's 16 lanes need rows that they divide and no light
    // lists (a chunk must lie in one light tile).
    const int wanted = options.chunk_pixels;
    const bool wide = wanted > kChunk && wanted <= kMaxChunk && g.stride % wanted == 0 && !lists;
    const int chunk = wide ? wanted : kChunk;
    stats.chunk_pixels = chunk;
    std::vector<float> lo, hi;
    list_chunks(g, *coverage, frame, chunk, lists ? &lo : nullptr, lists ? &hi : nullptr, out);
    stats.pixels_covered = coverage->pixels_covered; // less the kernel's invalid pixels, below
    stats.scan_ms = ms_since(start);
    tile_offsets_.assign(1, 0);
    tile_lights_.clear();
    if (lists)
        lists = make_light_lists(lights, lo, hi, frame.tiles_x, options.light_lists < 0);
    stats.light_lists = lists;
    stats.light_pairs = tile_lights_.size();
    stats.chunks = chunks_.size();
    stats.prepare_ms = ms_since(start);

    const bool float_output = out.format == PixelFormat::Float;
    const KernelVariant variant = shading_variant(inputs, float_output, lists, chunk, options);
    std::vector<ClsMaterial> materials = inputs.materials;
    if (variant.premultiplied)
        premultiply(materials[0], lights, frame, variant.scale_255);
    stats.variant = build_options(variant);
    if (inputs.precision == Precision::Double && !runtime_.device().fp64)
        throw input_error("precision \"double\": the device ", runtime_.device().name,
                          " has no cl_khr_fp64, expected a device with double precision");
    if (!chunks_.empty())
        launch(options, frame, materials, lights, g, inputs, out, stats);
    stats.total_ms = ms_since(start);
    return stats;
}

void PixelShader::list_chunks(const GBuffer& g, const CoverageIndex& coverage, const ClsFrame& frame, int chunk,
                              std::vector<float>* lo, std::vector<float>* hi, Image& out)
{
    // One pass over the index: list the chunks with a covered pixel, fill the others with
    // the background, and gather each light tile's bounds of the positions it shades.
    const uint32_t tiles_y = static_cast<uint32_t>((g.height + kLightTile - 1) / kLightTile);
    const size_t tiles = static_cast<size_t>(frame.tiles_x) * tiles_y;
    if (lo != nullptr) {
        lo->assign(tiles * 3, std::numeric_limits<float>::infinity());
        hi->assign(tiles * 3, -std::numeric_limits<float>::infinity());
    }
    const uint32_t background_rgba8 = pack_rgba8(frame.background);
    // Bands of whole tile rows, one per thread; each band's list is kept between calls.
    const int threads = std::min<int>(worker_threads(), static_cast<int>(tiles_y));
    band_chunks_.resize(std::max<size_t>(band_chunks_.size(), threads));
    std::vector<size_t> band_counts(threads);
    run_parallel(threads, [&](int t) {
        const int y0 = static_cast<int>(tiles_y * t / threads) * kLightTile;
        const int y1 = std::min(g.height, static_cast<int>(tiles_y * (t + 1) / threads) * kLightTile);
        band_counts[t] = scan_band(g, coverage, chunk, y0, y1, frame.tiles_x, frame, background_rgba8, out,
                                   lo ? lo->data() : nullptr, hi ? hi->data() : nullptr, band_chunks_[t]);
    });
    chunks_.clear();
    for (int t = 0; t < threads; ++t)
        chunks_.insert(chunks_.end(), band_chunks_[t].begin(), band_chunks_[t].begin() + band_counts[t]);
}

bool PixelShader::make_light_lists(const std::vector<ClsLight>& lights, const std::vector<float>& lo,
                                   const std::vector<float>& hi, uint32_t tiles_x, bool automatic)
{
    const size_t tiles = lo.size() / 3;
    const uint32_t tiles_y = static_cast<uint32_t>(tiles / tiles_x);
    const int threads = std::min<int>(worker_threads(), static_cast<int>(tiles_y));
    build_light_lists(lights, lo, hi, tiles_x, tiles_y, threads, tile_offsets_, tile_lights_);
    // Lists that cull almost nothing (ranges that reach most of the frame, as a tiny
    // light_cutoff gives) only add the kernel's per-light tests and the indirection: in
    // automatic mode, shade without them (the per-lane range test stays exact).
    size_t covered_tiles = 0;
    for (size_t t = 0; t < tiles; ++t)
        covered_tiles += lo[3 * t] <= hi[3 * t];
    if (automatic && tile_lights_.size() * 10 >= covered_tiles * lights.size() * 9) {
        tile_offsets_.assign(1, 0);
        tile_lights_.clear();
        return false;
    }
    return true;
}

cl::Kernel& PixelShader::kernel_for(const std::string& options)
{
    // One kernel object per variant, kept: creating it again costs every frame.
    auto found = kernels_.find(options);
    if (found == kernels_.end())
        found = kernels_.emplace(options, runtime_.kernel("shade_pixels.cl", "shade_pixels", options)).first;
    return found->second;
}

void PixelShader::prebuild(const ShadingInputs& inputs, PixelFormat format, const ShadeOptions& options)
{
    // Wide chunks depend on the G-buffer's stride; no materials and a missing fp64 are
    // shade()'s errors to report.
    if (options.chunk_pixels != kChunk || inputs.materials.empty() ||
        (inputs.precision == Precision::Double && !runtime_.device().fp64))
        return;
    const bool lists = tries_light_lists(inputs, effective_ranges(inputs), options);
    kernel_for(build_options(shading_variant(inputs, format == PixelFormat::Float, lists, kChunk, options)));
}

void PixelShader::launch(const ShadeOptions& options, const ClsFrame& frame,
                         const std::vector<ClsMaterial>& materials, const std::vector<ClsLight>& lights,
                         const GBuffer& g, const ShadingInputs& inputs, Image& out, ShadeStats& stats)
{
    cl::Kernel& kernel = kernel_for(stats.variant);
    cl_call("running shade_pixels", [&] {
        ShadePixelsInputs args;
        args.frame = &frame;
        args.materials = &materials;
        args.lights = &lights;
        args.gbuffer = &g;
        args.chunks = &chunks_;
        args.tile_offsets = &tile_offsets_;
        args.tile_lights = &tile_lights_;
        args.textures = inputs.textures.get();
        ShadePixelsLaunch launch(runtime_, kernel, args, image_output_buffers(runtime_.context(), out));
        const double cpu_before = process_cpu_ms();
        cl::Event done = launch.enqueue(options.local_size);
        // Map and unmap to make the host copy current (zero-copy on PoCL). Non-blocking:
        // the in-order queue runs them after the kernel, and finish() waits for all.
        const size_t plane = g.plane_size() * sizeof(float);
        for (cl::Buffer& b : launch.outputs()) {
            void* p = runtime_.queue().enqueueMapBuffer(b, CL_FALSE, CL_MAP_READ, 0, plane);
            runtime_.queue().enqueueUnmapMemObject(b, p);
        }
        runtime_.queue().finish();
        stats.kernel_cpu_ms = process_cpu_ms() - cpu_before;
        stats.pixels_invalid = launch.invalid_pixels();
        stats.pixels_covered -= stats.pixels_invalid;
        stats.kernel_ms = event_ms(done);
        return 0;
    });
}

} // namespace clshade
