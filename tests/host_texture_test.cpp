// Textures on the host: sampling against hand-computed texels, loading through
// OpenImageIO, multitexturing, the scene fields, generated texture coordinates and the
// rasterizer's mask test.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include <OpenImageIO/imageio.h>
#include <glm/gtc/matrix_transform.hpp>
#include <nlohmann/json.hpp>

#include "host/common/errors.h"
#include "host/texture/uv_generation.h"
#include "host/texture/sampling.h"
#include "host/gbuffer/gbuffer.h"
#include "host/raster/rasterizer.h"
#include "host/model/kernel_variant.h"
#include "host/texture/texture.h"
#include "tests/test_support.h"

namespace clshade {
namespace {

using test::scene_error;
using test::scene_with_materials;
// The build options of a variant with only the texture flags set.
std::string texture_options(const SceneTextures* textures)
{
    KernelVariant v;
    set_texture_flags(v, textures);
    return build_options(v);
}

// A texture whose texel (x, y) holds r = x + 10 y, g = 100 + x, b = 200 + y, a = 1
// (row y = 0 at the bottom), so that every sample names the texels it read.
TextureImage numbered(int w, int h)
{
    TextureImage t;
    t.width = w, t.height = h;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
            t.rgba.insert(t.rgba.end(), {float(x + 10 * y), float(100 + x), float(200 + y), 1.0f});
    return t;
}

// A sampled colour (glm is built with xyzw names only).
struct Rgba {
    double r, g, b, a;
    bool operator==(const Rgba& o) const { return r == o.r && g == o.g && b == o.b && a == o.a; }
};
std::ostream& operator<<(std::ostream& out, const Rgba& c)
{
    return out << "(" << c.r << ", " << c.g << ", " << c.b << ", " << c.a << ")";
}

struct Sampler {
    SceneTextures textures{false}; // float texels: the numbered textures are not bytes
    ClsTextureBinding binding{};

