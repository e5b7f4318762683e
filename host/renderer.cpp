#include "host/renderer.h"

#include <chrono>
#include <cmath>

#include <glm/gtc/matrix_transform.hpp>

#include "host/errors.h"
#include "host/reference.h"

namespace clshade {
namespace {

using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point t)
{
    return std::chrono::duration<double, std::milli>(Clock::now() - t).count();
}

glm::dmat4 model_matrix(const Transform& t)
{
    glm::dmat4 m = glm::translate(glm::dmat4(1), t.translate);
    if (t.rotate_deg != 0)
        m = glm::rotate(m, glm::radians(t.rotate_deg), glm::normalize(t.rotate_axis));
    return glm::scale(m, t.scale);
}

nlohmann::json finite_or_null(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); }

} // namespace

nlohmann::json RenderReport::to_json() const
{
    nlohmann::json j = {{"width", width},
                        {"height", height},
                        {"triangles", triangles},
                        {"pixels_covered", pixels_covered},
                        {"pixels_invalid", pixels_invalid},
                        {"load_ms", load_ms},
                        {"raster_ms", raster_ms},
                        {"shade_ms", shade_ms},
                        {"kernel_ms", kernel_ms},
                        {"total_ms", total_ms},
                        {"kernel_build_ms", kernel_build_ms},
                        {"kernel_cache", kernel_build_ms > 0 ? "built in this run" : "reused"},
                        {"device", device},
                        {"variant", variant}};
    if (reference) {
        j["reference"] = *reference;
        j["reference_ms"] = reference_ms;
    }
    (void)finite_or_null;
    return j;
}

Renderer::Renderer(int device) : runtime_(device), shader_(runtime_) {}

const Mesh& Renderer::mesh(const std::filesystem::path& file)
{
    auto it = meshes_.find(file);
    if (it == meshes_.end())
        it = meshes_.emplace(file, load_mesh(file)).first;
    return it->second;
}

Geometry Renderer::geometry(const Scene& scene)
{
    Geometry g;
    const double aspect = static_cast<double>(scene.image.width) / scene.image.height;
    std::vector<glm::dmat4> models;
    for (const Object& o : scene.objects) {
        mesh(o.mesh);
        models.push_back(model_matrix(o.transform));
    }
    if (scene.camera) {
        g.camera = *scene.camera;
    } else {
        // Frame the world-space bounding sphere of every vertex.
        glm::dvec3 lo(HUGE_VAL), hi(-HUGE_VAL);
        for (size_t k = 0; k < scene.objects.size(); ++k)
            for (const glm::vec3& p : mesh(scene.objects[k].mesh).positions) {
                glm::dvec3 w = glm::dvec3(models[k] * glm::dvec4(glm::dvec3(p), 1));
                lo = glm::min(lo, w);
                hi = glm::max(hi, w);
            }
        glm::dvec3 centre = (lo + hi) * 0.5;
        g.camera = frame_bounding_sphere(centre, glm::length(hi - lo) * 0.5, aspect);
    }
    const Camera& c = g.camera;
    g.view = glm::lookAt(c.eye, c.target, c.up);
    const glm::dmat4 projection =
        glm::perspective(glm::radians(c.fovy_deg), aspect, c.near_plane, c.far_plane);
    const bool world = scene.shading.space == Space::World;
    g.to_clip = world ? projection * g.view : projection;

    RasterMesh& out = g.mesh;
    for (size_t k = 0; k < scene.objects.size(); ++k) {
        const Object& o = scene.objects[k];
        const Mesh& m = mesh(o.mesh);
        const glm::dmat4 to_space = world ? models[k] : g.view * models[k];
        const glm::dmat3 normal_matrix = glm::transpose(glm::inverse(glm::dmat3(to_space)));
        const uint32_t first = static_cast<uint32_t>(out.positions.size());
        g.object_first_vertex.push_back(first);
        for (size_t i = 0; i < m.positions.size(); ++i) {
            out.positions.emplace_back(glm::dvec3(to_space * glm::dvec4(glm::dvec3(m.positions[i]), 1)));
            out.normals.emplace_back(normal_matrix * glm::dvec3(m.normals[i]));
            out.uvs.push_back(m.uvs[i]);
        }
        for (uint32_t index : m.indices)
            out.indices.push_back(first + index);
        out.triangle_material.insert(out.triangle_material.end(), m.triangle_count(),
                                     static_cast<uint32_t>(o.material));
        out.triangle_cull_back.insert(out.triangle_cull_back.end(), m.triangle_count(),
                                      o.cull_back ? 1 : 0);
    }
    return g;
}

