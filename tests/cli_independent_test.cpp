// clshade end to end against expected values that do not come from its own code: scenes
// rendered with the executable, the images and the G-buffer read back with OpenImageIO
// directly (not clshade's readers), and every covered pixel compared with
// tests/independent_shading.h (the model written from README's formula) evaluated on the
// G-buffer's position and the ANALYTIC normal of the shape there (a sphere or an
// ellipsoid: the gradient of its implicit function; a plane: its transformed normal).
// Coverage and framing are checked against rays cast through the pixel centres in this
// file. The kernel and host-reference tests compare two builds of the same
// kernels/shading_model.h, so a mistake there (or in the host code that feeds both)
// passes them; these tests fail on it.
//
// Why the analytic normal is exact here: the meshes' vertex normals are their object-space
// positions (unit sphere) or constant (plane), and the rasterizer interpolates positions
// and normals with the same barycentrics, so at a G-buffer position P the interpolated
// normal is the normal matrix times the object-space point q = (V M)^-1 P, which is
// the ellipsoid's true normal direction at P. What remains is float rounding: colours
// agree within kTolerance (1e-4; measured about 1e-6), PNG bytes within one level.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <glm/gtc/matrix_transform.hpp>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <OpenImageIO/imageio.h>

#include "host/mesh/mesh.h"
#include "host/testing/shapes.h"
#include "tests/independent_shading.h"
#include "tests/test_support.h"

namespace clshade {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

constexpr double kTolerance = 1e-4; // float kernel against the double model, max abs per channel
constexpr double kPi = 3.14159265358979323846;

// ---- Images through OpenImageIO ----------------------------------------------------------

struct Picture {
    int width = 0, height = 0;
    std::vector<std::string> names;
    std::vector<float> values; // interleaved, rows top first (OpenImageIO's order)
    OIIO::TypeDesc format;
    int channel(const std::string& name) const
    {
        auto it = std::find(names.begin(), names.end(), name);
        return it == names.end() ? -1 : static_cast<int>(it - names.begin());
    }
    float at(int x, int y, int c) const { return values[(static_cast<size_t>(y) * width + x) * names.size() + c]; }
};

// Reads every channel as float (8-bit PNG values come back as byte / 255, as stored).
Picture read_picture(const fs::path& file)
{
    Picture p;
    // PNG stores unassociated alpha, which OpenImageIO would otherwise premultiply.
    OIIO::ImageSpec config;
    config.attribute("oiio:UnassociatedAlpha", 1);
    auto in = OIIO::ImageInput::open(file.string(), &config);
    if (!in) {
        ADD_FAILURE() << "OpenImageIO cannot open " << file << ": " << OIIO::geterror();
        return p;
    }
    const OIIO::ImageSpec& spec = in->spec();
    p.width = spec.width;
    p.height = spec.height;
    p.names = spec.channelnames;
    p.format = spec.format;
    p.values.resize(static_cast<size_t>(p.width) * p.height * spec.nchannels);
    EXPECT_TRUE(in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, p.values.data())) << in->geterror();
    in->close();
    return p;
}

// ---- Running clshade ---------------------------------------------------------------------


// The meshes the scenes name: a fine unit UV sphere (vertex normal = vertex position)
// and quads in the plane z = 0 (normal +Z, uv linear in x and y).
void write_meshes(const fs::path& work)
{
    write_obj(make_uv_sphere(64, 128), work / "sphere.obj");
    write_obj(test::make_quad(-1, -1, 1, 1, 4), work / "quad.obj");
}

struct Rendered {
    Picture gbuffer, exr, png;
    json stats;
    std::string variant;
};

// Renders `scene` to out.exr (with the G-buffer and the statistics) and to out.png.
Rendered render_scene(const fs::path& work, const json& scene, const std::string& extra = "")
{
    Rendered r;
    test::write_file(work / "scene.json", scene.dump(2));
    std::string out;
    int code = test::clshade_in(work, "render scene.json -o out.exr --gbuffer-out gb.exr --stats stats.json " + extra, &out);
    EXPECT_EQ(code, 0) << out;
    code = test::clshade_in(work, "render scene.json -o out.png " + extra, &out);
    EXPECT_EQ(code, 0) << out;
    r.gbuffer = read_picture(work / "gb.exr");
    r.exr = read_picture(work / "out.exr");
    r.png = read_picture(work / "out.png");
    std::ifstream in(work / "stats.json");
    if (in)
        r.stats = json::parse(in);
    r.variant = r.stats.value("variant", "");
    return r;
}

// ---- The scene as the test reads it (README's defaults) ----------------------------------

glm::dvec4 vec4_or(const json& j, const char* key, glm::dvec4 fallback)
{
    if (!j.contains(key))
        return fallback;
    const json& v = j[key];
    return glm::dvec4(v[0].get<double>(), v[1].get<double>(), v[2].get<double>(), v[3].get<double>());
}

glm::dvec3 vec3_of(const json& v) { return glm::dvec3(v[0].get<double>(), v[1].get<double>(), v[2].get<double>()); }

enum class Shape { Sphere, Quad };

struct Model {
    std::vector<oracle::Light> lights; // in view space
    std::vector<oracle::Material> materials;
    std::vector<glm::dmat4> to_view; // per object: view * model
    std::vector<Shape> shapes;
    std::vector<int> object_material;
    glm::dmat4 view{1};
    glm::dvec4 background{0, 0, 0, 1};
};

// model = translate * rotate(axis, degrees) * scale (README, objects[].transform).
glm::dmat4 model_matrix(const json& object)
{
    glm::dmat4 m(1);
    if (!object.contains("transform"))
        return m;
    const json& t = object["transform"];
    if (t.contains("translate"))
        m = glm::translate(m, vec3_of(t["translate"]));
    if (t.contains("rotate")) {
        const json& r = t["rotate"];
        m = glm::rotate(m, glm::radians(r[3].get<double>()), glm::normalize(vec3_of(r)));
    }
    if (t.contains("scale"))
        m = glm::scale(m, t["scale"].is_number() ? glm::dvec3(t["scale"].get<double>()) : vec3_of(t["scale"]));
    return m;
}

