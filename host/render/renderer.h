// The render pipeline that `clshade render`, `shade` and `batch` share: scene -> meshes ->
// G-buffer (host rasterizer) -> shading (OpenCL) -> image, with timings and, on request,
// the error against the double-precision reference.
#pragma once

#include "host/opencl/engine_layer.h"

#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "host/common/output_files.h"

#include "host/gbuffer/gbuffer.h"
#include "host/image/image.h"
#include "host/image/image_diff.h"
#include "host/mesh/mesh.h"
#include "host/opencl/opencl_runtime.h"
#include "host/raster/rasterizer.h"
#include "host/reference/reference.h"
#include "host/scene/scene.h"
#include "host/shade/pixel_shader.h"
#include "host/shade/vertex_shader.h"

namespace clshade {

// Per usemtl name of object `o`'s mesh `m` (m.material_names), its scene material: the
// object's face_materials, or the object's material for the faces before the first
// usemtl and for names it does not bind.
std::vector<uint32_t> usemtl_materials(const Object& o, const Mesh& m);

// Whether object `object`'s vertices are split where its per-face materials meet
// (host/mesh/material_split.h): in the vertex and compare modes, for an OBJ whose usemtl
// names give its faces their materials.
bool splits_vertices(const Scene& scene, size_t object, const Mesh& m);

// The scene's geometry placed in the shading space, ready to rasterize.
struct Geometry {
    Camera camera;            // as given, or framing the objects
    glm::dmat4 view{1};       // world -> view
    glm::dmat4 to_clip{1};    // shading space -> clip space
    RasterMesh mesh;          // every object, in the shading space
    std::vector<uint32_t> object_first_vertex; // per object, into mesh.positions
    // Per object: object -> shading space (model-view; the model matrix in world space).
    std::vector<glm::dmat4> object_to_space;
};

// The per-vertex path's figures (vertex and compare modes).
struct VertexPathReport {
    size_t vertices = 0;
    double raster_ms = 0;
    double vertex_prepare_ms = 0, vertex_kernel_ms = 0, vertex_ms = 0; // lighting the vertices
    double interpolate_ms = 0;
    Interpolator interpolator = Interpolator::Host;
    double shade_ms = 0, total_ms = 0;
};

// Compare mode: the difference of the two paths and both paths' times.
struct CompareReport {
    ImageDiff diff;
    double pixel_raster_ms = 0, pixel_shade_ms = 0, pixel_kernel_ms = 0;
    VertexPathReport vertex;
    double diff_ms = 0;
    std::optional<ErrorReport> vertex_reference; // the vertex path against its reference
};

// What a render did, for --stats; JSON only where it is written (to_json).
struct RenderReport {
    int width = 0, height = 0;
    size_t triangles = 0;
    size_t pixels_covered = 0;
    size_t pixels_invalid = 0;
    double load_ms = 0, raster_ms = 0, shade_ms = 0, reference_ms = 0, total_ms = 0;
    double kernel_ms = 0;       // device time of the shading kernel
    double kernel_build_ms = 0; // building kernel variants during this render (0 when cached)
    // What those builds were (host/opencl/driver_cache.h kernel_cache_state): reused, compiled,
    // driver_cache or built.
    std::string kernel_cache = "reused";
    double textures_ms = 0, meshes_ms = 0; // parts of load_ms (render only)
    size_t texture_files = 0, textures_from_cache = 0; // images the scene samples; of them, cached
    std::string device;
    std::string variant;
    std::string device_options; // what the device adds to the variant's build options
    std::optional<ErrorReport> reference; // with RenderRequest::reference
    ShadingMode mode = ShadingMode::Pixel;
    std::optional<VertexPathReport> vertex; // vertex and compare modes
    std::optional<CompareReport> compare;

