#include "host/render/renderer.h"

#include "host/mesh/material_split.h"
#include "host/texture/uv_generation.h"
#include "host/texture/sampling.h"

#include <chrono>
#include <cmath>
#include <future>

#include <glm/gtc/matrix_transform.hpp>

#include "host/common/errors.h"
#include "host/common/timing.h"
#include "host/opencl/driver_cache.h"
#include "host/reference/reference.h"
#include "host/mesh/tangents.h"
#include "host/texture/texture.h"

namespace clshade {
namespace {

glm::dmat4 model_matrix(const Transform& t)
{
    glm::dmat4 m = glm::translate(glm::dmat4(1), t.translate);
    if (t.rotate_deg != 0)
        m = glm::rotate(m, glm::radians(t.rotate_deg), glm::normalize(t.rotate_axis));
    return glm::scale(m, t.scale);
}

// The kernel builds since `before` (runtime counts: builds, compiled, driver's and
// program cache's hits), as RenderReport::kernel_cache.
struct BuildCounts {
    int builds, compiled, driver_hits, program_hits;
};
BuildCounts build_counts(const OpenClRuntime& r)
{
    return {r.builds(), r.builds_compiled(), r.builds_from_driver_cache(), r.builds_from_program_cache()};
}
std::string cache_state_since(const OpenClRuntime& r, const BuildCounts& before)
{
    const BuildCounts now = build_counts(r);
    return kernel_cache_state(now.builds - before.builds, now.compiled - before.compiled,
                              now.driver_hits - before.driver_hits, now.program_hits - before.program_hits);
}

// A world-space G-buffer's positions and normals in view space (`view` is a rigid
// gluLookAt matrix, so its rotation also maps the normals).
GBuffer view_space_copy(const GBuffer& world, const glm::dmat4& view)
{
    GBuffer g = world;
    for (size_t i = 0; i < g.plane_size(); ++i) {
        if (!g.covered(i))
            continue;
        const glm::dvec4 p = view * glm::dvec4(g.px[i], g.py[i], g.pz[i], 1.0);
        const glm::dvec4 n = view * glm::dvec4(g.nx[i], g.ny[i], g.nz[i], 0.0);
        g.px[i] = static_cast<float>(p.x), g.py[i] = static_cast<float>(p.y), g.pz[i] = static_cast<float>(p.z);
        g.nx[i] = static_cast<float>(n.x), g.ny[i] = static_cast<float>(n.y), g.nz[i] = static_cast<float>(n.z);
        if (g.has_tangents()) {
            const glm::dvec4 t = view * glm::dvec4(g.tx[i], g.ty[i], g.tz[i], 0.0);
            g.tx[i] = static_cast<float>(t.x), g.ty[i] = static_cast<float>(t.y), g.tz[i] = static_cast<float>(t.z);
        }
    }
    return g;
}

// How many images the scene samples and how many of them the texture cache gave.
void note_textures(const SceneTextures* textures, RenderReport& report)
{
    report.texture_files = textures ? textures->files.size() : 0;
    report.textures_from_cache = textures ? textures->from_cache : 0;
}

// Tells the request's observer that `stage` starts.
void announce(const RenderRequest& request, const char* stage)
{
    if (request.on_stage)
        request.on_stage(stage);
}

} // namespace

CompareOutputs compare_outputs(const std::filesystem::path& output)
{
    const std::filesystem::path folder = output.parent_path();
    const std::string stem = output.stem().string();
    return {folder / (stem + ".vertex" + output.extension().string()), folder / (stem + ".diff.png")};
}

RenderImageFiles claim_render_images(OutputFiles& outputs, const std::filesystem::path& output,
                                     const std::string& option, bool comparing)
{
    RenderImageFiles files;
    files.image = outputs.add(output, option);
    if (comparing) {
        const CompareOutputs extra = compare_outputs(output);
        files.vertex = outputs.add(extra.vertex, option + " (compare mode's per-vertex image)");
        files.diff = outputs.add(extra.diff, option + " (compare mode's difference image)");
    }
    return files;
}

ImageWriteTimes write_render_images(const OutputFiles& outputs, const RenderImageFiles& files, const Image& image,
                                    const CompareImages* compare, Compression compression)
{
    std::vector<std::pair<const Image*, std::filesystem::path>> images = {{&image, files.image}};
    if (!files.vertex.empty()) {
        CLS_CHECK(compare != nullptr);
        images.push_back({&compare->vertex, files.vertex});
        images.push_back({&compare->diff, files.diff});
    }
    ImageWriteTimes total;
    for (const auto& [picture, temporary] : images) {
        ImageWriteTimes t;
        write_image_file(*picture, temporary, outputs.describe(temporary), compression, &t);
        total.encode_ms += t.encode_ms;
        total.write_ms += t.write_ms;
    }
    return total;
}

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
                        {"kernel_cache", kernel_cache},
                        {"texture_files", texture_files},
                        {"textures_from_cache", textures_from_cache},
                        {"device", device},
                        {"variant", variant},
                        {"device_options", device_options}};
    if (reference) {
        j["reference"] = clshade::to_json(*reference);
        j["reference_ms"] = reference_ms;
    }
    j["mode"] = mode == ShadingMode::Pixel ? "pixel" : mode == ShadingMode::Vertex ? "vertex" : "compare";
    if (vertex)
        j["vertex"] = clshade::to_json(*vertex);
    if (compare)
        j["compare"] = clshade::to_json(*compare);
    return j;
}