// The scene's lights, materials and transforms; the view matrix is gluLookAt of the
// scene's camera, or `view` for a scene without one (the framing test derives it).
Model read_model(const json& scene, const glm::dmat4* view = nullptr)
{
    Model m;
    if (view != nullptr) {
        m.view = *view;
    } else {
        const json& c = scene["camera"];
        m.view = glm::lookAt(vec3_of(c["eye"]), vec3_of(c["target"]), vec3_of(c["up"]));
    }
    if (scene.contains("image"))
        m.background = vec4_or(scene["image"], "background", m.background);
    if (!scene.contains("lights")) {
        oracle::Light l; // README: one white directional light from (1, 1, 1) in view space, ambient 0.1
        l.position = glm::dvec4(1, 1, 1, 0);
        l.ambient = glm::dvec4(0.1, 0.1, 0.1, 0);
        m.lights.push_back(l);
    }
    for (const json& j : scene.value("lights", json::array())) {
        oracle::Light l;
        l.position = vec4_or(j, "position", l.position);
        if (j.value("space", "view") == "world")
            l.position = m.view * l.position; // a direction (w = 0) takes only the rotation
        l.ambient = vec4_or(j, "ambient", l.ambient);
        l.diffuse = vec4_or(j, "diffuse", l.diffuse);
        l.specular = vec4_or(j, "specular", l.specular);
        if (j.contains("attenuation"))
            l.attenuation = vec3_of(j["attenuation"]);
        l.range = j.value("range", l.range);
        m.lights.push_back(l);
    }
    std::map<std::string, int> names;
    for (const json& j : scene.value("materials", json::array())) {
        oracle::Material mat;
        mat.ke = vec4_or(j, "Ke", mat.ke);
        mat.ka = vec4_or(j, "Ka", mat.ka);
        mat.kd = vec4_or(j, "Kd", mat.kd);
        mat.ks = vec4_or(j, "Ks", mat.ks);
        mat.shininess = j.value("shininess", mat.shininess);
        names[j.value("name", "default")] = static_cast<int>(m.materials.size());
        m.materials.push_back(mat);
    }
    if (m.materials.empty())
        m.materials.emplace_back(); // README: one default material
    for (const json& o : scene["objects"]) {
        m.to_view.push_back(m.view * model_matrix(o));
        m.shapes.push_back(o["mesh"].get<std::string>() == "sphere.obj" ? Shape::Sphere : Shape::Quad);
        m.object_material.push_back(o.contains("material") ? names.at(o["material"].get<std::string>()) : 0);
    }
    return m;
}

// The analytic surface under a view-space point: the object whose implicit surface it
// lies closest to, its object-space point q and the view-space normal (not unit).
struct Surface {
    int object = -1;
    glm::dvec3 q{0};
    glm::dvec3 normal{0};
    double residual = HUGE_VAL; // distance from the analytic surface, object units
};

Surface surface_at(const Model& m, const glm::dvec3& p, int material = -1)
{
    Surface best;
    for (size_t k = 0; k < m.to_view.size(); ++k) {
        if (material >= 0 && m.object_material[k] != material)
            continue;
        const glm::dvec3 q = glm::dvec3(glm::inverse(m.to_view[k]) * glm::dvec4(p, 1));
        const bool sphere = m.shapes[k] == Shape::Sphere;
        const double residual = sphere ? std::fabs(glm::length(q) - 1) : std::fabs(q.z);
        if (residual < best.residual) {
            // The normal matrix: the inverse transpose of the linear part.
            const glm::dmat3 normal_matrix = glm::transpose(glm::inverse(glm::dmat3(m.to_view[k])));
            best = {static_cast<int>(k), q, normal_matrix * (sphere ? q : glm::dvec3(0, 0, 1)), residual};
        }
    }
    return best;
}

// ---- Comparing an image with the model ---------------------------------------------------

struct Agreement {
    size_t covered = 0, uncovered = 0;
    size_t excluded = 0;      // pixels within rounding of a range boundary
    size_t off_2_255 = 0;     // covered pixels with a channel off by more than 2/255 (EXR)
    double max_abs = 0;       // EXR, covered pixels
    int worst_x = -1, worst_y = -1;
    int png_max_levels = 0;   // PNG bytes against round(clamp(model) * 255)
    size_t png_exact = 0, png_values = 0;
    size_t background_wrong = 0;
    double max_residual = 0;  // G-buffer positions off the analytic surfaces
};

// The model's colour at every covered pixel of `r` (from the G-buffer's position and the
// analytic normal) against the EXR and PNG outputs. `colour` replaces the model's
// evaluation where a test needs another one (texture modulation).
using ColourFn = std::function<glm::dvec4(const Model&, const glm::dvec3& p, const Surface&, int material)>;

glm::dvec4 model_colour(const Model& m, const glm::dvec3& p, const Surface& s, int material)
{
    return oracle::shade(m.lights, m.materials[material], p, s.normal);
}

Agreement compare(const Model& m, const Rendered& r, const ColourFn& colour = model_colour)
{
    Agreement a;
    const Picture& g = r.gbuffer;
    const int P = g.channel("P.X"), A = g.channel("A"), M = g.channel("material");
    EXPECT_GE(P, 0);
    EXPECT_GE(A, 0);
    EXPECT_GE(M, 0);
    EXPECT_EQ(r.exr.width, g.width);
    EXPECT_EQ(r.png.width, g.width);
    if (P < 0 || A < 0 || M < 0 || r.exr.width != g.width || r.png.width != g.width || r.exr.height != g.height ||
        r.png.height != g.height)
        return a;
    for (int y = 0; y < g.height; ++y)
        for (int x = 0; x < g.width; ++x) {
            glm::dvec4 expected = m.background;
            const bool covered = g.at(x, y, A) >= 0.5f;
            if (covered) {
                const glm::dvec3 p(g.at(x, y, P), g.at(x, y, P + 1), g.at(x, y, P + 2));
                const int material = static_cast<int>(g.at(x, y, M));
                const Surface s = surface_at(m, p, material);
                a.max_residual = std::max(a.max_residual, s.residual);
                bool near_boundary = false;
                for (const oracle::Light& l : m.lights)
                    near_boundary = near_boundary || (l.position.w != 0 && std::isfinite(l.range) &&
                                                      std::fabs(glm::length(glm::dvec3(l.position) - p) - l.range) <
                                                          1e-5 * l.range);
                if (near_boundary) {
                    ++a.excluded;
                    continue;
                }
                expected = colour(m, p, s, material);
                ++a.covered;
            } else {
                ++a.uncovered;
            }
            double worst = 0;
            for (int c = 0; c < 4; ++c) {
                const double got = r.exr.at(x, y, c);
                worst = std::max(worst, std::fabs(got - expected[c]));
                const int byte = static_cast<int>(std::lround(r.png.at(x, y, c) * 255));
                const int levels = std::abs(byte - oracle::to_byte(expected[c]));
                a.png_max_levels = std::max(a.png_max_levels, levels);
                a.png_exact += levels == 0;
                ++a.png_values;
            }
            if (!covered) {
                a.background_wrong += worst > 1e-7; // the float of the background
                continue;
            }
            a.off_2_255 += worst > 2.0 / 255;
            if (worst > a.max_abs) {
                a.max_abs = worst;
                a.worst_x = x;
                a.worst_y = y;
            }
        }
    return a;
}

