// Per-vertex (Gouraud) shading: the lighting model evaluated at every vertex by the OpenCL
// kernel kernels/shade_vertices.cl, then interpolated perspective-correctly across each
// triangle for the pixels the rasterizer resolved to it (the G-buffer's triangle and
// barycentric planes), exactly as an OpenGL `smooth` varying is. Also the double-precision
// reference of both halves.
//
// The vertex colour is the lit part Ka*sum(La) + sum(att*(diffuse + specular)); the
// per-pixel half adds the material's Ke: colour = Ke + interpolated lit part. With a
// texture (the classic per-vertex GLSL shader with texture2D in the fragment shader),
// modulate mode gives Ke + interpolated lit part * T(uv) and replace mode T(uv), T sampled
// per pixel on the host (host/texture/texture.h, material_texture_colour).
#pragma once

#include "host/opencl/engine_layer.h"
#include "host/texture/sampling.h"

#include <cstdint>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "host/common/aligned.h"
#include "host/gbuffer/gbuffer.h"
#include "host/image/image.h"
#include "host/mesh/mesh.h"
#include "host/opencl/opencl_runtime.h"
#include "host/raster/rasterizer.h"
#include "host/reference/reference.h"
#include "host/shade/pixel_shader.h"

namespace clshade {

// One object's vertices, lit by the vertex kernel.
struct VertexObject {
    const Mesh* mesh = nullptr; // object-space positions and normals; not owned
    glm::dmat4 to_space{1};     // object -> shading space: model-view (view space) or model (world)
    uint32_t material = 0;      // index into ShadingInputs::materials
    uint32_t first_vertex = 0;  // where its vertices start in the rasterized mesh (Geometry)
};

// ClsVertexObject, the vertex kernel's record of one object: kernels/layout.h.
static_assert(sizeof(ClsVertexObject) == 112, "ClsVertexObject must match the OpenCL layout");

// The lit part of every vertex (no Ke), indexed like the rasterized mesh's vertices, as
// four float planes.
struct VertexColours {
    size_t count = 0;
    AlignedVector<float> r, g, b, a;
};

// Where interpolation runs: the host loop (both cores) or the small OpenCL kernel
// interpolate_colours (one pixel per work-item; PoCL vectorises it 8 wide). The host is the
// default: on the bunny at 1920x1080 (478k covered pixels) one interpolation cost 9.0 ms of
// process CPU time on the host against 13.1 ms with the kernel (its launch, the chunk list
// and the background fill included), on a shared 2-core machine; the wall times followed,
// within the machine's noise. The gathers of the three vertex colours, not arithmetic,
// bound both.
enum class Interpolator { Host, Kernel };

struct VertexShadeStats {
    size_t vertices = 0;
    size_t chunks = 0;         // 16-vertex chunks the kernel lit
    std::string variant;       // build options of the vertex kernel
    double prepare_ms = 0;     // host: packing the object-space planes, chunk list
    double kernel_ms = 0;      // device time of shade_vertices
    double total_ms = 0;       // wall time of the whole call
};

struct InterpolateStats {
    size_t pixels_covered = 0;
    Interpolator where = Interpolator::Host;
    double kernel_ms = 0; // device time when the kernel interpolates
    double total_ms = 0;  // wall time, including the background fill
};

class VertexShader {
public:
    explicit VertexShader(OpenClRuntime& runtime) : runtime_(runtime) {}

    // Lights every vertex of `objects` (which must cover the rasterized mesh's vertices
    // without gaps, in order of first_vertex) with the scene's lights into `out`. Lights
    // use their effective ranges (light_cutoff), as the per-pixel kernel does.
    VertexShadeStats shade_vertices(const std::vector<VertexObject>& objects,
                                    const ShadingInputs& inputs, VertexColours& out);

    // Interpolates `colours` over the pixels of `gbuffer` (allocated with barycentrics and
    // rasterized from `mesh`) into `out` (resized; RGBA8 or float per out.format):
    // colour = Ke[material] + (b0*c0 + b1*c1 + b2*c2) * T. Uncovered pixels get the
    // background. Textured scenes always interpolate on the host.
    InterpolateStats interpolate(const GBuffer& gbuffer, const RasterMesh& mesh,
                                 const VertexColours& colours, const ShadingInputs& inputs,
                                 Image& out, Interpolator where = Interpolator::Host);

private:
    // The two ways of interpolate(): returns the covered pixels / fills stats.
    size_t interpolate_on_host(const GBuffer& g, const RasterMesh& mesh, const VertexColours& colours,
                               const ShadingInputs& inputs, const SceneTextures* textures, Image& out);
    void interpolate_in_kernel(const GBuffer& g, const RasterMesh& mesh, const VertexColours& colours,
                               const ShadingInputs& inputs, Image& out, InterpolateStats& stats);

    OpenClRuntime& runtime_;
    std::vector<uint32_t> chunk_first_, chunk_object_, pixel_chunks_;
    AlignedVector<float> planes_[6];
    std::vector<float> interleaved_; // host interpolation: RGBA per vertex
};

// The double-precision reference of the vertex colours: reference_shade_point at every
// vertex with the position and normal carried into the shading space in double, less Ke:
// the lit part, as VertexColours. Indexed like the rasterized mesh.
struct ReferenceVertexColours {
    std::vector<double> r, g, b, a;
};
ReferenceVertexColours reference_shade_vertices(const std::vector<VertexObject>& objects,
                                                const ShadingInputs& inputs);

// The same interpolation as VertexShader::interpolate, in double, with the G-buffer's
// barycentrics: the reference image of the per-vertex path.
ReferenceImage reference_interpolate(const GBuffer& gbuffer, const RasterMesh& mesh,
                                     const ReferenceVertexColours& colours,
                                     const ShadingInputs& inputs);

// Converts a 4x4 object -> space matrix into the kernel's record (matrix and normal matrix
// transpose(inverse(mat3(m))), both rounded to float).
ClsVertexObject make_vertex_object(const glm::dmat4& to_space, uint32_t first_vertex,
                                   uint32_t vertex_count, uint32_t material);

} // namespace clshade