nlohmann::json to_json(const VertexPathReport& v)
{
    return {{"vertices", v.vertices},
            {"raster_ms", v.raster_ms},
            {"vertex_prepare_ms", v.vertex_prepare_ms},
            {"vertex_kernel_ms", v.vertex_kernel_ms},
            {"vertex_ms", v.vertex_ms},
            {"interpolate_ms", v.interpolate_ms},
            {"interpolator", v.interpolator == Interpolator::Host ? "host" : "kernel"},
            {"shade_ms", v.shade_ms},
            {"total_ms", v.total_ms}};
}

nlohmann::json to_json(const CompareReport& c)
{
    nlohmann::json j = to_json(c.diff);
    j["pixel"] = {{"raster_ms", c.pixel_raster_ms},
                  {"shade_ms", c.pixel_shade_ms},
                  {"kernel_ms", c.pixel_kernel_ms},
                  {"total_ms", c.pixel_raster_ms + c.pixel_shade_ms}};
    j["vertex"] = to_json(c.vertex);
    j["raster_note"] = "one rasterization (with barycentrics) serves both paths";
    j["diff_ms"] = c.diff_ms;
    if (c.vertex_reference)
        j["vertex_reference"] = to_json(*c.vertex_reference);
    return j;
}

Renderer::Renderer(int device) : runtime_(device), shader_(runtime_), vertex_shader_(runtime_) {}

const Mesh& Renderer::mesh(const std::filesystem::path& file)
{
    auto it = meshes_.find(file);
    if (it == meshes_.end())
        it = meshes_.emplace(file, load_mesh(file, mesh_max_bytes_)).first;
    return it->second;
}

std::vector<uint32_t> usemtl_materials(const Object& o, const Mesh& m)
{
    std::vector<uint32_t> of_name(m.material_names.size(), static_cast<uint32_t>(o.material));
    for (size_t n = 0; n < m.material_names.size(); ++n) {
        const auto it = o.face_materials.find(m.material_names[n]);
        if (it != o.face_materials.end())
            of_name[n] = static_cast<uint32_t>(it->second);
    }
    return of_name;
}