std::string describe(const Agreement& a, const Rendered& r)
{
    std::ostringstream s;
    s << a.covered << " covered pixels: max abs " << a.max_abs << " at (" << a.worst_x << ", " << a.worst_y << "), "
      << a.off_2_255 << " (" << 100.0 * a.off_2_255 / std::max<size_t>(a.covered, 1) << " %) off by > 2/255; PNG "
      << a.png_exact << " of " << a.png_values << " bytes exact, worst " << a.png_max_levels << " levels; variant "
      << r.variant;
    return s.str();
}

// The assertions every scene shares: enough covered pixels, each within kTolerance of the
// model (EXR) and one level of its rounded value (PNG; 99.9 % of the bytes exact),
// uncovered pixels the background, the G-buffer on the analytic surfaces.
void expect_model_agreement(const Agreement& a, const Rendered& r, size_t min_covered = 1000)
{
    std::printf("  %s\n", describe(a, r).c_str());
    EXPECT_GE(a.covered, min_covered) << describe(a, r);
    EXPECT_LE(a.max_abs, kTolerance) << describe(a, r);
    EXPECT_EQ(a.off_2_255, 0u) << describe(a, r);
    EXPECT_LE(a.png_max_levels, 1) << describe(a, r);
    EXPECT_GE(static_cast<double>(a.png_exact), 0.999 * a.png_values) << describe(a, r);
    EXPECT_EQ(a.background_wrong, 0u) << describe(a, r);
    EXPECT_LE(a.max_residual, 2e-3) << "G-buffer positions off the analytic surfaces";
    EXPECT_LE(a.excluded, a.covered / 100) << "pixels within rounding of a range";
}

json camera(glm::dvec3 eye, glm::dvec3 target = glm::dvec3(0), double fovy = 45, double near = 0.1,
            double far = 100)
{
    return {{"eye", {eye.x, eye.y, eye.z}},
            {"target", {target.x, target.y, target.z}},
            {"up", {0, 1, 0}},
            {"fovy_deg", fovy},
            {"near", near},
            {"far", far}};
}

// The base scene of the variant cases: the unit sphere seen from off-axis, one material
// and one view-space point light in front of it, every term non-zero.
json independent_scene()
{
    return {{"image", {{"width", 96}, {"height", 72}, {"background", {0.12, 0.2, 0.32, 1}}}},
            {"camera", camera({0.4, 0.3, 3.2})},
            {"lights",
             {{{"position", {1.5, 1.2, -1.0, 1}},
               {"ambient", {0.1, 0.1, 0.1, 1}},
               {"diffuse", {0.9, 0.8, 0.7, 1}},
               {"specular", {0.6, 0.6, 0.6, 1}},
               {"attenuation", {1, 0.05, 0.02}}}}},
            {"materials",
             {{{"name", "clay"},
               {"Ke", {0.02, 0.01, 0, 1}},
               {"Ka", {0.2, 0.2, 0.2, 0}},
               {"Kd", {0.7, 0.5, 0.3, 0}},
               {"Ks", {0.4, 0.4, 0.4, 0}},
               {"shininess", 24}}}},
            {"objects", {{{"mesh", "sphere.obj"}, {"material", "clay"}}}}};
}

fs::path independent_work_folder()
{
    const fs::path work = test::temp_dir() / "work";
    fs::create_directories(work);
    write_meshes(work);
    return work;
}

// ---- The tests ---------------------------------------------------------------------------

// An ellipsoid (the unit sphere scaled [1, 1.6, 0.5], rotated and moved): the shading
// normal must be the inverse transpose of the model-view matrix times the object normal.
// Taking the matrix itself (no inverse transpose) moves 13.7 % of the pixels by > 2/255.
TEST(IndependentModel, NonUniformScaleWithRotationShadesWithTheInverseTransposeNormal)
{
    const fs::path work = independent_work_folder();
    json scene = independent_scene();
    scene["image"]["width"] = 128;
    scene["image"]["height"] = 96;
    scene["objects"][0]["transform"] = {{"translate", {0.1, -0.1, 0}}, {"rotate", {1, 1, 0.3, 40}},
                                        {"scale", {1, 1.6, 0.5}}};
    scene["camera"] = camera({0.4, 0.3, 4.5});
    const Rendered r = render_scene(work, scene);
    const Model m = read_model(scene);
    expect_model_agreement(compare(m, r), r, 2500);

    // The G-buffer's normal itself points along the analytic one.
    const Picture& g = r.gbuffer;
    const int P = g.channel("P.X"), N = g.channel("N.X"), A = g.channel("A");
    ASSERT_GE(N, 0);
    double worst_angle = 0;
    for (int y = 0; y < g.height; ++y)
        for (int x = 0; x < g.width; ++x) {
            if (g.at(x, y, A) < 0.5f)
                continue;
            const glm::dvec3 p(g.at(x, y, P), g.at(x, y, P + 1), g.at(x, y, P + 2));
            const glm::dvec3 n(g.at(x, y, N), g.at(x, y, N + 1), g.at(x, y, N + 2));
            const glm::dvec3 expected = glm::normalize(surface_at(m, p).normal);
            worst_angle = std::max(worst_angle, std::acos(std::min(1.0, glm::dot(glm::normalize(n), expected))));
        }
    EXPECT_LE(worst_angle, 1e-3) << "radians between the G-buffer normal and the ellipsoid's";
}

// Every shortcut the host may build the kernel with (host/model/kernel_variant.cpp choose_variant,
// kernels/shade_pixels.cl), each on a scene where the term it skips is present but small
// or next to the case the shortcut is for. Each scene goes through both the float (EXR)
// and the RGBA8 (PNG) kernels, which take different shortcuts (CLS_SCALE_255,
// CLS_NONNEGATIVE only for RGBA8).
struct VariantCase {
    const char* name;
    std::function<void(json&)> edit;
};

class IndependentVariants : public ::testing::TestWithParam<VariantCase> {};