Image Renderer::render(const Scene& scene, const RenderRequest& request, RenderReport& report)
{
    const auto start = Clock::now();
    const double build_before = runtime_.build_ms();
    report.width = scene.image.width;
    report.height = scene.image.height;
    report.device = runtime_.device().name;

    GBuffer gbuffer;
    gbuffer.allocate(scene.image.width, scene.image.height, false, request.max_memory);
    Geometry geo = geometry(scene);
    report.load_ms = ms_since(start);
    report.triangles = geo.mesh.triangle_count();

    const auto raster_start = Clock::now();
    RasterStats raster = rasterize(geo.mesh, geo.to_clip, gbuffer);
    report.raster_ms = ms_since(raster_start);
    (void)raster;

    if (!request.gbuffer_out.empty())
        write_gbuffer_exr(gbuffer, request.gbuffer_out);

    ShadingInputs inputs = make_shading_inputs(scene, geo.view);
    Image image = shade_gbuffer(gbuffer, inputs, request, report);
    report.kernel_build_ms = runtime_.build_ms() - build_before;
    report.total_ms = ms_since(start) - report.reference_ms;
    return image;
}

Image Renderer::shade(const GBuffer& gbuffer, const Scene& scene, const RenderRequest& request,
                      RenderReport& report)
{
    const auto start = Clock::now();
    const double build_before = runtime_.build_ms();
    report.width = gbuffer.width;
    report.height = gbuffer.height;
    report.device = runtime_.device().name;
    // The camera only matters for world-space lights; the G-buffer is in view space.
    Scene view_scene = scene;
    view_scene.shading.space = Space::View;
    glm::dmat4 view(1);
    if (scene.camera)
        view = glm::lookAt(scene.camera->eye, scene.camera->target, scene.camera->up);
    ShadingInputs inputs = make_shading_inputs(view_scene, view);
    Image image = shade_gbuffer(gbuffer, inputs, request, report);
    report.kernel_build_ms = runtime_.build_ms() - build_before;
    report.total_ms = ms_since(start) - report.reference_ms;
    return image;
}

Image Renderer::shade_gbuffer(const GBuffer& gbuffer, const ShadingInputs& inputs,
                              const RenderRequest& request, RenderReport& report)
{
    const double build_before = runtime_.build_ms();
    Image image;
    image.format = request.format;
    ShadeStats stats = shader_.shade(gbuffer, inputs, image);
    report.shade_ms = stats.total_ms - (runtime_.build_ms() - build_before);
    report.kernel_ms = stats.kernel_ms;
    report.pixels_covered = stats.pixels_covered;
    report.pixels_invalid = stats.pixels_invalid;
    report.variant = stats.variant;
    if (request.reference) {
        const auto ref_start = Clock::now();
        Image floats;
        floats.format = PixelFormat::Float;
        if (request.format == PixelFormat::Float)
            floats = image;
        else
            shader_.shade(gbuffer, inputs, floats);
        ReferenceImage ref = reference_shade_pixels(gbuffer, inputs);
        report.reference = to_json(compare_to_reference(floats, ref, gbuffer));
        report.reference_ms = ms_since(ref_start);
    }
    return image;
}

} // namespace clshade
