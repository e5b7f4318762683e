// The scene file: what a user writes (JSON), parsed strictly into plain structs.
//
// Every field has a documented default (README, "Scene file"); unknown keys are errors.
// Parsing checks each value where it is read and throws InputError naming the file, the
// field (a JSON path such as lights[0].attenuation), the value and what was expected.
#pragma once

#include <filesystem>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <glm/glm.hpp>
#include <nlohmann/json_fwd.hpp>

#include "host/scene/warnings.h"

namespace clshade {

struct ImageSettings {
    int width = 1280;
    int height = 720;
    glm::dvec4 background{0, 0, 0, 1};
};

// gluLookAt(eye, target, up) followed by gluPerspective(fovy_deg, width/height, near, far).
struct Camera {
    glm::dvec3 eye{0, 0, 3};
    glm::dvec3 target{0, 0, 0};
    glm::dvec3 up{0, 1, 0};
    double fovy_deg = 45;
    double near_plane = 0.1;
    double far_plane = 100;
};

enum class Space { View, World };

struct Light {
    glm::dvec4 position{0, 0, 1, 0}; // w = 1 point light, w = 0 directional (towards the light)
    Space space = Space::View;
    glm::dvec4 ambient{0, 0, 0, 1};
    glm::dvec4 diffuse{1, 1, 1, 1};
    glm::dvec4 specular{1, 1, 1, 1};
    glm::dvec3 attenuation{1, 0, 0}; // kc, kl, kq
    double range = std::numeric_limits<double>::infinity();
};

enum class WrapMode { Repeat, Clamp };
enum class FilterMode { Linear, Nearest };
enum class TextureMode { Modulate, Replace };
enum class CombineMode { Multiply, Add };
// Where texture coordinates come from: the mesh file, or generated on the host from the
// object-space position (see host/texture/texture.h, generate_uvs).
enum class UvMapping { Mesh, Spherical, Planar };
// Surface mapping (kernels/surface_mapping.md, docs/surface-mapping.md): which technique
// perturbs the normal or shifts the texture coordinates of a pixel.
enum class SurfaceMapping { None, Normal, Bump, Parallax, Occlusion, Relief };

struct Material {
    std::string name = "default";
    glm::dvec4 ke{0, 0, 0, 1};
    glm::dvec4 ka{0.2, 0.2, 0.2, 0};
    glm::dvec4 kd{0.8, 0.8, 0.8, 0};
    glm::dvec4 ks{0.5, 0.5, 0.5, 0};
    double shininess = 32;

    // Textures (host/texture/texture.h). Paths are resolved against the scene file's folder;
    // empty means none. modulate: colour = Ke + (ambient + diffuse + specular) * T,
    // replace: colour = T (unlit), where T = base, or base * second / base + second.
    // The mask discards fragments where texture2D(mask_map, uv).r >= mask_threshold.
    std::filesystem::path base_map, second_map, mask_map;
    CombineMode combine = CombineMode::Multiply; // how second_map joins base_map
    double mask_threshold = 0.6;
    TextureMode texture_mode = TextureMode::Modulate;
    WrapMode wrap = WrapMode::Repeat;     // for every map of the material
    FilterMode filter = FilterMode::Linear;
    UvMapping uv = UvMapping::Mesh;
    // MTL materials (host/scene/mtl.h). mask_invert turns the mask test around: discard
    // where mask.r < mask_threshold (MTL's map_d is opacity, 1 = opaque).
    bool mask_invert = false;
    // Surface mapping, per pixel (kernels/surface_mapping.h). normal_map: tangent space
    // normals (MTL norm), normal_flip_y for DirectX's convention ("-y"); height_map: height
    // in the red channel, 1 = top (MTL map_bump / bump). bump_multiplier scales the
    // height's gradient in bump (MTL -bm); height_scale is the height field's depth in uv
    // units, layers and refinement the search steps of occlusion and relief.
    // displacement_map (MTL map_Disp) is kept; nothing samples it.
    std::filesystem::path normal_map, height_map, displacement_map;
    SurfaceMapping mapping = SurfaceMapping::None;
    bool normal_flip_y = false;
    double bump_multiplier = 1;
    double height_scale = 0.05;
    int layers = 32;
    int refinement = 5;
    // Where the material came from: the MTL file (absolute) and its name there; empty for
    // a material of the scene file alone.
    std::filesystem::path from_mtl;
    std::string mtl_name;