TEST_P(IndependentVariants, ImageMatchesTheModel)
{
    const fs::path work = independent_work_folder();
    json scene = independent_scene();
    GetParam().edit(scene);
    const Rendered r = render_scene(work, scene);
    expect_model_agreement(compare(read_model(scene), r), r);
}

const VariantCase kVariantCases[] = {
    // CLS_NO_ATTENUATION is for (1, 0, 0) only: kc alone still divides.
    {"ConstantAttenuationAlone", [](json& s) { s["lights"][0]["attenuation"] = {2, 0, 0}; }},
    {"LinearAttenuationAlone", [](json& s) { s["lights"][0]["attenuation"] = {1, 0.4, 0}; }},
    {"QuadraticAttenuationAlone", [](json& s) { s["lights"][0]["attenuation"] = {1, 0, 0.3}; }},
    // CLS_NO_EMISSIVE is for Ke = 0 in all four channels.
    {"EmissiveAlphaOnly",
     [](json& s) {
         s["materials"][0]["Ke"] = {0, 0, 0, 0.5};
         s["image"]["background"] = {0.12, 0.2, 0.32, 0};
     }},
    {"NoEmissive", [](json& s) { s["materials"][0]["Ke"] = {0, 0, 0, 0}; }},
    // CLS_NO_RANGE: one light of two has a range that ends on the sphere.
    {"OneLightOfTwoWithARange",
     [](json& s) {
         s["lights"].push_back({{"position", {-1.0, 0.5, 0.5, 1}},
                                {"ambient", {0.05, 0.0, 0.1, 1}},
                                {"diffuse", {0.3, 0.6, 0.9, 1}},
                                {"range", 3.6}});
     }},
    // CLS_NO_LIGHT_ALPHA is for Kd.a Ld.a = Ks.a Ls.a = 0: alpha takes the lit terms.
    {"DiffuseAlphaWithLightAlpha",
     [](json& s) {
         s["materials"][0]["Kd"] = {0.7, 0.5, 0.3, 0.5};
         s["materials"][0]["Ke"] = {0.02, 0.01, 0, 0.1};
         s["lights"][0]["diffuse"] = {0.9, 0.8, 0.7, 0.6};
     }},
    {"SpecularAlphaWithLightAlpha",
     [](json& s) {
         s["materials"][0]["Ks"] = {0.4, 0.4, 0.4, 0.7};
         s["materials"][0]["Ke"] = {0.02, 0.01, 0, 0.0};
     }},
    // CLS_NONNEGATIVE: a negative coefficient and a negative light colour (the RGBA8
    // packing must clamp at 0).
    {"NegativeDiffuseCoefficient", [](json& s) { s["materials"][0]["Kd"] = {0.7, -0.4, 0.3, 0}; }},
    {"NegativeLightColour", [](json& s) { s["lights"][0]["specular"] = {0.6, -0.5, 0.6, 1}; }},
    // CLS_SINGLE_MATERIAL: two materials, the chunks on the spheres' overlap mixed.
    {"TwoMaterials",
     [](json& s) {
         s["materials"].push_back({{"name", "blue"},
                                   {"Ke", {0, 0, 0.05, 1}},
                                   {"Kd", {0.1, 0.3, 0.9, 0}},
                                   {"Ks", {0.9, 0.9, 0.9, 0}},
                                   {"shininess", 80}});
         s["objects"].push_back(
             {{"mesh", "sphere.obj"}, {"material", "blue"}, {"transform", {{"translate", {0.9, 0.3, 0.6}}, {"scale", 0.45}}}});
     }},
    // CLS_NONZERO_SHININESS: shininess 0 is a power of exactly 1 everywhere, also where
    // R.V <= 0 (the far side of the highlight).
    {"ShininessZero", [](json& s) { s["materials"][0]["shininess"] = 0; }},
    {"ShininessZeroNextToNonZero",
     [](json& s) {
         s["materials"][0]["shininess"] = 0;
         s["materials"][0]["Ks"] = {0.1, 0.1, 0.1, 0};
         s["materials"].push_back({{"name", "shiny"}, {"shininess", 200}});
         s["objects"].push_back(
             {{"mesh", "sphere.obj"}, {"material", "shiny"}, {"transform", {{"translate", {-0.8, -0.4, 0.5}}, {"scale", 0.4}}}});
     }},
    // CLS_NO_SPECULAR: Ks on, the first light's Ls 0 and a second light's not.
    {"SpecularFromTheSecondLightOnly",
     [](json& s) {
         s["lights"][0]["specular"] = {0, 0, 0, 0};
         s["lights"].push_back({{"position", {-0.5, 1, 1, 0}}, {"diffuse", {0.2, 0.2, 0.2, 1}}, {"specular", {0.8, 0.7, 0.2, 1}}});
     }},
    {"DiffuseOnly", [](json& s) { s["materials"][0]["Ks"] = {0, 0, 0, 0}; }},
    // CLS_EYE_ORIGIN: world-space shading puts the eye at the camera (README: the two
    // spaces agree to float rounding).
    {"WorldSpaceShading", [](json& s) { s["shading"] = {{"space", "world"}}; }},
    // README's defaults: no lights (the view-space headlight from (1, 1, 1), ambient 0.1)
    // and the default material.
    {"DefaultLightsAndMaterial",
     [](json& s) {
         s.erase("lights");
         s.erase("materials");
         s["objects"][0].erase("material");
     }},
    // Fast precision: within the same tolerance of the model.
    {"FastPrecision", [](json& s) { s["shading"] = {{"precision", "fast"}}; }},
    // Colours above 1 (PNG clamps at 255).
    {"BrightLight", [](json& s) { s["lights"][0]["diffuse"] = {3, 2.5, 2, 1}; }},
};

INSTANTIATE_TEST_SUITE_P(EveryKernelShortcut, IndependentVariants, ::testing::ValuesIn(kVariantCases),
                         [](const ::testing::TestParamInfo<VariantCase>& param) { return std::string(param.param.name); });

// World-space lights are transformed by the view matrix: a point as a point, a direction
// as a direction (rotation only). The camera is moved far from the origin so that
// transforming the direction as a point (with the view's translation) shows.
TEST(IndependentModel, WorldSpacePointAndDirectionalLightsFollowTheViewMatrix)
{
    const fs::path work = independent_work_folder();
    for (const char* which : {"point", "directional", "both"}) {
        SCOPED_TRACE(which);
        json scene = independent_scene();
        scene["camera"] = camera({2.5, 1.8, 2.4}, {0.1, -0.1, 0});
        json point = {{"position", {1.8, 2.0, 1.2, 1}}, {"space", "world"}, {"attenuation", {1, 0.1, 0.05}},
                      {"ambient", {0.1, 0.1, 0.1, 1}}};
        json directional = {{"position", {-1, 0.6, 0.4, 0}}, {"space", "world"}, {"diffuse", {0.8, 0.7, 0.5, 1}}};
        const std::string w = which;
        scene["lights"] = w == "point" ? json::array({point}) : w == "directional" ? json::array({directional})
                                                                                   : json::array({point, directional});
        const Rendered r = render_scene(work, scene);
        expect_model_agreement(compare(read_model(scene), r), r);
    }
}