    Sampler(const TextureImage& image, WrapMode wrap, FilterMode filter)
    {
        binding = textures.add(image);
        binding.flags |= (wrap == WrapMode::Clamp ? CLS_TEX_CLAMP : 0u) |
                         (filter == FilterMode::Nearest ? CLS_TEX_NEAREST : 0u);
    }
    Rgba operator()(double u, double v) const
    {
        double c[4];
        sample_texture(textures, binding, u, v, c);
        return {c[0], c[1], c[2], c[3]};
    }
};

// Sampling is exact up to double rounding of the hand-computed weights.
constexpr double kExact = 1e-12;

TEST(TextureSampling, TexelCentresGiveTheTexelInEveryMode)
{
    const TextureImage t = numbered(3, 2); // not a power of two
    for (WrapMode wrap : {WrapMode::Repeat, WrapMode::Clamp})
        for (FilterMode filter : {FilterMode::Linear, FilterMode::Nearest}) {
            Sampler s(t, wrap, filter);
            for (int y = 0; y < 2; ++y)
                for (int x = 0; x < 3; ++x) {
                    Rgba c = s((x + 0.5) / 3, (y + 0.5) / 2);
                    EXPECT_NEAR(c.r, x + 10 * y, kExact) << x << "," << y;
                    EXPECT_NEAR(c.g, 100 + x, kExact);
                    EXPECT_NEAR(c.b, 200 + y, kExact);
                    EXPECT_EQ(c.a, 1.0);
                }
        }
}

TEST(TextureSampling, LinearInteriorAgreesWithHandComputedWeights)
{
    // u = 0.25 on 3 texels: 0.75 - 0.5 = 0.25 -> columns 0, 1, weight 0.25;
    // v = 0.6 on 2 texels: 1.2 - 0.5 = 0.7 -> rows 0, 1, weight 0.7.
    // r = lerp(lerp(0, 1, .25), lerp(10, 11, .25), .7) = 0.25 + 7 = 7.25.
    for (WrapMode wrap : {WrapMode::Repeat, WrapMode::Clamp}) {
        Sampler s(numbered(3, 2), wrap, FilterMode::Linear);
        Rgba c = s(0.25, 0.6);
        EXPECT_NEAR(c.r, 7.25, kExact);
        EXPECT_NEAR(c.g, 100.25, kExact);
        EXPECT_NEAR(c.b, 200.7, kExact);
    }
}

TEST(TextureSampling, CornersAndEdgesFollowTheWrapMode)
{
    const TextureImage t = numbered(3, 2);
    Sampler repeat(t, WrapMode::Repeat, FilterMode::Linear);
    Sampler clamp(t, WrapMode::Clamp, FilterMode::Linear);
    // (0, 0): texel coordinates (-0.5, -0.5). Repeat blends the four corner texels
    // (2,1) (0,1) (2,0) (0,0) equally: (12 + 10 + 2 + 0) / 4; clamp gives texel (0, 0).
    EXPECT_NEAR(repeat(0, 0).r, 6.0, kExact);
    EXPECT_NEAR(clamp(0, 0).r, 0.0, kExact);
    // (1, 1): (2.5, 1.5): repeat blends (2,1) (0,1) (2,0) (0,0) again; clamp gives (2, 1).
    EXPECT_NEAR(repeat(1, 1).r, 6.0, kExact);
    EXPECT_NEAR(clamp(1, 1).r, 12.0, kExact);
    // The right edge at row 0's centre: repeat halves (2,0) and (0,0), clamp is (2,0).
    EXPECT_NEAR(repeat(1, 0.25).r, 1.0, kExact);
    EXPECT_NEAR(clamp(1, 0.25).r, 2.0, kExact);
    // The top edge at column 1's centre: repeat halves (1,1) and (1,0); clamp is (1,1).
    EXPECT_NEAR(repeat(0.5, 1).r, 6.0, kExact);
    EXPECT_NEAR(clamp(0.5, 1).r, 11.0, kExact);
    // Far outside: repeat is periodic (u + k, v + k), clamp is the edge texel.
    for (double k : {-3.0, -1.0, 1.0, 7.0}) {
        EXPECT_NEAR(repeat(0.25 + k, 0.6 + k).r, 7.25, 1e-9) << k;
        EXPECT_NEAR(repeat(0.25 + k, 0.6 + k).b, 200.7, 1e-9) << k;
    }
    EXPECT_NEAR(clamp(-5, 0.25).r, 0.0, kExact);
    EXPECT_NEAR(clamp(5, 0.25).r, 2.0, kExact);
    EXPECT_NEAR(clamp(0.5, 9).r, 11.0, kExact);
}

TEST(TextureSampling, NearestTakesTheTexelContainingTheCoordinate)
{
    const TextureImage t = numbered(3, 2);
    Sampler repeat(t, WrapMode::Repeat, FilterMode::Nearest);
    Sampler clamp(t, WrapMode::Clamp, FilterMode::Nearest);
    // u = 0.25 -> 0.75 -> column 0; v = 0.6 -> 1.2 -> row 1.
    EXPECT_EQ(repeat(0.25, 0.6).r, 10.0);
    EXPECT_EQ(repeat(0.5, 0.4).r, 1.0); // 1.5 -> column 1, 0.8 -> row 0
    // u = 1 is texel column 3: repeat wraps to column 0, clamp keeps column 2.
    EXPECT_EQ(repeat(1.0, 0.25).r, 0.0);
    EXPECT_EQ(clamp(1.0, 0.25).r, 2.0);
    // u = -0.1 is column -0.3 -> -1: repeat gives column 2, clamp column 0.
    EXPECT_EQ(repeat(-0.1, 0.25).r, 2.0);
    EXPECT_EQ(clamp(-0.1, 0.25).r, 0.0);
    // (0, 0) is texel (0, 0) in both.
    EXPECT_EQ(repeat(0, 0).r, 0.0);
    EXPECT_EQ(clamp(0, 0).r, 0.0);
}

TEST(TextureSampling, PowerOfTwoAndOneTexel)
{
    Sampler four(numbered(4, 4), WrapMode::Repeat, FilterMode::Linear);
    // (0.5, 0.5) on 4x4: (1.5, 1.5) -> texels (1,1) (2,1) (1,2) (2,2), weight 0.5 each.
    EXPECT_NEAR(four(0.5, 0.5).r, (11 + 12 + 21 + 22) / 4.0, kExact);
    // 1x1: every coordinate, mode and filter gives the texel.
    TextureImage one;
    one.width = one.height = 1;
    one.rgba = {0.2f, 0.4f, 0.6f, 0.8f};
    for (WrapMode wrap : {WrapMode::Repeat, WrapMode::Clamp})
        for (FilterMode filter : {FilterMode::Linear, FilterMode::Nearest}) {
            Sampler s(one, wrap, filter);
            for (double u : {-2.5, 0.0, 0.3, 1.0, 17.2})
                EXPECT_EQ(s(u, 1 - u), (Rgba{0.2f, 0.4f, 0.6f, 0.8f}));
        }
}

TEST(TextureSampling, PackedAndFloatBuffersSampleAlike)
{
    // An 8-bit image in the RGBA8 buffer (blend on bytes, then / 255) and in the float
    // buffer (bytes / 255, then blend) agree to double rounding.
    TextureImage t;
    t.width = 5, t.height = 3, t.eight_bit = true;
    for (int i = 0; i < 15 * 4; ++i)
        t.rgba.push_back(static_cast<float>((i * 37) % 256) / 255.0f);
    SceneTextures packed(true), floats(false);
    ClsTextureBinding bp = packed.add(t), bf = floats.add(t);
    for (double u : {-0.3, 0.1, 0.5, 0.77, 1.4})
        for (double v : {-0.2, 0.3, 0.9}) {
            double a[4], b[4];
            sample_texture(packed, bp, u, v, a);
            sample_texture(floats, bf, u, v, b);
            for (int c = 0; c < 4; ++c)
                EXPECT_NEAR(a[c], b[c], 1e-7) << u << "," << v;
        }
}

TEST(TextureSampling, BadCoordinatesStayInsideTheImage)
{
    const double inf = std::numeric_limits<double>::infinity();
    const double nan = std::numeric_limits<double>::quiet_NaN();
    Sampler s(numbered(3, 2), WrapMode::Repeat, FilterMode::Linear);
    // Not finite: sampled at 0, like (0, 0).
    EXPECT_EQ(s(nan, nan), s(0, 0));
    EXPECT_EQ(s(inf, -inf), s(0, 0));
    for (double u : {1e30, -1e30, 65535.9, -4097.3}) {
        Rgba c = s(u, u);
        EXPECT_TRUE(c.r >= 0 && c.r <= 12) << u << " -> " << c.r;
    }
}

TEST(TextureSampling, LinearIsTheTexelCoordinateOnARamp)
{
    // r = column index: with linear filtering the sample is u * width - 1/2 exactly,
    // between the first and the last texel centre (non-power-of-two width).
    Sampler s(numbered(1000, 1), WrapMode::Clamp, FilterMode::Linear);
    for (double u : {0.1234567, 0.5000001, 0.9876543, 0.0005, 0.9995})
        EXPECT_NEAR(s(u, 0.5).r, u * 1000 - 0.5, 1e-9) << u;
}

// ---- Materials: multitexturing, replace, masks ---------------------------------------

TextureImage constant(float r, float g, float b, float a)
{
    TextureImage t;
    t.width = t.height = 1;
    t.rgba = {r, g, b, a};
    return t;
}

Scene scene_of(const std::string& materials)
{
    return parse_scene(nlohmann::json::parse(R"({"objects": [{"mesh": "m.obj"}], "materials": )" +
                                             materials + "}"),
                       "scene.json", "/s");
}

TEST(TextureMaterials, MultiplyAndAddCombineTheTwoTextures)
{
    Scene scene = scene_of(R"([{"name": "mul", "base_map": "a.png", "second_map": "b.png"},
                               {"name": "add", "base_map": "a.png", "second_map": "b.png", "combine": "add"},
                               {"name": "one", "base_map": "a.png"},
                               {"name": "none"}])");
    auto t = bind_scene_textures(scene, {{"/s/a.png", constant(0.5f, 0.25f, 1.0f, 1.0f)},
                                         {"/s/b.png", constant(0.5f, 0.5f, 0.5f, 0.5f)}});
    ASSERT_TRUE(t);
    EXPECT_TRUE(t->any_texture && t->any_second && !t->any_mask);
    EXPECT_EQ(t->files.size(), 2u); // a.png once for three materials
    double c[4];
    material_texture_colour(*t, 0, 0.3, 0.7, c);
    EXPECT_EQ(glm::dvec4(c[0], c[1], c[2], c[3]), glm::dvec4(0.25, 0.125, 0.5, 0.5));
    material_texture_colour(*t, 1, 0.3, 0.7, c);
    EXPECT_EQ(glm::dvec4(c[0], c[1], c[2], c[3]), glm::dvec4(1.0, 0.75, 1.5, 1.5));
    material_texture_colour(*t, 2, 0.3, 0.7, c);
    EXPECT_EQ(glm::dvec4(c[0], c[1], c[2], c[3]), glm::dvec4(0.5, 0.25, 1.0, 1.0));
    material_texture_colour(*t, 3, 0.3, 0.7, c);
    EXPECT_EQ(glm::dvec4(c[0], c[1], c[2], c[3]), glm::dvec4(1.0)); // no texture: white
    EXPECT_EQ(texture_options(t.get()), "-cl-std=CL1.2 -DCLS_TEXTURES -DCLS_TEX_SECOND");
}

TEST(TextureMaterials, MaskDiscardsWhereRedReachesTheThreshold)
{
    Scene scene = scene_of(R"([{"name": "masked", "mask_map": "m.png", "filter": "nearest", "mask_threshold": 0.5},
                               {"name": "plain"}])");
    TextureImage m;
    m.width = 4, m.height = 1;
    m.rgba = {0.0f, 0, 0, 1, 0.49f, 0, 0, 1, 0.5f, 0, 0, 1, 1.0f, 0, 0, 1};
    auto t = bind_scene_textures(scene, {{"/s/m.png", m}});
    ASSERT_TRUE(t);
    EXPECT_FALSE(t->any_texture);
    EXPECT_TRUE(t->any_mask);
    EXPECT_EQ(texture_options(t.get()), "-cl-std=CL1.2"); // the kernels never see the mask
    EXPECT_FALSE(mask_discards(*t, 0, 0.125, 0.5)); // 0    < 0.5: shade
    EXPECT_FALSE(mask_discards(*t, 0, 0.375, 0.5)); // 0.49 < 0.5: shade
    EXPECT_TRUE(mask_discards(*t, 0, 0.625, 0.5));  // 0.5: discard
    EXPECT_TRUE(mask_discards(*t, 0, 0.875, 0.5));  // 1: discard
    EXPECT_FALSE(mask_discards(*t, 1, 0.875, 0.5)); // no mask
    FragmentMask fm = make_fragment_mask(t.get());
    ASSERT_TRUE(fm.discard);
    EXPECT_EQ(fm.has_mask, (std::vector<uint8_t>{1, 0}));
    EXPECT_TRUE(fm.discard(0, 0.875f, 0.5f));
}