bool splits_vertices(const Scene& scene, size_t object, const Mesh& m)
{
    return scene.shading.mode != ShadingMode::Pixel && !scene.objects[object].face_materials.empty() &&
           !m.triangle_material.empty();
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
        // Frame the sphere around the world-space bounding box's centre that holds every
        // vertex.
        glm::dvec3 lo(HUGE_VAL), hi(-HUGE_VAL);
        auto for_each_vertex = [&](auto visit) {
            for (size_t k = 0; k < scene.objects.size(); ++k)
                for (const glm::vec3& p : mesh(scene.objects[k].mesh).positions)
                    visit(glm::dvec3(models[k] * glm::dvec4(glm::dvec3(p), 1)));
        };
        for_each_vertex([&](const glm::dvec3& w) {
            lo = glm::min(lo, w);
            hi = glm::max(hi, w);
        });
        const glm::dvec3 centre = (lo + hi) * 0.5;
        double radius = 0;
        for_each_vertex([&](const glm::dvec3& w) { radius = std::max(radius, glm::length(w - centre)); });
        g.camera = frame_bounding_sphere(centre, radius, aspect);
    }
    const Camera& c = g.camera;
    g.view = glm::lookAt(c.eye, c.target, c.up);
    const glm::dmat4 projection =
        glm::perspective(glm::radians(c.fovy_deg), aspect, c.near_plane, c.far_plane);
    const bool world = scene.shading.space == Space::World;
    g.to_clip = world ? projection * g.view : projection;

    RasterMesh& out = g.mesh;
    // Surface mapping: tangents for the objects with a mapped material (zero for the others).
    bool any_mapped = false;
    for (size_t k = 0; k < scene.objects.size(); ++k)
        any_mapped = any_mapped || object_uses_mapping(scene, k);
    for (size_t k = 0; k < scene.objects.size(); ++k) {
        const Object& o = scene.objects[k];
        Mesh generated_uvs; // textures: generated coordinates, or an error (host/texture/texture.h)
        const Mesh* used = &mesh_with_uvs(mesh(o.mesh), scene, k, &generated_uvs);
        Mesh tangent_storage;
        if (object_uses_mapping(scene, k)) {
            tangent_storage = with_tangents(*used);
            used = &tangent_storage;
        }
        Mesh split_storage; // Gouraud: one material a vertex (tangents computed before the split)
        if (splits_vertices(scene, k, *used)) {
            std::vector<uint32_t> group_first;
            split_storage = split_vertices_by_material(*used, group_first);
            used = &split_storage;
        }
        const Mesh& m = *used;
        const glm::dmat4 to_space = world ? models[k] : g.view * models[k];
        const glm::dmat3 normal_matrix = glm::transpose(glm::inverse(glm::dmat3(to_space)));
        const uint32_t first = static_cast<uint32_t>(out.positions.size());
        g.object_first_vertex.push_back(first);
        g.object_to_space.push_back(to_space);
        for (size_t i = 0; i < m.positions.size(); ++i) {
            out.positions.emplace_back(glm::dvec3(to_space * glm::dvec4(glm::dvec3(m.positions[i]), 1)));
            out.normals.emplace_back(normal_matrix * glm::dvec3(m.normals[i]));
            out.uvs.push_back(m.uvs[i]);
            if (any_mapped) {
                const glm::vec4 t = m.tangents.empty() ? glm::vec4(0) : m.tangents[i];
                out.tangents.emplace_back(glm::vec3(glm::dmat3(to_space) * glm::dvec3(t)), t.w);
            }
        }
        for (uint32_t index : m.indices)
            out.indices.push_back(first + index);
        if (o.face_materials.empty() || m.triangle_material.empty()) {
            out.triangle_material.insert(out.triangle_material.end(), m.triangle_count(),
                                         static_cast<uint32_t>(o.material));
        } else {
            const std::vector<uint32_t> of_name = usemtl_materials(o, m);
            for (uint32_t name : m.triangle_material)
                out.triangle_material.push_back(of_name[name]);
        }
        out.triangle_cull_back.insert(out.triangle_cull_back.end(), m.triangle_count(),
                                      o.cull_back ? 1 : 0);
    }
    return g;
}

Image Renderer::render(const Scene& scene, const RenderRequest& request, RenderReport& report,
                       CompareImages* compare)
{
    const auto start = Clock::now();
    const double build_before = runtime_.build_ms();
    const BuildCounts counts_before = build_counts(runtime_);
    report.width = scene.image.width;
    report.height = scene.image.height;
    report.device = runtime_.device().name;
    report.device_options = runtime_.device_options();

    // Per-vertex shading reads each pixel's triangle and barycentrics (the same rasterizer).
    const ShadingMode mode = scene.shading.mode;
    announce(request, "textures");
    std::shared_ptr<const SceneTextures> textures = load_scene_textures(scene);
    report.textures_ms = ms_since(start);
    note_textures(textures.get(), report);
    announce(request, "meshes");
    Geometry geo = geometry(scene);
    report.load_ms = ms_since(start);
    report.meshes_ms = report.load_ms - report.textures_ms;
    report.triangles = geo.mesh.triangle_count();

    announce(request, "rasterization");
    const auto raster_start = Clock::now();
    // The G-buffer of the last render is kept and reused at the same size, and a new one is
    // left unwritten (the rasterizer writes every pixel of every plane): its pages are
    // touched once, by the rasterizer.
    // Tangent planes only where the per-pixel path maps surfaces (Gouraud ignores mapping).
    const bool barycentrics = mode != ShadingMode::Pixel;
    const bool tangents = !geo.mesh.tangents.empty() && mode != ShadingMode::Vertex;
    GBuffer& gbuffer = gbuffer_;
    if (gbuffer.width != scene.image.width || gbuffer.height != scene.image.height ||
        gbuffer.has_barycentrics() != barycentrics || gbuffer.has_tangents() != tangents ||
        GBuffer::bytes_for(gbuffer.width, gbuffer.height, barycentrics, tangents) > request.max_memory) {
        gbuffer = GBuffer(); // the old planes go first: peak memory is one G-buffer
        gbuffer.allocate(scene.image.width, scene.image.height, barycentrics, request.max_memory, tangents,
                         PlaneFill::Unwritten);
    }
    ShadingInputs inputs = make_shading_inputs(scene, geo.view);
    inputs.textures = textures;
    // The kernel program (PoCL's cache, or a compile) is built on a thread while the
    // G-buffer is rasterized; shading waits for it. Its errors surface at get().
    std::future<void> program;
    if (mode != ShadingMode::Vertex)
        program = std::async(std::launch::async, [&] { shader_.prebuild(inputs, request.format); });
    // Masked materials discard fragments where visibility is resolved (GLSL's discard).
    const FragmentMask mask = make_fragment_mask(textures.get());
    CoverageIndex& coverage = coverage_;
    rasterize(geo.mesh, geo.to_clip, gbuffer, 0, mask.discard ? &mask : nullptr, &coverage);
    report.raster_ms = ms_since(raster_start);
    if (program.valid())
        program.get();

    if (!request.gbuffer_out.empty()) {
        // The file holds view-space positions and normals (what `shade` reads); a
        // world-space render writes a converted copy.
        if (scene.shading.space == Space::World)
            write_gbuffer_exr(view_space_copy(gbuffer, geo.view), request.gbuffer_out);
        else
            write_gbuffer_exr(gbuffer, request.gbuffer_out);
    }

    if (mode == ShadingMode::Vertex) {
        Image image = shade_vertex_path(gbuffer, geo, scene, inputs, request, report, report.raster_ms);
        report.kernel_build_ms = runtime_.build_ms() - build_before;
        report.kernel_cache = cache_state_since(runtime_, counts_before);
        report.total_ms = ms_since(start) - report.reference_ms;
        return image;
    }
    Image image = shade_gbuffer(gbuffer, &coverage, inputs, request, report);
    report.kernel_build_ms = runtime_.build_ms() - build_before;
    report.kernel_cache = cache_state_since(runtime_, counts_before);
    report.total_ms = ms_since(start) - report.reference_ms;
    if (mode == ShadingMode::Compare) {
        // After the per-pixel figures, which it leaves as they are. A caller without room
        // for the images still gets the figures.
        CompareImages dropped;
        compare_paths(gbuffer, geo, scene, inputs, request, image, report, compare ? *compare : dropped);
    }
    return image;
}