// A point light's range zeroes its attenuated terms beyond it; its ambient term stays. On
// a plane facing the camera the lit pixels are a disc; outside it the colour is exactly
// Ke + Ka * La.
TEST(IndependentModel, RangeZeroesTheAttenuatedTermsAndKeepsTheAmbient)
{
    const fs::path work = independent_work_folder();
    json scene = independent_scene();
    scene["camera"] = camera({0, 0, 3});
    scene["objects"] = {{{"mesh", "quad.obj"}, {"material", "clay"}, {"transform", {{"scale", {1.5, 1, 1}}}}}};
    scene["materials"][0]["Ka"] = {0.5, 0.4, 0.3, 0.5};
    scene["lights"] = {{{"position", {0.2, 0.1, 0.5, 1}}, {"space", "world"}, {"ambient", {0.3, 0.2, 0.1, 0.4}},
                        {"range", 0.9}}};
    const Rendered r = render_scene(work, scene);
    const Model m = read_model(scene);
    expect_model_agreement(compare(m, r), r);

    // Beyond the range: Ke + Ka * La, by hand.
    const glm::dvec4 ambient_only = glm::dvec4(0.02, 0.01, 0, 1) + glm::dvec4(0.5, 0.4, 0.3, 0.5) * glm::dvec4(0.3, 0.2, 0.1, 0.4);
    const Picture& g = r.gbuffer;
    const int P = g.channel("P.X"), A = g.channel("A");
    size_t inside = 0, outside = 0;
    double worst_outside = 0;
    const glm::dvec3 light = glm::dvec3(m.lights[0].position);
    for (int y = 0; y < g.height; ++y)
        for (int x = 0; x < g.width; ++x) {
            if (g.at(x, y, A) < 0.5f)
                continue;
            const glm::dvec3 p(g.at(x, y, P), g.at(x, y, P + 1), g.at(x, y, P + 2));
            const double d = glm::length(light - p);
            if (d > 0.9 * (1 + 1e-5)) {
                ++outside;
                for (int c = 0; c < 4; ++c)
                    worst_outside = std::max(worst_outside, std::fabs(r.exr.at(x, y, c) - ambient_only[c]));
            } else if (d < 0.9 * (1 - 1e-5)) {
                ++inside;
                EXPECT_GT(r.exr.at(x, y, 0), ambient_only[0] + 1e-3) << "lit inside the range at " << x << ", " << y;
            }
        }
    EXPECT_GT(inside, 500u);
    EXPECT_GT(outside, 500u);
    EXPECT_LE(worst_outside, 1e-6) << "beyond the range the colour is Ke + Ka * La";
}

// light_cutoff (README): "a light is skipped where its attenuated contribution cannot
// exceed this value". So at each pixel the image differs from the exact one (cutoff 0)
// by at most the sum of the contributions of the lights whose bound there,
// att(d) * max over channels of (|Kd Ld| + |Ks Ls|), is at most the cutoff (each of those
// at most the cutoff), and never by the contribution of a light whose bound exceeds it.
TEST(IndependentModel, LightCutoffErrorIsWithinTheCutoffPerSkippedLight)
{
    const fs::path work = independent_work_folder();
    json scene = independent_scene();
    scene["image"]["width"] = 128;
    scene["image"]["height"] = 96;
    scene["camera"] = camera({0, 0, 3});
    scene["objects"] = {{{"mesh", "quad.obj"}, {"material", "clay"}, {"transform", {{"scale", {2, 1.5, 1}}}}}};
    scene["materials"][0]["Kd"] = {0.8, 0.6, 0.4, 0};
    scene["materials"][0]["Ks"] = {0.3, 0.3, 0.3, 0};
    json lights = json::array();
    for (int k = 0; k < 16; ++k)
        lights.push_back({{"position", {-1.8 + 0.24 * k, 0.9 * std::sin(1.7 * k), 0.5, 1}},
                          {"space", "world"},
                          {"diffuse", {0.4, 0.4, 0.4, 1}},
                          {"specular", {0.2, 0.2, 0.2, 1}},
                          {"attenuation", {1, 1, 4}}});
    scene["lights"] = lights;
    const Model m = read_model(scene);
    const oracle::Material& mat = m.materials[0];
    double peak = 0;
    for (int c = 0; c < 4; ++c)
        peak = std::max(peak, std::fabs(mat.kd[c] * 0.4) + std::fabs(mat.ks[c] * 0.2));

    double largest_error = 0;
    for (double cutoff : {1e-3, 1e-2, 5e-2}) {
        SCOPED_TRACE(testing::Message() << "cutoff " << cutoff);
        scene["light_cutoff"] = cutoff;
        const Rendered r = render_scene(work, scene);
        const Picture& g = r.gbuffer;
        const int P = g.channel("P.X"), A = g.channel("A");
        size_t pixels = 0, beyond_bound = 0;
        double worst_ratio = 0, worst = 0;
        for (int y = 0; y < g.height; ++y)
            for (int x = 0; x < g.width; ++x) {
                if (g.at(x, y, A) < 0.5f)
                    continue;
                ++pixels;
                const glm::dvec3 p(g.at(x, y, P), g.at(x, y, P + 1), g.at(x, y, P + 2));
                const glm::dvec3 n = surface_at(m, p).normal;
                glm::dvec4 exact = mat.ke, may_skip(0);
                int skippable = 0;
                for (const oracle::Light& l : m.lights) {
                    const glm::dvec4 term = oracle::attenuated_term(l, mat, p, glm::normalize(n), glm::dvec3(0));
                    exact += mat.ka * l.ambient + term;
                    const double d = glm::length(glm::dvec3(l.position) - p);
                    const double bound = peak / (l.attenuation.x + l.attenuation.y * d + l.attenuation.z * d * d);
                    if (bound <= cutoff * (1 + 1e-5)) {
                        ++skippable;
                        may_skip += term;
                        for (int c = 0; c < 4; ++c)
                            EXPECT_LE(term[c], cutoff * (1 + 1e-5)) << "the bound is a bound";
                    }
                }
                for (int c = 0; c < 4; ++c) {
                    // Every term is >= 0 here: skipping only darkens, by at most may_skip.
                    const double error = exact[c] - r.exr.at(x, y, c);
                    worst = std::max(worst, std::fabs(error));
                    if (error < -1e-5 || error > may_skip[c] + 1e-5)
                        ++beyond_bound;
                    if (skippable > 0)
                        worst_ratio = std::max(worst_ratio, error / (skippable * cutoff));
                    else if (std::fabs(error) > 1e-5)
                        ++beyond_bound;
                }
            }
        std::printf("  cutoff %g: max abs error %.3g, worst error / (skippable lights x cutoff) %.3f over %zu pixels, "
                    "variant %s\n",
                    cutoff, worst, worst_ratio, pixels, r.variant.c_str());
        EXPECT_GT(pixels, 5000u);
        EXPECT_EQ(beyond_bound, 0u) << "pixel channels outside [exact - skippable lights' terms, exact]";
        EXPECT_LE(worst_ratio, 1.0 + 1e-3);
        largest_error = std::max(largest_error, worst);
    }
    EXPECT_GT(largest_error, 1e-3) << "the cutoffs skip light that matters here";
}