// A two-layer scene: a masked quad at z = -2 in front of a plain quad at z = -3. The mask's
// left half is 0 (kept), its right half 1 (discarded): there the back quad must show.
TEST(TextureMaterials, RasterizerShowsWhatLiesBehindADiscardedFragment)
{
    Scene scene = scene_of(R"([{"name": "front", "mask_map": "m.png", "filter": "nearest", "wrap": "clamp"},
                               {"name": "back"}])");
    TextureImage m;
    m.width = 2, m.height = 1;
    m.rgba = {0, 0, 0, 1, 1, 1, 1, 1};
    auto t = bind_scene_textures(scene, {{"/s/m.png", m}});
    RasterMesh mesh;
    auto add = [&](const Mesh& q, float z, uint32_t material) {
        uint32_t first = static_cast<uint32_t>(mesh.positions.size());
        for (size_t i = 0; i < q.positions.size(); ++i) {
            mesh.positions.push_back(q.positions[i] + glm::vec3(0, 0, z));
            mesh.normals.push_back(q.normals[i]);
            mesh.uvs.push_back(q.uvs[i]);
        }
        for (uint32_t i : q.indices)
            mesh.indices.push_back(first + i);
        mesh.triangle_material.insert(mesh.triangle_material.end(), q.triangle_count(), material);
        mesh.triangle_cull_back.insert(mesh.triangle_cull_back.end(), q.triangle_count(), 0);
    };
    add(test::make_quad(-1, -1, 1, 1), -2, 0);
    add(test::make_quad(-4, -4, 4, 4), -3, 1);
    GBuffer g;
    g.allocate(64, 64, false, size_t(1) << 30);
    // 90 degrees: at z = -2 the front quad spans NDC [-0.5, 0.5], pixels [16, 48); its
    // left half (u < 0.5, pixels [16, 32)) is kept, its right half discarded. The back
    // quad covers the whole image.
    const glm::dmat4 projection = glm::perspective(glm::radians(90.0), 1.0, 1.0, 10.0);
    const FragmentMask fm = make_fragment_mask(t.get());
    rasterize(mesh, projection, g, 2, &fm);
    size_t front = 0, back_in_hole = 0, background = 0;
    for (int y = 17; y < 47; ++y)
        for (int x = 17; x < 47; ++x) {
            uint32_t mat = g.material[g.index(x, y)];
            if (x < 31) {
                EXPECT_EQ(mat, 0u) << x << "," << y;
                front += mat == 0;
            } else if (x > 32) {
                EXPECT_EQ(mat, 1u) << x << "," << y;
                back_in_hole += mat == 1;
            }
        }
    for (int y = 0; y < 64; ++y)
        for (int x = 0; x < 64; ++x)
            background += g.material[g.index(x, y)] == kNoMaterial;
    EXPECT_EQ(front, 14u * 30u);
    EXPECT_EQ(back_in_hole, 14u * 30u);
    EXPECT_EQ(background, 0u); // the hole shows the back quad, never the background
    // Without the mask the front quad covers its whole extent.
    rasterize(mesh, projection, g, 2, nullptr);
    EXPECT_EQ(g.material[g.index(40, 32)], 0u);
}