Image Renderer::shade(const GBuffer& gbuffer, const Scene& scene, const RenderRequest& request,
                      RenderReport& report)
{
    // The camera only matters for world-space lights; the G-buffer is in view space.
    Scene view_scene = scene;
    view_scene.shading.space = Space::View;
    glm::dmat4 view(1);
    if (scene.camera)
        view = glm::lookAt(scene.camera->eye, scene.camera->target, scene.camera->up);
    return shade_in_space(gbuffer, nullptr, view, view_scene, request, report);
}

Image Renderer::shade_rasterized(const GBuffer& gbuffer, const CoverageIndex& coverage, const glm::dmat4& view,
                                 const Scene& scene, const RenderRequest& request, RenderReport& report)
{
    return shade_in_space(gbuffer, &coverage, view, scene, request, report);
}

Image Renderer::shade_in_space(const GBuffer& gbuffer, const CoverageIndex* coverage, const glm::dmat4& view,
                               const Scene& scene, const RenderRequest& request, RenderReport& report)
{
    const auto start = Clock::now();
    const double build_before = runtime_.build_ms();
    const BuildCounts counts_before = build_counts(runtime_);
    report.width = gbuffer.width;
    report.height = gbuffer.height;
    report.device = runtime_.device().name;
    report.device_options = runtime_.device_options();
    ShadingInputs inputs = make_shading_inputs(scene, view);
    announce(request, "textures");
    inputs.textures = load_scene_textures(scene); // the G-buffer's coverage has the masks
    note_textures(inputs.textures.get(), report);
    Image image = shade_gbuffer(gbuffer, coverage, inputs, request, report);
    report.kernel_build_ms = runtime_.build_ms() - build_before;
    report.kernel_cache = cache_state_since(runtime_, counts_before);
    report.total_ms = ms_since(start) - report.reference_ms;
    return image;
}

Image Renderer::shade_gbuffer(const GBuffer& gbuffer, const CoverageIndex* coverage, const ShadingInputs& inputs,
                              const RenderRequest& request, RenderReport& report)
{
    const double build_before = runtime_.build_ms();
    announce(request, "shading");
    Image image = request.recycle ? std::move(*request.recycle) : Image{};
    image.format = request.format;
    ShadeStats stats = shader_.shade(gbuffer, inputs, image, coverage);
    report.shade_ms = stats.total_ms - (runtime_.build_ms() - build_before);
    report.kernel_ms = stats.kernel_ms;
    report.pixels_covered = stats.pixels_covered;
    report.pixels_invalid = stats.pixels_invalid;
    report.variant = stats.variant;
    if (request.reference) {
        announce(request, "reference");
        const auto ref_start = Clock::now();
        Image floats;
        floats.format = PixelFormat::Float;
        if (request.format == PixelFormat::Float)
            floats = image;
        else
            shader_.shade(gbuffer, inputs, floats, coverage);
        ReferenceImage ref = reference_shade_pixels(gbuffer, inputs);
        report.reference = compare_to_reference(floats, ref, gbuffer);
        report.reference_ms = ms_since(ref_start);
    }
    return image;
}

} // namespace clshade