// Casts the ray of pixel (x, y) of a width x height image (centres at x + 0.5, rows top
// first) through a gluPerspective frustum: its direction in view space.
glm::dvec3 pixel_ray(int x, int y, int width, int height, double fovy_deg)
{
    const double t = std::tan(glm::radians(fovy_deg) / 2);
    const double aspect = static_cast<double>(width) / height;
    const double nx = 2 * (x + 0.5) / width - 1, ny = 1 - 2 * (y + 0.5) / height;
    return glm::dvec3(nx * t * aspect, ny * t, -1);
}

// Where the ray from the origin along dir first meets the sphere (centre c, radius r):
// the ray parameter, or -1.
double ray_sphere(const glm::dvec3& dir, const glm::dvec3& c, double r)
{
    const double a = glm::dot(dir, dir), b = glm::dot(dir, c), k = glm::dot(c, c) - r * r;
    const double disc = b * b - a * k;
    return disc < 0 ? -1 : (b - std::sqrt(disc)) / a;
}

// README: without a camera the view looks down -Z at the centre of the objects' bounding
// box, from far enough that the sphere (about that centre) holding every vertex fits
// with a 10 % margin: distance = 1.1 * radius / sin(half the smaller field of view), the
// vertical one 45 degrees (the camera default). Two spheres, so that the box's centre is
// not either sphere's; a wide image (the vertical field limits) and a tall one (the
// horizontal field limits). Coverage is compared with rays cast from the derived eye,
// and every G-buffer position, moved back to world space by that eye, lies on a sphere.
TEST(IndependentModel, DefaultCameraFramesTheBoundingSphereWithATenPercentMargin)
{
    const fs::path work = independent_work_folder();
    // Sphere 1: centre (0, 0, 0) radius 1; sphere 2: centre (2, 0, 0) radius 0.25. Box x in
    // [-1, 2.25], y and z in [-1, 1]: centre (0.625, 0, 0); the farthest vertices (-1, 0, 0)
    // and (2.25, 0, 0) at 1.625.
    const glm::dvec3 centre(0.625, 0, 0);
    const double radius = 1.625;
    for (auto [width, height] : {std::pair{160, 100}, std::pair{90, 150}}) {
        SCOPED_TRACE(testing::Message() << width << "x" << height);
        json scene = independent_scene();
        scene.erase("camera");
        scene["image"]["width"] = width;
        scene["image"]["height"] = height;
        scene["objects"].push_back(
            {{"mesh", "sphere.obj"}, {"material", "clay"}, {"transform", {{"translate", {2, 0, 0}}, {"scale", 0.25}}}});
        const Rendered r = render_scene(work, scene);
        const double aspect = static_cast<double>(width) / height;
        const double half_fovy = glm::radians(45.0) / 2, half_fovx = std::atan(std::tan(half_fovy) * aspect);
        const double distance = 1.1 * radius / std::sin(std::min(half_fovy, half_fovx));
        const glm::dvec3 eye = centre + glm::dvec3(0, 0, distance);
        const Picture& g = r.gbuffer;
        const int P = g.channel("P.X"), A = g.channel("A");
        ASSERT_EQ(g.width, width);
        size_t covered = 0, expected_covered = 0, mismatched = 0;
        double worst_residual = 0;
        int top = height, bottom = -1, left = width, right = -1;
        for (int y = 0; y < height; ++y)
            for (int x = 0; x < width; ++x) {
                const glm::dvec3 dir = pixel_ray(x, y, width, height, 45);
                const bool hit = ray_sphere(dir, glm::dvec3(0) - eye, 1) > 0 ||
                                 ray_sphere(dir, glm::dvec3(2, 0, 0) - eye, 0.25) > 0;
                const bool is = g.at(x, y, A) >= 0.5f;
                covered += is, expected_covered += hit, mismatched += hit != is;
                if (!is)
                    continue;
                top = std::min(top, y), bottom = std::max(bottom, y), left = std::min(left, x), right = std::max(right, x);
                // View space is world space moved by -eye (looking down -Z, up +Y).
                const glm::dvec3 w = glm::dvec3(g.at(x, y, P), g.at(x, y, P + 1), g.at(x, y, P + 2)) + eye;
                worst_residual = std::max(worst_residual, std::min(std::fabs(glm::length(w) - 1),
                                                                   std::fabs(glm::length(w - glm::dvec3(2, 0, 0)) - 0.25)));
            }
        // The big sphere's silhouette, a circle of angular radius asin(1 / |eye|) about the
        // direction of its centre; perimeter of the two in pixels for the mismatch budget.
        const double pixels_per_tan = height / 2.0 / std::tan(half_fovy);
        const double perimeter = 2 * kPi * pixels_per_tan * (std::tan(std::asin(1 / glm::length(eye))) +
                                                             std::tan(std::asin(0.25 / glm::length(eye - glm::dvec3(2, 0, 0)))));
        std::printf("  %dx%d: eye (%.4f, 0, %.4f), %zu covered, %zu by the rays, %zu mismatched (perimeter %.0f px), "
                    "rows %d..%d, columns %d..%d, positions within %.2g of the spheres\n",
                    width, height, eye.x, eye.z, covered, expected_covered, mismatched, perimeter, top, bottom, left,
                    right, worst_residual);
        EXPECT_GT(expected_covered, 1000u);
        EXPECT_LE(static_cast<double>(mismatched), 0.05 * perimeter) << covered << " vs " << expected_covered;
        EXPECT_LE(worst_residual, 1e-3) << "G-buffer positions off the spheres seen from the derived eye";
        // The framed sphere stays inside the image with its margin: no covered pixel on
        // the border.
        EXPECT_GT(top, 0);
        EXPECT_LT(bottom, height - 1);
        EXPECT_GT(left, 0);
        EXPECT_LT(right, width - 1);
    }
}