// ---- Scene fields -------------------------------------------------------------------

TEST(TextureScene, FieldsAndDefaults)
{
    Scene s = scene_of(R"([{"name": "a", "base_map": "tex/a.png"},
                           {"name": "b", "base_map": "/abs/b.exr", "second_map": "c.jpg", "combine": "add",
                            "mask_map": "m.png", "mask_threshold": 0.25, "texture_mode": "replace",
                            "wrap": "clamp", "filter": "nearest", "uv": "spherical"},
                           {"name": "c"}])");
    const Material& a = s.materials[0];
    EXPECT_EQ(a.base_map, std::filesystem::path("/s/tex/a.png")); // relative to the scene
    EXPECT_TRUE(a.second_map.empty() && a.mask_map.empty());
    EXPECT_EQ(a.combine, CombineMode::Multiply);
    EXPECT_EQ(a.mask_threshold, 0.6);
    EXPECT_EQ(a.texture_mode, TextureMode::Modulate);
    EXPECT_EQ(a.wrap, WrapMode::Repeat);
    EXPECT_EQ(a.filter, FilterMode::Linear);
    EXPECT_EQ(a.uv, UvMapping::Mesh);
    const Material& b = s.materials[1];
    EXPECT_EQ(b.base_map, std::filesystem::path("/abs/b.exr"));
    EXPECT_EQ(b.second_map, std::filesystem::path("/s/c.jpg"));
    EXPECT_EQ(b.combine, CombineMode::Add);
    EXPECT_EQ(b.mask_map, std::filesystem::path("/s/m.png"));
    EXPECT_EQ(b.mask_threshold, 0.25);
    EXPECT_EQ(b.texture_mode, TextureMode::Replace);
    EXPECT_EQ(b.wrap, WrapMode::Clamp);
    EXPECT_EQ(b.filter, FilterMode::Nearest);
    EXPECT_EQ(b.uv, UvMapping::Spherical);
    EXPECT_FALSE(s.materials[2].uses_uvs());
}