    nlohmann::json to_json() const;
};

nlohmann::json to_json(const VertexPathReport& report);
nlohmann::json to_json(const CompareReport& report);

struct RenderRequest {
    bool reference = false;          // also evaluate the double reference and report the error
    PixelFormat format = PixelFormat::Rgba8;
    size_t max_memory = size_t(8) << 30; // refuse G-buffers larger than this
    std::filesystem::path gbuffer_out;   // when set, write the G-buffer as EXR
    Interpolator interpolator = Interpolator::Host; // per-vertex mode: where colours are blended
    // An image whose planes the per-pixel output may take over (moved from): a batch hands
    // back the images it has written, so that a frame costs no fresh pages.
    Image* recycle = nullptr;
    // Called as each stage of the render starts ("textures", "meshes", "rasterization",
    // "shading", "reference"), for progress shown to a user; may be empty.
    std::function<void(const char* stage)> on_stage;
};

// The extra images of compare mode: the Gouraud image (in the request's format) and the
// heat map of |per-pixel - per-vertex| with its legend (RGBA8).
struct CompareImages {
    Image vertex;
    Image diff;
};

// Where compare mode writes its extra images beside the output OUT: "<stem>.vertex.<ext>"
// (the Gouraud image, in OUT's format) and "<stem>.diff.png" (the heat map).
struct CompareOutputs {
    std::filesystem::path vertex, diff;
};
CompareOutputs compare_outputs(const std::filesystem::path& output);

// The temporaries of the images a render writes (host/common/output_files.h): OUT, and in
// compare mode its two extra images.
struct RenderImageFiles {
    std::filesystem::path image, vertex, diff; // vertex and diff empty unless comparing
};
// Claims OUT (given by `option`) and, when `comparing`, compare_outputs(OUT) in `outputs`.
RenderImageFiles claim_render_images(OutputFiles& outputs, const std::filesystem::path& output,
                                     const std::string& option, bool comparing);
// Writes `image` and, with files.vertex set, compare's two images into the claimed files;
// returns the encoding and writing times added up. Messages name the outputs as `outputs`
// describes them.
ImageWriteTimes write_render_images(const OutputFiles& outputs, const RenderImageFiles& files, const Image& image,
                                    const CompareImages* compare, Compression compression);

class Renderer {
public:
    explicit Renderer(int device = -1);

    OpenClRuntime& runtime() { return runtime_; }

    // The mesh of a file, loaded once and kept for later renders.
    const Mesh& mesh(const std::filesystem::path& file);
    // Keeps a mesh loaded elsewhere (e.g. while this renderer's device opened) as `file`'s.
    void adopt_mesh(const std::filesystem::path& file, Mesh mesh) { meshes_.emplace(file, std::move(mesh)); }

    // Places the scene's objects in its shading space and resolves the camera.
    Geometry geometry(const Scene& scene);

    // Rasterizes, shades and returns the image (not yet written), per scene.shading.mode:
    // pixel: per-pixel shading; vertex: the Gouraud image; compare: the per-pixel image,
    // with the Gouraud image and the heat map in *compare (dropped when compare is null;
    // report.compare holds the figures either way).
    Image render(const Scene& scene, const RenderRequest& request, RenderReport& report,
                 CompareImages* compare = nullptr);

    // Shades an existing G-buffer with the scene's lights and materials.
    Image shade(const GBuffer& gbuffer, const Scene& scene, const RenderRequest& request,
                RenderReport& report);

    // Shades per pixel a G-buffer that was rasterized from `scene`'s geometry (image size,
    // camera, objects, shading space; `view` is that Geometry's view matrix; `coverage`
    // the rasterizer's coverage index) with `scene`'s lights and materials: the second
    // half of a pixel-mode render(). For batches, which rasterize each geometry once and
    // shade it for many lighting and material variations.
    Image shade_rasterized(const GBuffer& gbuffer, const CoverageIndex& coverage, const glm::dmat4& view,
                           const Scene& scene, const RenderRequest& request, RenderReport& report);

    // Bounds the memory of the meshes loaded from now on (load_mesh's max_bytes).
    void set_max_memory(size_t bytes) { mesh_max_bytes_ = bytes; }
    // The mesh cache: how many meshes it holds; forget_meshes empties it.
    size_t cached_meshes() const { return meshes_.size(); }
    void forget_meshes() { meshes_.clear(); }

private:
    // `coverage` may be null (shade() then indexes the G-buffer itself).
    // shade() and shade_rasterized(): a G-buffer in the space `view` maps the scene's
    // world into, shaded with the scene's lights and materials, with the report filled in.
    Image shade_in_space(const GBuffer& gbuffer, const CoverageIndex* coverage, const glm::dmat4& view,
                         const Scene& scene, const RenderRequest& request, RenderReport& report);
    Image shade_gbuffer(const GBuffer& gbuffer, const CoverageIndex* coverage, const ShadingInputs& inputs,
                        const RenderRequest& request, RenderReport& report);
    // The per-vertex path on a G-buffer rasterized with barycentrics, and compare mode's
    // second half (host/vertex_render.cpp).
    Image shade_vertex_path(const GBuffer& gbuffer, const Geometry& geometry, const Scene& scene,
                            const ShadingInputs& inputs, const RenderRequest& request,
                            RenderReport& report, double raster_ms);
    void compare_paths(const GBuffer& gbuffer, const Geometry& geometry, const Scene& scene,
                       const ShadingInputs& inputs, const RenderRequest& request, const Image& pixel,
                       RenderReport& report, CompareImages& out);

    OpenClRuntime runtime_;
    PixelShader shader_;
    VertexShader vertex_shader_;
    std::map<std::filesystem::path, Mesh> meshes_;
    // The last render's G-buffer and its coverage index, reused by the next at the same
    // size (render() rasterizes into them).
    GBuffer gbuffer_;
    CoverageIndex coverage_;
    size_t mesh_max_bytes_ = SIZE_MAX;
};

} // namespace clshade