// Equal depths: two overlapping quads in one plane facing the camera (every vertex at the
// same depth, so the depths are equal exactly); OpenGL's GL_LESS keeps the first drawn
// (the first object). Each quad's coverage is its rectangle's pixel centres, by rays.
TEST(IndependentModel, EqualDepthsKeepTheFirstDrawnTriangle)
{
    const fs::path work = independent_work_folder();
    for (bool red_first : {true, false}) {
        SCOPED_TRACE(red_first ? "red first" : "blue first");
        json scene = independent_scene();
        const int width = 120, height = 90;
        scene["image"]["width"] = width;
        scene["image"]["height"] = height;
        scene["camera"] = camera({0, 0, 3});
        scene["materials"] = {{{"name", "red"}, {"Kd", {0.9, 0.1, 0.1, 0}}}, {{"name", "blue"}, {"Kd", {0.1, 0.1, 0.9, 0}}}};
        // Quads [-1, 1]^2 scaled and moved: red [-0.93, 0.37] x [-0.61, 0.53], blue
        // [-0.37, 0.91] x [-0.43, 0.77] (edges away from pixel centres).
        const json red = {{"mesh", "quad.obj"}, {"material", "red"},
                          {"transform", {{"translate", {-0.28, -0.04, 0}}, {"scale", {0.65, 0.57, 1}}}}};
        const json blue = {{"mesh", "quad.obj"}, {"material", "blue"},
                           {"transform", {{"translate", {0.27, 0.17, 0}}, {"scale", {0.64, 0.6, 1}}}}};
        scene["objects"] = red_first ? json::array({red, blue}) : json::array({blue, red});
        const Rendered r = render_scene(work, scene);
        expect_model_agreement(compare(read_model(scene), r), r);
        const Picture& g = r.gbuffer;
        const int A = g.channel("A"), M = g.channel("material");
        const auto inside = [](const glm::dvec2& p, double x0, double x1, double y0, double y1) {
            return p.x > x0 && p.x < x1 && p.y > y0 && p.y < y1;
        };
        size_t overlap = 0, wrong = 0;
        for (int y = 0; y < height; ++y)
            for (int x = 0; x < width; ++x) {
                const glm::dvec3 dir = pixel_ray(x, y, width, height, 45);
                const glm::dvec2 hit = glm::dvec2(dir) * 3.0; // the plane z = 0 from the eye at z = 3
                const bool in_red = inside(hit, -0.93, 0.37, -0.61, 0.53);
                const bool in_blue = inside(hit, -0.37, 0.91, -0.43, 0.77);
                const int red_index = 0, blue_index = 1;
                const int expected = in_red && in_blue ? (red_first ? red_index : blue_index)
                                     : in_red          ? red_index
                                     : in_blue         ? blue_index
                                                       : -1;
                const int got = g.at(x, y, A) >= 0.5f ? static_cast<int>(g.at(x, y, M)) : -1;
                overlap += in_red && in_blue;
                wrong += got != expected;
            }
        EXPECT_GT(overlap, 800u);
        EXPECT_EQ(wrong, 0u) << "pixels whose material is not the first drawn quad's (or coverage differs)";
    }
}

// Clipping: a ground plane of two triangles 10 km wide that starts behind the eye
// (crossing the near plane) and reaches 500 m ahead, seen from a tilted camera. Coverage
// is exactly the pixel centres whose ray meets the ground within the quad and the depth
// range, by rays; positions lie on the plane.
TEST(IndependentModel, GuardBandClipsTrianglesCrossingTheNearPlaneAndFarOutsideTheView)
{
    const fs::path work = independent_work_folder();
    const int width = 160, height = 120;
    json scene = independent_scene();
    scene["image"]["width"] = width;
    scene["image"]["height"] = height;
    scene["camera"] = camera({0, 0, 0}, {0.3, -0.25, -1}, 45, 0.1, 1000);
    scene["camera"]["up"] = {0.15, 1, 0};
    // The quad [-1, 1]^2 scaled to [-5000, 5000] x [-275, 275], laid on y = -1 (rotated
    // -90 degrees about X: (x, y, 0) -> (x, 0, -y)) and moved so that z spans [-500, 50].
    scene["objects"] = {{{"mesh", "quad.obj"},
                         {"material", "clay"},
                         {"transform", {{"translate", {0, -1, -225}}, {"rotate", {1, 0, 0, -90}}, {"scale", {5000, 275, 1}}}}}};
    scene["lights"] = {{{"position", {0, 1, 1, 0}}}};
    const Rendered r = render_scene(work, scene);
    const Model m = read_model(scene);
    expect_model_agreement(compare(m, r), r);
    const glm::dmat4 inverse_view = glm::inverse(m.view);
    const glm::dvec3 eye(0);
    const Picture& g = r.gbuffer;
    const int P = g.channel("P.X"), A = g.channel("A");
    size_t covered = 0, expected_covered = 0, mismatched = 0;
    double worst_plane = 0;
    for (int y = 0; y < height; ++y)
        for (int x = 0; x < width; ++x) {
            const glm::dvec3 dir_view = pixel_ray(x, y, width, height, 45);
            const glm::dvec3 dir = glm::dvec3(inverse_view * glm::dvec4(dir_view, 0));
            bool hit = false;
            if (dir.y < 0) {
                const double t = -1 / dir.y; // the eye at y = 0, the ground at y = -1
                const glm::dvec3 w = eye + t * dir;
                const double depth = t; // -z in view space: dir_view.z = -1
                hit = std::fabs(w.x) <= 5000 && w.z >= -500 && w.z <= 50 && depth >= 0.1 && depth <= 1000;
            }
            const bool is = g.at(x, y, A) >= 0.5f;
            covered += is, expected_covered += hit, mismatched += hit != is;
            if (is) {
                const glm::dvec3 w = glm::dvec3(inverse_view * glm::dvec4(g.at(x, y, P), g.at(x, y, P + 1), g.at(x, y, P + 2), 1));
                worst_plane = std::max(worst_plane, std::fabs(w.y + 1));
            }
        }
    std::printf("  %zu covered, %zu by the rays, %zu mismatched, positions within %.2g of the plane\n", covered,
                expected_covered, mismatched, worst_plane);
    EXPECT_GT(expected_covered, static_cast<size_t>(width * height / 4));
    EXPECT_LT(expected_covered, static_cast<size_t>(width * height));
    EXPECT_LE(mismatched, 3u) << "pixel centres within rounding of the far edge may go either way";
    EXPECT_LE(worst_plane, 1e-3);
}