TEST(TextureScene, BadThresholdNamesTheMaterialAndTheFile)
{
    for (double bad : {-0.1, 1.5, std::numeric_limits<double>::quiet_NaN(),
                       std::numeric_limits<double>::infinity()}) {
        nlohmann::json doc = scene_with_materials(R"({"name": "stripes", "mask_map": "m.png"})");
        doc["materials"][0]["mask_threshold"] = bad;
        std::string e = scene_error(doc);
        EXPECT_NE(e.find("scene.json: materials[0].mask_threshold (material \"stripes\")"), std::string::npos) << e;
        EXPECT_NE(e.find("expected a finite number from 0 to 1"), std::string::npos) << e;
    }
    // 1e999 in a file is out of range for the JSON parser: an input error too.
    const auto file = test::write_file(test::temp_dir() / "scene.json",
                                       R"({"objects": [{"mesh": "m.obj"}], "materials": [
                                           {"name": "s", "mask_map": "m.png", "mask_threshold": 1e999}]})");
    try {
        load_scene(file);
        ADD_FAILURE() << "no error";
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find(file.string()), std::string::npos) << e.what();
        EXPECT_NE(std::string(e.what()).find("1e999"), std::string::npos) << e.what();
    }
}

TEST(TextureScene, FieldsWithoutTheirMapAndBadValuesAreErrors)
{
    struct Case {
        const char* material;
        const char* message;
    };
    for (const Case& c : {
             Case{R"({"name": "m", "combine": "add", "base_map": "a.png"})", "combine only together with second_map"},
             Case{R"({"name": "m", "mask_threshold": 0.5})", "mask_threshold only together with mask_map"},
             Case{R"({"name": "m", "texture_mode": "replace", "mask_map": "a.png"})", "texture_mode only together with base_map"},
             Case{R"({"name": "m", "wrap": "clamp"})", "wrap only together with base_map or mask_map"},
             Case{R"({"name": "m", "second_map": "b.png"})", "a base_map too"},
             Case{R"({"name": "m", "base_map": ""})", "materials[0].base_map (material \"m\"): got \"\""},
             Case{R"({"name": "m", "base_map": 3})", "expected an image file path"},
             Case{R"({"name": "m", "base_map": "a.png", "wrap": "mirror"})", "materials[0].wrap: got \"mirror\", expected one of \"repeat\" \"clamp\""},
             Case{R"({"name": "m", "base_map": "a.png", "filter": "cubic"})", "expected one of \"linear\" \"nearest\""},
             Case{R"({"name": "m", "base_map": "a.png", "uv": "cube"})", "expected one of \"mesh\" \"spherical\" \"planar\""},
             Case{R"({"name": "m", "base_map": "a.png", "texture_mode": "decal"})", "expected one of \"modulate\" \"replace\""},
             Case{R"({"name": "m", "base_map": "a.png", "second_map": "b.png", "combine": "sub"})", "expected one of \"multiply\" \"add\""},
             Case{R"({"name": "m", "base_map": "a.png", "normal_mpa": "n.png"})", "materials[0].normal_mpa: unknown key"},
         }) {
        std::string e = scene_error(scene_with_materials(c.material));
        EXPECT_NE(e.find(c.message), std::string::npos) << c.material << "\n  -> " << e;
        EXPECT_EQ(e.rfind("scene.json: ", 0), 0u) << e;
    }
}

