// The render pipeline that `clshade render`, `shade` and `batch` share: scene -> meshes ->
// G-buffer (host rasterizer) -> shading (OpenCL) -> image, with timings and, on request,
// the error against the double-precision reference.
#pragma once

#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "host/gbuffer.h"
#include "host/image.h"
#include "host/mesh.h"
#include "host/opencl_runtime.h"
#include "host/rasterizer.h"
#include "host/scene.h"
#include "host/shading.h"

namespace clshade {

// The scene's geometry placed in the shading space, ready to rasterize.
struct Geometry {
    Camera camera;            // as given, or framing the objects
    glm::dmat4 view{1};       // world -> view
    glm::dmat4 to_clip{1};    // shading space -> clip space
    RasterMesh mesh;          // every object, in the shading space
    std::vector<uint32_t> object_first_vertex; // per object, into mesh.positions
};

// What a render did, for --stats.
struct RenderReport {
    int width = 0, height = 0;
    size_t triangles = 0;
    size_t pixels_covered = 0;
    size_t pixels_invalid = 0;
    double load_ms = 0, raster_ms = 0, shade_ms = 0, reference_ms = 0, total_ms = 0;
    double kernel_ms = 0;       // device time of the shading kernel
    double kernel_build_ms = 0; // building kernel variants during this render (0 when cached)
    std::string device;
    std::string variant;
    std::optional<nlohmann::json> reference; // max_abs, rmse, psnr_db, ...

    nlohmann::json to_json() const;
};

struct RenderRequest {
    bool reference = false;          // also evaluate the double reference and report the error
    PixelFormat format = PixelFormat::Rgba8;
    size_t max_memory = size_t(8) << 30; // refuse G-buffers larger than this
    std::filesystem::path gbuffer_out;   // when set, write the G-buffer as EXR
};

class Renderer {
public:
    explicit Renderer(int device = -1);

    OpenClRuntime& runtime() { return runtime_; }

    // The mesh of a file, loaded once and kept for later renders.
    const Mesh& mesh(const std::filesystem::path& file);

    // Places the scene's objects in its shading space and resolves the camera.
    Geometry geometry(const Scene& scene);

    // Rasterizes, shades and returns the image (not yet written).
    Image render(const Scene& scene, const RenderRequest& request, RenderReport& report);

    // Shades an existing G-buffer with the scene's lights and materials.
    Image shade(const GBuffer& gbuffer, const Scene& scene, const RenderRequest& request,
                RenderReport& report);

private:
    Image shade_gbuffer(const GBuffer& gbuffer, const ShadingInputs& inputs,
                        const RenderRequest& request, RenderReport& report);

    OpenClRuntime runtime_;
    PixelShader shader_;
    std::map<std::filesystem::path, Mesh> meshes_;
};

} // namespace clshade
