// The per-vertex (Gouraud) and compare modes of Renderer::render (host/render/renderer.h): the
// vertex kernel and the interpolation on a G-buffer rasterized with barycentrics, and in
// compare mode the difference against the per-pixel image of the same G-buffer.
#include <chrono>
#include <deque>

#include <nlohmann/json.hpp>

#include "host/common/timing.h"
#include "host/texture/uv_generation.h"
#include "host/common/errors.h"
#include "host/image/image_diff.h"
#include "host/reference/reference.h"
#include "host/mesh/material_split.h"
#include "host/render/renderer.h"
#include "host/texture/texture.h"
#include "host/shade/vertex_shader.h"

namespace clshade {
namespace {

// The objects' vertices as they were rasterized: generated texture coordinates may split
// vertices, and so do per-face materials (one material a vertex), so take the same mesh
// the geometry did (kept in `storage` when generated or split). An object with per-face
// materials is one VertexObject per usemtl name: its group of split vertices.
std::vector<VertexObject> vertex_objects(Renderer& renderer, const Scene& scene, const Geometry& geo,
                                         std::deque<Mesh>& storage)
{
    std::vector<VertexObject> objects;
    for (size_t k = 0; k < scene.objects.size(); ++k) {
        const Object& o = scene.objects[k];
        const Mesh& m = mesh_with_uvs(renderer.mesh(o.mesh), scene, k, &storage.emplace_back());
        if (!splits_vertices(scene, k, m)) {
            objects.push_back({&m, geo.object_to_space[k], static_cast<uint32_t>(o.material),
                               geo.object_first_vertex[k]});
            continue;
        }
        std::vector<uint32_t> group_first;
        const Mesh split = split_vertices_by_material(m, group_first);
        const std::vector<uint32_t> of_name = usemtl_materials(o, split);
        for (size_t n = 0; n + 1 < group_first.size(); ++n) {
            if (group_first[n] == group_first[n + 1])
                continue; // a name without faces
            Mesh& group = storage.emplace_back(); // the vertex shader reads positions and normals
            group.positions.assign(split.positions.begin() + group_first[n], split.positions.begin() + group_first[n + 1]);
            group.normals.assign(split.normals.begin() + group_first[n], split.normals.begin() + group_first[n + 1]);
            objects.push_back({&group, geo.object_to_space[k], of_name[n], geo.object_first_vertex[k] + group_first[n]});
        }
    }
    return objects;
}

} // namespace

Image Renderer::shade_vertex_path(const GBuffer& gbuffer, const Geometry& geo, const Scene& scene,
                                  const ShadingInputs& inputs, const RenderRequest& request,
                                  RenderReport& report, double raster_ms)
{
    const auto start = Clock::now();
    const double build_before = runtime_.build_ms();
    std::deque<Mesh> storage;
    const std::vector<VertexObject> objects = vertex_objects(*this, scene, geo, storage);
    VertexColours colours;
    const VertexShadeStats vs = vertex_shader_.shade_vertices(objects, inputs, colours);
    const double vertex_build_ms = runtime_.build_ms() - build_before;
    Image image;
    image.format = request.format;
    const double interp_build_before = runtime_.build_ms();
    const InterpolateStats is =
        vertex_shader_.interpolate(gbuffer, geo.mesh, colours, inputs, image, request.interpolator);
    const double interp_build_ms = runtime_.build_ms() - interp_build_before;

    report.mode = ShadingMode::Vertex;
    report.shade_ms = ms_since(start) - (runtime_.build_ms() - build_before);
    report.kernel_ms = vs.kernel_ms + is.kernel_ms;
    report.pixels_covered = is.pixels_covered;
    report.pixels_invalid = 0;
    report.variant = vs.variant;
    VertexPathReport v;
    v.vertices = vs.vertices;
    v.raster_ms = raster_ms;
    v.vertex_prepare_ms = vs.prepare_ms;
    v.vertex_kernel_ms = vs.kernel_ms;
    v.vertex_ms = vs.total_ms - vertex_build_ms;
    v.interpolate_ms = is.total_ms - interp_build_ms;
    v.interpolator = is.where;
    v.shade_ms = report.shade_ms;
    v.total_ms = raster_ms + report.shade_ms;
    report.vertex = v;

    if (request.reference) {
        const auto ref_start = Clock::now();
        Image floats;
        floats.format = PixelFormat::Float;
        if (request.format == PixelFormat::Float)
            floats = image;
        else
            vertex_shader_.interpolate(gbuffer, geo.mesh, colours, inputs, floats, request.interpolator);
        const ReferenceVertexColours ref_colours = reference_shade_vertices(objects, inputs);
        const ReferenceImage ref = reference_interpolate(gbuffer, geo.mesh, ref_colours, inputs);
        report.reference = compare_to_reference(floats, ref, gbuffer);
        report.reference_ms = ms_since(ref_start);
    }
    return image;
}

void Renderer::compare_paths(const GBuffer& gbuffer, const Geometry& geo, const Scene& scene,
                             const ShadingInputs& inputs, const RenderRequest& request, const Image& pixel,
                             RenderReport& report, CompareImages& out)
{
    // The per-pixel figures stay the report's own; the vertex path reports into a copy.
    RenderReport vertex_report = report;
    vertex_report.reference.reset();
    const double build_before = runtime_.build_ms();
    out.vertex = shade_vertex_path(gbuffer, geo, scene, inputs, request, vertex_report, report.raster_ms);
    report.kernel_build_ms += runtime_.build_ms() - build_before;

    // The difference of the float colours as displayed: the per-pixel image once more in
    // float when the output is RGBA8 (the figures must not depend on the output format).
    const auto diff_start = Clock::now();
    Image pixel_f, vertex_f;
    pixel_f.format = vertex_f.format = PixelFormat::Float;
    if (request.format == PixelFormat::Float) {
        pixel_f = pixel;
        vertex_f = out.vertex;
    } else {
        shader_.shade(gbuffer, inputs, pixel_f);
        VertexColours colours; // recomputed: cheap next to the per-pixel pass above
        std::deque<Mesh> storage;
        const std::vector<VertexObject> objects = vertex_objects(*this, scene, geo, storage);
        vertex_shader_.shade_vertices(objects, inputs, colours);
        vertex_shader_.interpolate(gbuffer, geo.mesh, colours, inputs, vertex_f, request.interpolator);
    }
    const ImageDiff diff = diff_images(pixel_f, vertex_f, gbuffer);
    out.diff = diff_heatmap(diff);

    CompareReport c;
    c.diff = diff;
    c.pixel_raster_ms = report.raster_ms;
    c.pixel_shade_ms = report.shade_ms;
    c.pixel_kernel_ms = report.kernel_ms;
    c.vertex = *vertex_report.vertex;
    c.diff_ms = ms_since(diff_start);
    c.vertex_reference = vertex_report.reference;
    report.mode = ShadingMode::Compare;
    report.vertex = vertex_report.vertex;
    report.compare = std::move(c);
}

} // namespace clshade