// ---- Loading -------------------------------------------------------------------------

template <typename T>
void write_image_file(const std::filesystem::path& file, int w, int h, int channels,
                      OIIO::TypeDesc type, const std::vector<T>& data)
{
    auto out = OIIO::ImageOutput::create(file.string());
    ASSERT_TRUE(out) << OIIO::geterror();
    OIIO::ImageSpec spec(w, h, channels, type);
    spec.attribute("oiio:UnassociatedAlpha", 1); // store the values as given
    ASSERT_TRUE(out->open(file.string(), spec)) << out->geterror();
    ASSERT_TRUE(out->write_image(type, data.data())) << out->geterror();
    ASSERT_TRUE(out->close());
}

// Every texel's four channels as the kernels read them, in texel order.
std::vector<float> texel_values(const TextureImage& t)
{
    std::vector<float> out;
    for (size_t i = 0; i < static_cast<size_t>(t.width) * t.height; ++i)
        for (int c = 0; c < 4; ++c)
            out.push_back(t.value(i, c));
    return out;
}

TEST(TextureLoading, EightBitRgbExpandsToRgbaWithRowsFlipped)
{
    const auto dir = test::temp_dir();
    // 2x2 RGB, top row first in the file: top = (255,0,0) (0,255,0), bottom = (0,0,255) (51,102,153).
    const std::vector<uint8_t> rgb = {255, 0, 0, 0, 255, 0, 0, 0, 255, 51, 102, 153};
    for (const char* ext : {".png", ".tif"}) {
        const auto file = dir / (std::string("rgb") + ext);
        write_image_file(file, 2, 2, 3, OIIO::TypeDesc::UINT8, rgb);
        TextureImage t = load_texture(file, "test");
        ASSERT_EQ(t.width, 2);
        ASSERT_EQ(t.height, 2);
        // Texture row 0 is the file's bottom row: UV (0, 0) is the bottom-left.
        const std::vector<float> v = texel_values(t);
        EXPECT_EQ(std::vector<float>(v.begin(), v.begin() + 8),
                  (std::vector<float>{0, 0, 1, 1, 51 / 255.0f, 102 / 255.0f, 153 / 255.0f, 1}))
            << ext;
        EXPECT_EQ(std::vector<float>(v.begin() + 8, v.end()), (std::vector<float>{1, 0, 0, 1, 0, 1, 0, 1})) << ext;
        // Held as the file's bytes, 4 a texel: (51, 102, 153, 255) with R lowest.
        EXPECT_TRUE(t.eight_bit);
        EXPECT_TRUE(t.rgba.empty());
        ASSERT_EQ(t.rgba8.size(), 4u);
        EXPECT_EQ(t.rgba8[1], 0xFF996633u) << ext;
    }
}