// The G-buffer file read with OpenImageIO directly: README's channel names, float data,
// A 1 on covered pixels and 0 elsewhere, the material index, and positions, normals and
// UVs equal to the analytic ones of a tilted quad (uv linear in its object-space x and y)
// and an ellipsoid.
TEST(IndependentModel, GBufferExrChannelsHoldTheAnalyticPositionNormalAndUv)
{
    const fs::path work = independent_work_folder();
    json scene = independent_scene();
    scene["image"]["width"] = 128;
    scene["image"]["height"] = 96;
    scene["camera"] = camera({0.5, 0.4, 4}, {0, 0, 0});
    scene["materials"].push_back({{"name", "second"}});
    scene["objects"] = {
        {{"mesh", "quad.obj"}, {"material", "clay"},
         {"transform", {{"translate", {-0.4, 0.2, -0.5}}, {"rotate", {1, 0.5, 0, 30}}, {"scale", {1.2, 0.8, 1}}}}},
        {{"mesh", "sphere.obj"}, {"material", "second"},
         {"transform", {{"translate", {0.9, -0.5, 0.6}}, {"rotate", {0, 1, 1, 50}}, {"scale", {0.4, 0.7, 0.3}}}}}};
    const Rendered r = render_scene(work, scene);
    const Picture& g = r.gbuffer;
    const std::vector<std::string> expected_names = {"P.X", "P.Y", "P.Z", "N.X", "N.Y", "N.Z", "UV.U", "UV.V", "A", "material"};
    for (const std::string& name : expected_names)
        EXPECT_GE(g.channel(name), 0) << "no channel " << name;
    EXPECT_EQ(g.names.size(), expected_names.size());
    EXPECT_EQ(g.format, OIIO::TypeDesc::FLOAT);
    EXPECT_EQ(g.width, 128);
    EXPECT_EQ(g.height, 96);
    const int P = g.channel("P.X"), N = g.channel("N.X"), U = g.channel("UV.U"), A = g.channel("A"),
              M = g.channel("material");
    ASSERT_TRUE(P >= 0 && N >= 0 && U >= 0 && A >= 0 && M >= 0);
    const Model m = read_model(scene);
    size_t per_object[2] = {0, 0}, bad_a = 0, mismatched = 0;
    double worst_residual[2] = {0, 0}, worst_angle = 0, worst_uv = 0, worst_outside = 0;
    for (int y = 0; y < g.height; ++y)
        for (int x = 0; x < g.width; ++x) {
            const float a = g.at(x, y, A);
            bad_a += a != 0 && a != 1;
            // By rays: which object is nearest along the pixel's ray (quad: plane hit within
            // [-1, 1]^2; ellipsoid: the unit sphere in object space).
            const glm::dvec3 dir = pixel_ray(x, y, g.width, g.height, 45);
            double nearest = HUGE_VAL;
            int expected = -1;
            for (int k = 0; k < 2; ++k) {
                const glm::dmat4 inv = glm::inverse(m.to_view[k]);
                const glm::dvec3 o = glm::dvec3(inv * glm::dvec4(0, 0, 0, 1)), d = glm::dvec3(inv * glm::dvec4(dir, 0));
                double t = -1;
                if (k == 0 && d.z != 0) {
                    t = -o.z / d.z;
                    const glm::dvec3 q = o + t * d;
                    if (!(std::fabs(q.x) < 1 && std::fabs(q.y) < 1))
                        t = -1;
                } else if (k == 1) {
                    t = ray_sphere(d, -o, 1);
                }
                if (t > 0 && t < nearest)
                    nearest = t, expected = k;
            }
            const int got = a >= 0.5f ? static_cast<int>(g.at(x, y, M)) : -1;
            mismatched += got != expected;
            if (got < 0)
                continue;
            ++per_object[got];
            const glm::dvec3 p(g.at(x, y, P), g.at(x, y, P + 1), g.at(x, y, P + 2));
            const glm::dvec3 n(g.at(x, y, N), g.at(x, y, N + 1), g.at(x, y, N + 2));
            const Surface s = surface_at(m, p, got);
            worst_residual[got] = std::max(worst_residual[got], s.residual);
            worst_angle = std::max(worst_angle,
                                   std::acos(std::min(1.0, glm::dot(glm::normalize(n), glm::normalize(s.normal)))));
            if (got == 0) {
                // make_quad: uv (0, 0) at (-1, -1), (1, 1) at (1, 1).
                const glm::dvec2 uv((s.q.x + 1) / 2, (s.q.y + 1) / 2);
                worst_uv = std::max({worst_uv, std::fabs(g.at(x, y, U) - uv.x), std::fabs(g.at(x, y, U + 1) - uv.y)});
                worst_outside = std::max({worst_outside, std::fabs(s.q.x) - 1, std::fabs(s.q.y) - 1});
            }
        }
    std::printf("  quad %zu, ellipsoid %zu pixels; %zu differ from the rays; residuals %.2g, %.2g; normals within "
                "%.2g rad; uv within %.2g\n",
                per_object[0], per_object[1], mismatched, worst_residual[0], worst_residual[1], worst_angle, worst_uv);
    EXPECT_EQ(bad_a, 0u) << "A is 1 or 0";
    EXPECT_GT(per_object[0], 1000u);
    EXPECT_GT(per_object[1], 300u);
    EXPECT_LE(mismatched, 12u) << "coverage by rays (the ellipsoid's tessellated silhouette may differ by a few)";
    EXPECT_LE(worst_residual[0], 1e-5) << "quad positions on its plane";
    EXPECT_LE(worst_residual[1], 2e-3) << "ellipsoid positions on it (tessellation)";
    EXPECT_LE(worst_outside, 1e-5);
    EXPECT_LE(worst_angle, 1e-3) << "normals along the inverse-transpose-transformed ones";
    EXPECT_LE(worst_uv, 1e-5);
}

} // namespace
} // namespace clshade
