// The per-vertex (Gouraud) path: the vertex kernel against the double reference, the
// classic missing highlight, convergence with tessellation, and perspective-correct
// interpolation.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <glm/gtc/matrix_transform.hpp>
#include <nlohmann/json.hpp>

#include "host/image/image_diff.h"
#include "host/raster/rasterizer.h"
#include "host/reference/reference.h"
#include "host/render/renderer.h"
#include "host/shade/vertex_shader.h"
#include "tests/test_support.h"

namespace clshade {
namespace {

// One renderer (device, kernel cache) for every test of this file.
Renderer& renderer()
{
    static Renderer instance;
    return instance;
}

// A scene with one object, one material and the given lights, camera at z = 2.5.
Scene one_object_scene(const std::filesystem::path& mesh, int width, int height)
{
    Scene s;
    s.file = "test";
    s.image.width = width;
    s.image.height = height;
    Camera c;
    c.eye = {0, 0, 2.5};
    s.camera = c;
    s.materials = {Material{}};
    Object o;
    o.mesh = mesh;
    s.objects = {o};
    return s;
}

struct VertexCase {
    const char* name;
    double shininess;
    bool specular;     // Ks non-zero (else the CLS_NO_SPECULAR variant)
    bool attenuation;  // point light attenuated (else the CLS_NO_ATTENUATION variant)
    Precision precision;
    double tolerance;
};

// Names the case in ctest's listing instead of printing its bytes.
void PrintTo(const VertexCase& c, std::ostream* os) { *os << c.name; }

class VertexKernel : public ::testing::TestWithParam<VertexCase> {};

// Every vertex of a sphere under a model-view with rotation, non-uniform scale (so that the
// normal matrix matters) and translation, lit by an attenuated point light and a
// directional light, against reference_shade_point in double with the position and normal
// carried into view space in double.
TEST_P(VertexKernel, MatchesTheDoubleReferenceOnEveryVertex)
{
    const VertexCase& c = GetParam();
    const Mesh sphere = make_uv_sphere(48, 96, 0.8f);
    Scene scene;
    Light point;
    point.position = {1.5, 1.0, 2.0, 1};
    point.ambient = {0.05, 0.05, 0.05, 1};
    point.attenuation = c.attenuation ? glm::dvec3(1, 0.1, 0.02) : glm::dvec3(1, 0, 0);
    Light directional;
    directional.position = {-1, 0.5, 1, 0};
    directional.diffuse = {0.4, 0.5, 0.6, 1};
    directional.specular = {0.7, 0.7, 0.7, 1};
    scene.lights = {point, directional};
    Material m;
    m.ke = {0.05, 0.02, 0.0, 0.5};
    m.ka = {0.2, 0.25, 0.3, 0.1};
    m.kd = {0.7, 0.5, 0.3, 0.2};
    m.ks = c.specular ? glm::dvec4(0.6, 0.6, 0.6, 0.1) : glm::dvec4(0);
    m.shininess = c.shininess;
    scene.materials = {m};
    scene.shading.precision = c.precision;
    const glm::dmat4 view = glm::lookAt(glm::dvec3(0, 0.5, 3), glm::dvec3(0), glm::dvec3(0, 1, 0));
    glm::dmat4 model = glm::translate(glm::dmat4(1), glm::dvec3(0.1, -0.2, 0.3));
    model = glm::rotate(model, glm::radians(35.0), glm::normalize(glm::dvec3(1, 2, 0.5)));
    model = glm::scale(model, glm::dvec3(1.0, 1.5, 0.7));
    const ShadingInputs inputs = make_shading_inputs(scene, view);
    if (c.precision == Precision::Double && !renderer().runtime().device().fp64)
        GTEST_SKIP() << "the device has no cl_khr_fp64";

    const std::vector<VertexObject> objects = {{&sphere, view * model, 0, 0}};
    VertexShader shader(renderer().runtime());
    VertexColours colours;
    const VertexShadeStats stats = shader.shade_vertices(objects, inputs, colours);
    ASSERT_EQ(colours.count, sphere.positions.size());
    EXPECT_EQ(stats.variant.find("CLS_NO_SPECULAR") != std::string::npos, !c.specular);
    EXPECT_EQ(stats.variant.find("CLS_NO_ATTENUATION") != std::string::npos, !c.attenuation);

    // The reference, computed here independently of reference_shade_vertices.
    const glm::dmat4 to_view = view * model;
    const glm::dmat3 normal_matrix = glm::transpose(glm::inverse(glm::dmat3(to_view)));
    const ReferenceVertexColours ref = reference_shade_vertices(objects, inputs);
    double max_abs = 0, max_helper = 0;
    for (size_t i = 0; i < sphere.positions.size(); ++i) {
        const glm::dvec3 p = glm::dvec3(to_view * glm::dvec4(glm::dvec3(sphere.positions[i]), 1));
        const glm::dvec3 n = normal_matrix * glm::dvec3(sphere.normals[i]);
        const double pp[3] = {p.x, p.y, p.z}, nn[3] = {n.x, n.y, n.z};
        double full[4];
        reference_shade_point(inputs, pp, nn, 0, full);
        const float kernel[4] = {colours.r[i], colours.g[i], colours.b[i], colours.a[i]};
        const double helper[4] = {ref.r[i], ref.g[i], ref.b[i], ref.a[i]};
        for (int k = 0; k < 4; ++k) {
            // The kernel writes the lit part; Ke is added per pixel.
            const double lit = full[k] - inputs.materials[0].ke[k];
            max_abs = std::max(max_abs, std::fabs(kernel[k] - lit));
            max_helper = std::max(max_helper, std::fabs(helper[k] - lit));
        }
    }
    std::printf("[ vertex kernel ] %s: %zu vertices, max abs error %.3g (tolerance %.0e)\n", c.name,
                sphere.positions.size(), max_abs, c.tolerance);
    RecordProperty("max_abs", std::to_string(max_abs));
    EXPECT_LT(max_abs, c.tolerance);
    EXPECT_LT(max_helper, 1e-14);
}

INSTANTIATE_TEST_SUITE_P(
    Variants, VertexKernel,
    ::testing::Values(VertexCase{"shininess_1", 1, true, true, Precision::Precise, 1e-5},
                      VertexCase{"shininess_32", 32, true, true, Precision::Precise, 1e-5},
                      VertexCase{"shininess_128", 128, true, true, Precision::Precise, 1e-5},
                      VertexCase{"no_specular", 32, false, true, Precision::Precise, 1e-5},
                      VertexCase{"no_attenuation", 64, true, false, Precision::Precise, 1e-5},
                      VertexCase{"fast_shininess_32", 32, true, true, Precision::Fast, 1e-3},
                      VertexCase{"double_shininess_128", 128, true, true, Precision::Double, 1e-6}),
    [](const ::testing::TestParamInfo<VertexCase>& param) { return std::string(param.param.name); });

// Several objects back to back, with vertex counts that are not multiples of the 16-vertex
// chunk (each object's last chunk is partial and the next object's first chunk follows it
// directly), different matrices and materials: every vertex still gets its own object's
// lighting, and no chunk overwrites its neighbour's vertices.
TEST(VertexKernelObjects, PartialChunksKeepEachObjectsMatrixAndMaterial)
{
    const Mesh a = make_uv_sphere(5, 7, 0.5f);  // (5 + 1) * (7 + 1) = 48 vertices
    const Mesh b = make_uv_sphere(4, 6, 1.0f);  // 35
    const Mesh c = make_uv_sphere(9, 13, 0.3f); // 140
    Scene scene;
    Light l;
    l.position = {1, 2, 3, 1};
    scene.lights = {l};
    Material m0, m1;
    m0.kd = {0.9, 0.1, 0.1, 0};
    m1.kd = {0.1, 0.2, 0.9, 0};
    m1.ks = {0.2, 0.2, 0.2, 0};
    m1.shininess = 8;
    scene.materials = {m0, m1};
    const glm::dmat4 view = glm::lookAt(glm::dvec3(0, 0, 4), glm::dvec3(0), glm::dvec3(0, 1, 0));
    const ShadingInputs inputs = make_shading_inputs(scene, view);
    const uint32_t na = uint32_t(a.positions.size()), nb = uint32_t(b.positions.size());
    const std::vector<VertexObject> objects = {
        {&a, view * glm::translate(glm::dmat4(1), glm::dvec3(-1, 0, 0)), 0, 0},
        {&b, view * glm::scale(glm::dmat4(1), glm::dvec3(1, 0.5, 1)), 1, na},
        {&c, view * glm::translate(glm::dmat4(1), glm::dvec3(1, 1, 0)), 0, na + nb}};
    VertexShader shader(renderer().runtime());
    VertexColours colours;
    shader.shade_vertices(objects, inputs, colours);
    const ReferenceVertexColours ref = reference_shade_vertices(objects, inputs);
    ASSERT_EQ(colours.count, a.positions.size() + b.positions.size() + c.positions.size());
    ASSERT_NE(nb % 16, 0u);
    double max_abs = 0;
    for (size_t i = 0; i < colours.count; ++i)
        max_abs = std::max({max_abs, std::fabs(colours.r[i] - ref.r[i]), std::fabs(colours.g[i] - ref.g[i]),
                            std::fabs(colours.b[i] - ref.b[i]), std::fabs(colours.a[i] - ref.a[i])});
    std::printf("[ vertex kernel ] 3 objects, %zu vertices: max abs error %.3g\n", colours.count, max_abs);
    EXPECT_LT(max_abs, 1e-5);
}

// Largest red value over the covered pixels of a float image.
float peak_red(const Image& image, const RenderReport&, const Scene& scene)
{
    float peak = 0;
    for (int y = 0; y < scene.image.height; ++y)
        for (int x = 0; x < scene.image.width; ++x)
            peak = std::max(peak, image.r[image.index(x, y)]);
    return peak;
}

// The classic failure: a flat quad of two triangles lit by a point light close above its
// centre. Per pixel, the centre sees N.L = 1 and R.V = 1: the highlight peaks near Kd + Ks.
// Per vertex, the four corners see the light at a grazing angle and no highlight, and the
// interpolation cannot create one: the Gouraud image is flat and dim.
TEST(Gouraud, MissesTheHighlightOfALightCloseAboveAFlatQuad)
{
    const auto dir = test::temp_dir();
    const auto mesh = write_obj(test::make_quad(-1, -1, 1, 1, 1), dir / "quad.obj");
    Scene scene = one_object_scene(mesh, 201, 201);
    Light light;
    light.position = {0, 0, 0.25, 1};
    light.space = Space::World;
    light.ambient = {0, 0, 0, 1};
    scene.lights = {light};
    Material m;
    m.ke = {0, 0, 0, 0};
    m.ka = {0, 0, 0, 0};
    m.kd = {0.5, 0.5, 0.5, 1};
    m.ks = {0.5, 0.5, 0.5, 0};
    m.shininess = 32;
    scene.materials = {m};
    RenderRequest request;
    request.format = PixelFormat::Float;

    scene.shading.mode = ShadingMode::Pixel;
    RenderReport pixel_report;
    const Image pixel = renderer().render(scene, request, pixel_report);
    scene.shading.mode = ShadingMode::Vertex;
    RenderReport vertex_report;
    const Image vertex = renderer().render(scene, request, vertex_report);

    const float pixel_peak = peak_red(pixel, pixel_report, scene);
    const float vertex_peak = peak_red(vertex, vertex_report, scene);
    // Per vertex: N.L at a corner is 0.25 / |(1, 1, 0.25)| and R.V < 0 there.
    const double corner = 0.5 * 0.25 / std::sqrt(2 + 0.0625);
    std::printf("[ highlight ] per-pixel peak %.4f (Kd + Ks = 1), per-vertex peak %.4f (corner diffuse "
                "%.4f)\n",
                pixel_peak, vertex_peak, corner);
    RecordProperty("pixel_peak", std::to_string(pixel_peak));
    RecordProperty("vertex_peak", std::to_string(vertex_peak));
    EXPECT_GT(pixel_peak, 0.97f);
    EXPECT_LE(pixel_peak, 1.0f + 1e-5f);
    EXPECT_NEAR(vertex_peak, corner, 1e-5);
    EXPECT_LT(vertex_peak, 0.1f * pixel_peak);
    EXPECT_EQ(vertex_report.mode, ShadingMode::Vertex);
    EXPECT_EQ(vertex_report.pixels_covered, pixel_report.pixels_covered);
}

// On a UV sphere with exact normals the two modes converge as the tessellation rises: the
// RMSE of per-pixel against per-vertex falls at every step.
TEST(Gouraud, ConvergesToPerPixelAsTheSphereIsTessellated)
{
    const auto dir = test::temp_dir();
    std::vector<double> rmse;
    for (int rings : {6, 12, 24, 48, 96, 192}) {
        const auto mesh = write_obj(make_uv_sphere(rings, 2 * rings),
                                          dir / ("sphere" + std::to_string(rings) + ".obj"));
        Scene scene = one_object_scene(mesh, 256, 256);
        Light light;
        light.position = {0.6, 0.8, 1.6, 1};
        scene.lights = {light};
        scene.materials[0].shininess = 40;
        scene.shading.mode = ShadingMode::Compare;
        RenderRequest request;
        RenderReport report;
        CompareImages images;
        renderer().render(scene, request, report, &images);
        ASSERT_TRUE(report.compare.has_value());
        rmse.push_back(report.compare->diff.rmse);
        std::printf("[ convergence ] %3d x %3d: %6zu triangles, rmse %.6f, max_abs %.4f\n", rings, 2 * rings,
                    report.triangles, rmse.back(), report.compare->diff.max_abs);
    }
    for (size_t i = 1; i < rmse.size(); ++i)
        EXPECT_LT(rmse[i], rmse[i - 1]) << "tessellation step " << i;
    EXPECT_LT(rmse.back(), 0.1 * rmse.front());
}

// A quad at a steep angle to the view with vertex colours (s, t, 0, 1), s and t the quad's
// own coordinates: each pixel must show the s and t of the point its ray hits (what
// perspective-correct interpolation gives), both on the host and in the kernel. Affine
// (screen-space) interpolation would be off by more than 0.1 here.
TEST(Interpolation, IsPerspectiveCorrectOnASteepQuad)
{
    // From (x, -1, -2.5) at t = 0 to (x, 0, -9.5) at t = 1: depth grows 3.8x across the quad.
    const glm::dvec3 centre(0, -0.5, -6), axis_s(1, 0, 0), axis_t(0, 0.5, -3.5);
    RasterMesh mesh;
    const double corners[4][2] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
    for (const auto& st : corners) {
        mesh.positions.emplace_back(centre + (2 * st[0] - 1) * axis_s + (2 * st[1] - 1) * axis_t);
        mesh.normals.emplace_back(0, 1, 0);
        mesh.uvs.emplace_back(st[0], st[1]);
    }
    mesh.indices = {0, 1, 2, 0, 2, 3};
    mesh.triangle_material = {0, 0};
    mesh.triangle_cull_back = {0, 0};
    const int w = 200, h = 200;
    const double fovy = glm::radians(45.0);
    GBuffer g;
    g.allocate(w, h, true, size_t(1) << 30);
    rasterize(mesh, glm::perspective(fovy, 1.0, 0.1, 100.0), g);

    VertexColours colours;
    colours.count = 4;
    colours.r = {0, 1, 1, 0};
    colours.g = {0, 0, 1, 1};
    colours.b = {0, 0, 0, 0};
    colours.a = {1, 1, 1, 1};
    ShadingInputs inputs;
    inputs.materials = {ClsMaterial{}}; // Ke = 0
    VertexShader shader(renderer().runtime());

    // The analytic answer: solve centre + a*axis_s + b*axis_t = lambda * ray for a, b.
    auto analytic = [&](int x, int y, double* s, double* t) {
        const double tan_half = std::tan(fovy / 2);
        const glm::dvec3 ray(((x + 0.5) / w * 2 - 1) * tan_half, (1 - (y + 0.5) / h * 2) * tan_half, -1);
        const glm::dmat3 m(axis_s, axis_t, -ray); // columns
        const glm::dvec3 ab = glm::inverse(m) * (-centre);
        *s = (ab.x + 1) / 2;
        *t = (ab.y + 1) / 2;
    };
    for (Interpolator where : {Interpolator::Host, Interpolator::Kernel}) {
        Image out;
        out.format = PixelFormat::Float;
        const InterpolateStats stats = shader.interpolate(g, mesh, colours, inputs, out, where);
        ASSERT_GT(stats.pixels_covered, size_t(5000));
        double max_error = 0;
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x) {
                const size_t i = g.index(x, y);
                if (!g.covered(i))
                    continue;
                double s, t;
                analytic(x, y, &s, &t);
                max_error = std::max({max_error, std::fabs(out.r[i] - s), std::fabs(out.g[i] - t)});
            }
        std::printf("[ perspective ] %s: %zu pixels, max |interpolated - analytic| = %.2e\n",
                    where == Interpolator::Host ? "host" : "kernel", stats.pixels_covered, max_error);
        EXPECT_LT(max_error, 1e-3);
    }