TEST(TextureLoading, GreyGreyAlphaRgbaJpegAndExr)
{
    const auto dir = test::temp_dir();
    write_image_file(dir / "grey.png", 1, 1, 1, OIIO::TypeDesc::UINT8, std::vector<uint8_t>{128});
    EXPECT_EQ(texel_values(load_texture(dir / "grey.png", "t")), (std::vector<float>{128 / 255.0f, 128 / 255.0f, 128 / 255.0f, 1}));
    write_image_file(dir / "ga.png", 1, 1, 2, OIIO::TypeDesc::UINT8, std::vector<uint8_t>{255, 0});
    EXPECT_EQ(texel_values(load_texture(dir / "ga.png", "t")), (std::vector<float>{1, 1, 1, 0}));
    write_image_file(dir / "rgba.png", 1, 1, 4, OIIO::TypeDesc::UINT8, std::vector<uint8_t>{1, 2, 3, 4});
    EXPECT_EQ(texel_values(load_texture(dir / "rgba.png", "t")),
              (std::vector<float>{1 / 255.0f, 2 / 255.0f, 3 / 255.0f, 4 / 255.0f}));
    write_image_file(dir / "hdr.exr", 1, 1, 3, OIIO::TypeDesc::FLOAT, std::vector<float>{2.5f, -0.25f, 0.125f});
    const TextureImage hdr = load_texture(dir / "hdr.exr", "t");
    EXPECT_EQ(hdr.rgba, (std::vector<float>{2.5f, -0.25f, 0.125f, 1})) << "float files stay float";
    EXPECT_TRUE(hdr.rgba8.empty());
    EXPECT_FALSE(hdr.eight_bit);
    // JPEG is lossy: a flat colour comes back within a couple of steps.
    write_image_file(dir / "flat.jpg", 8, 8, 3, OIIO::TypeDesc::UINT8, std::vector<uint8_t>(8 * 8 * 3, 200));
    TextureImage j = load_texture(dir / "flat.jpg", "t");
    ASSERT_EQ(j.width, 8);
    EXPECT_NEAR(j.value(0, 0), 200 / 255.0, 2.5 / 255);
    EXPECT_EQ(j.value(0, 3), 1.0f);
}

std::string texture_load_error(const std::filesystem::path& file)
{
    try {
        load_texture(file, "scene.json: materials[0] \"brick\".base_map");
    } catch (const InputError& e) {
        return e.what();
    }
    return "(no error)";
}

TEST(TextureLoading, BadFilesNameTheMaterialAndTheFile)
{
    const auto dir = test::temp_dir();
    test::write_file(dir / "empty.png", "");
    test::write_file(dir / "garbage.png", "this is not a png at all");
    std::filesystem::create_directories(dir / "folder.png");
    write_image_file(dir / "nan.exr", 1, 1, 1, OIIO::TypeDesc::FLOAT,
                     std::vector<float>{std::numeric_limits<float>::quiet_NaN()});
    struct Case {
        const char* file;
        const char* why;
    };
    for (const Case& c : {Case{"missing.png", "no such file"}, Case{"empty.png", "the file is empty (0 bytes)"},
                          Case{"garbage.png", "cannot read the image"}, Case{"folder.png", "not a regular file"},
                          Case{"nan.exr", "expected finite values"}}) {
        std::string e = texture_load_error(dir / c.file);
        EXPECT_NE(e.find("materials[0] \"brick\".base_map"), std::string::npos) << e;
        EXPECT_NE(e.find((dir / c.file).string()), std::string::npos) << e;
        EXPECT_NE(e.find(c.why), std::string::npos) << e;
    }
}

TEST(TextureLoading, SceneTexturesLoadEachFileOnceAndNameTheMaterial)
{
    const auto dir = test::temp_dir();
    write_image_file(dir / "a.png", 2, 1, 3, OIIO::TypeDesc::UINT8, std::vector<uint8_t>{0, 0, 0, 255, 255, 255});
    Scene scene = parse_scene(nlohmann::json::parse(R"({"objects": [{"mesh": "m.obj"}], "materials": [
        {"name": "x", "base_map": "a.png"}, {"name": "y", "base_map": "a.png", "wrap": "clamp"}]})"),
                              dir / "scene.json", dir);
    auto t = load_scene_textures(scene);
    ASSERT_TRUE(t);
    EXPECT_EQ(t->files.size(), 1u);
    EXPECT_TRUE(t->rgba8); // an 8-bit PNG: packed
    EXPECT_EQ(t->texels8, (AlignedVector<uint32_t>{0xFF000000u, 0xFFFFFFFFu}));
    EXPECT_EQ(t->materials[0].base.offset, t->materials[1].base.offset);
    EXPECT_EQ(t->materials[0].base.flags, CLS_TEX_PRESENT);
    EXPECT_EQ(t->materials[1].base.flags, CLS_TEX_PRESENT | CLS_TEX_CLAMP);

    scene.materials[1].base_map = dir / "gone.png";
    try {
        load_scene_textures(scene);
        ADD_FAILURE() << "no error";
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("materials[1] \"y\".base_map: \"" + (dir / "gone.png").string() +
                                             "\": no such file"),
                  std::string::npos)
            << e.what();
    }
    // A scene without maps has no textures at all.
    scene.materials[0] = scene.materials[1] = Material{};
    EXPECT_FALSE(load_scene_textures(scene));
    EXPECT_EQ(texture_options(nullptr), "-cl-std=CL1.2");
}

// ---- Texture coordinates -------------------------------------------------------------