    bool has_texture() const { return !base_map.empty(); } // the kernels sample it
    bool has_mask() const { return !mask_map.empty(); }    // the rasterizer tests it
    bool uses_mapping() const { return mapping != SurfaceMapping::None; } // needs tangents
    bool uses_uvs() const { return has_texture() || has_mask() || uses_mapping(); }
};

struct Transform {
    glm::dvec3 translate{0, 0, 0};
    glm::dvec3 rotate_axis{0, 1, 0};
    double rotate_deg = 0;
    glm::dvec3 scale{1, 1, 1};
};

struct Object {
    std::filesystem::path mesh; // absolute, or relative to the working directory
    int material = 0;           // index into Scene::materials
    // Per-face materials of an OBJ with mtllib and usemtl (host/scene/mtl.h): each usemtl
    // name to its index in Scene::materials. Empty: every face takes `material`, which
    // the faces before the first usemtl take too.
    std::map<std::string, int> face_materials;
    Transform transform;
    bool cull_back = false;
};

enum class ShadingMode { Pixel, Vertex, Compare };
enum class Precision { Precise, Fast, Double };
enum class PowerFormula { Stable, Naive };

struct ShadingSettings {
    Space space = Space::View;
    ShadingMode mode = ShadingMode::Pixel;
    Precision precision = Precision::Precise;
    PowerFormula power = PowerFormula::Stable;
};

struct Scene {
    std::filesystem::path file; // the scene file, for messages
    ImageSettings image;
    std::optional<Camera> camera; // absent: frame the objects' bounding sphere
    std::vector<Light> lights;
    std::vector<Material> materials;
    std::vector<Object> objects;
    ShadingSettings shading;
    double light_cutoff = 0; // skip a light where its contribution cannot exceed this
    // What the scene's MTL and OBJ files ask for that clshade goes without
    // (host/scene/warnings.h); the command reports them, or refuses them with --strict.
    Warnings warnings;
};

// Whether object `object`'s material, or one of its per-face materials, uses surface
// mapping (its mesh then needs tangents, host/mesh/tangents.h).
bool object_uses_mapping(const Scene& scene, size_t object);
// Whether some object of the scene does.
bool scene_uses_mapping(const Scene& scene);

// The scene file's name of a mapping technique ("none", "normal", "bump", ...).
const char* mapping_name(SurfaceMapping mapping);

// Parses JSON text; malformed text and numbers out of the range of a double throw
// InputError naming `where` (a file name, or a file and line) and the field.
nlohmann::json parse_json_text(const std::string& text, const std::string& where);

// What a scene is read for: a render needs objects; `shade` (a G-buffer shaded with the
// scene's lights and materials) does not.
enum class SceneUse { Render, Shade };

// Reads a scene file's JSON document (not yet validated). Throws InputError for a missing
// or unreadable file, malformed JSON and keys given twice.
nlohmann::json read_scene_document(const std::filesystem::path& file);

// Reads and validates a scene file. Relative mesh paths resolve against its folder.
Scene load_scene(const std::filesystem::path& file, SceneUse use = SceneUse::Render);

// Validates a parsed scene document; `file` names it in messages, `base_dir` resolves
// relative paths.
Scene parse_scene(const nlohmann::json& document, const std::filesystem::path& file,
                  const std::filesystem::path& base_dir, SceneUse use = SceneUse::Render);

// The lights of a scene that gives none, as its "lights" field would give them: one white
// directional light from above right, behind the viewer.
const nlohmann::json& default_lights_document();

// The camera that frames a bounding sphere: looks at its centre down -Z from far enough
// that the sphere fits the vertical and horizontal fields of view of `aspect`.
Camera frame_bounding_sphere(const glm::dvec3& centre, double radius, double aspect);

// The largest image side clshade accepts, and the largest pixel count.
inline constexpr int kMaxImageSide = 32768;
inline constexpr long long kMaxImagePixels = 16384LL * 16384LL;

// Parses "WxH" (as --size takes it) into width and height; throws InputError.
void parse_size(const std::string& text, int& width, int& height);

} // namespace clshade