    // The same quad interpolated affinely in screen space along the centre column: how far
    // t would be off without the perspective correction.
    int top = -1, bottom = -1;
    for (int y = 0; y < h; ++y)
        if (g.covered(g.index(w / 2, y))) {
            top = top < 0 ? y : top;
            bottom = y;
        }
    ASSERT_GE(top, 0);
    double affine_error = 0;
    for (int y = top; y <= bottom; ++y) {
        double s, t;
        analytic(w / 2, y, &s, &t);
        const double affine = double(bottom - y) / (bottom - top);
        affine_error = std::max(affine_error, std::fabs(affine - t));
    }
    std::printf("[ perspective ] screen-space affine interpolation would be off by %.3f\n", affine_error);
    EXPECT_GT(affine_error, 0.1);
}

// The difference figures on two images made by hand.
TEST(ImageDiff, CountsThePixelsOverEachThreshold)
{
    GBuffer g;
    g.allocate(4, 1, false, 1 << 20);
    for (int x = 0; x < 4; ++x)
        g.material[g.index(x, 0)] = 0;
    Image a, b;
    a.allocate(4, 1, g.stride, PixelFormat::Float);
    b.allocate(4, 1, g.stride, PixelFormat::Float);
    const float delta[4] = {0, 0.5f / 255, 2.0f / 255, 10.0f / 255};
    for (int x = 0; x < 4; ++x) {
        a.r[x] = a.g[x] = a.b[x] = 0.5f;
        b.r[x] = b.b[x] = 0.5f;
        b.g[x] = 0.5f + delta[x];
    }
    const ImageDiff d = diff_images(a, b, g);
    EXPECT_EQ(d.pixels, 4u);
    EXPECT_NEAR(d.max_abs, 10.0 / 255, 1e-6);
    EXPECT_DOUBLE_EQ(d.frac_over_1_255, 0.5);
    EXPECT_DOUBLE_EQ(d.frac_over_8_255, 0.25);
    double sum2 = 0;
    for (float e : delta)
        sum2 += double(e) * e;
    EXPECT_NEAR(d.rmse, std::sqrt(sum2 / 12), 1e-7);
    EXPECT_EQ(d.worst_x, 3);
    const Image heat = diff_heatmap(d);
    EXPECT_EQ(heat.width, 4);
    EXPECT_GT(heat.height, 1); // the legend band below the picture
}

} // namespace
} // namespace clshade