TEST(TextureUvs, PlanarMapsTheBoundingBoxToTheUnitSquare)
{
    Mesh quad = test::make_quad(-2, 1, 2, 3, 2);
    Mesh m = generate_uvs(quad, UvMapping::Planar);
    ASSERT_EQ(m.uvs.size(), quad.positions.size());
    for (size_t i = 0; i < m.positions.size(); ++i) {
        EXPECT_NEAR(m.uvs[i].x, (m.positions[i].x + 2) / 4, 1e-6);
        EXPECT_NEAR(m.uvs[i].y, (m.positions[i].y - 1) / 2, 1e-6);
    }
    EXPECT_TRUE(m.has_uvs);
}

TEST(TextureUvs, SphericalFollowsTheDirectionAndCrossesTheSeam)
{
    Mesh sphere = make_uv_sphere(16, 32);
    Mesh m = generate_uvs(sphere, UvMapping::Spherical);
    const double pi = 3.14159265358979323846;
    for (size_t i = 0; i < sphere.positions.size(); ++i) {
        glm::dvec3 d = glm::normalize(glm::dvec3(m.positions[i]));
        double u = m.uvs[i].x, v = m.uvs[i].y;
        EXPECT_NEAR(v, 0.5 + std::asin(d.y) / pi, 1e-5);
        if (std::fabs(d.y) < 0.999) {
            double expected = 0.5 + std::atan2(d.x, d.z) / (2 * pi);
            double diff = std::fabs(u - expected);
            EXPECT_TRUE(diff < 1e-5 || std::fabs(diff - 1) < 1e-5) << u << " vs " << expected;
        }
    }
    // No triangle interpolates across the whole texture.
    for (size_t t = 0; t < m.triangle_count(); ++t) {
        float a = m.uvs[m.indices[3 * t]].x, b = m.uvs[m.indices[3 * t + 1]].x,
              c = m.uvs[m.indices[3 * t + 2]].x;
        EXPECT_LE(std::max({a, b, c}) - std::min({a, b, c}), 0.5f) << t;
    }
    EXPECT_GT(m.positions.size(), sphere.positions.size()); // seam vertices were split
}

TEST(TextureUvs, MeshWithoutUvsNamesObjectMeshAndMaterial)
{
    Scene scene = parse_scene(nlohmann::json::parse(R"({"objects": [{"mesh": "plain.obj", "material": "bricks"},
        {"mesh": "plain.obj", "material": "globe"}, {"mesh": "plain.obj", "material": "clay"}], "materials": [
        {"name": "bricks", "base_map": "a.png"}, {"name": "globe", "base_map": "a.png", "uv": "spherical"},
        {"name": "clay"}]})"),
                              "scene.json", "/s");
    Mesh plain = test::make_quad(0, 0, 1, 1);
    plain.has_uvs = false;
    Mesh storage;
    try {
        mesh_with_uvs(plain, scene, 0, &storage);
        ADD_FAILURE() << "no error";
    } catch (const InputError& e) {
        std::string m = e.what();
        EXPECT_NE(m.find("scene.json: objects[0]"), std::string::npos) << m;
        EXPECT_NE(m.find("/s/plain.obj"), std::string::npos) << m;
        EXPECT_NE(m.find("material \"bricks\""), std::string::npos) << m;
    }
    EXPECT_EQ(&mesh_with_uvs(plain, scene, 1, &storage), &storage); // generated
    EXPECT_TRUE(storage.has_uvs);
    EXPECT_EQ(&mesh_with_uvs(plain, scene, 2, &storage), &plain); // untextured: as is
}

TEST(TextureUvs, PlyTextureCoordinatesLoad)
{
    const auto dir = test::temp_dir();
    for (const char* names : {"u v", "s t"}) {
        std::string a = names, u = a.substr(0, a.find(' ')), v = a.substr(a.find(' ') + 1);
        auto file = test::write_file(dir / (u + ".ply"),
                                     "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n"
                                     "property float y\nproperty float z\nproperty float " + u +
                                         "\nproperty float " + v +
                                         "\nelement face 1\nproperty list uchar int vertex_indices\n"
                                         "end_header\n0 0 0 0.25 0.5\n1 0 0 0.75 0.5\n0 1 0 0.25 1\n3 0 1 2\n");
        Mesh m = load_mesh(file);
        EXPECT_TRUE(m.has_uvs) << names;
        ASSERT_EQ(m.uvs.size(), 3u);
        bool found = false;
        for (size_t i = 0; i < 3; ++i)
            found = found || (m.positions[i] == glm::vec3(1, 0, 0) && m.uvs[i] == glm::vec2(0.75f, 0.5f));
        EXPECT_TRUE(found) << names;
    }
}

} // namespace
} // namespace clshade
