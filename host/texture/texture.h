// Textures: images loaded as OpenGL RGBA textures and the scene's materials bound to them.
// Sampling them on the host is host/texture/sampling.h; texture coordinates generated for
// meshes without any, host/texture/uv_generation.h.
//
// Loading: any format OpenImageIO reads (PNG, JPEG, TIFF, EXR, ...), first subimage.
// 8-bit channels map to value / 255 and 16-bit ones to value / 65535, no gamma (as an
// OpenGL RGBA8 texture); float images keep their values. Grey expands to (L, L, L, 1),
// grey + alpha to (L, L, L, A), RGB to (R, G, B, 1), as OpenGL does with luminance and RGB
// images. Rows are stored bottom row first, so UV (0, 0) is the image's bottom-left.
//
// Sampling, modes and multitexturing are documented in kernels/texture_sampling.h; the
// material fields in host/scene/scene.h (Material).
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "host/common/aligned.h"
#include "host/scene/scene.h"
#include "kernels/surface_mapping.h"
#include "kernels/texture_sampling.h"

namespace clshade {

static_assert(sizeof(ClsTextureBinding) == 16, "ClsTextureBinding must match the OpenCL layout");
static_assert(sizeof(ClsMaterialTextures) == 48, "ClsMaterialTextures must match the OpenCL layout");
static_assert(sizeof(ClsMaterialMapping) == 64, "ClsMaterialMapping must match the OpenCL layout");

// The largest image side clshade takes (OpenGL's GL_MAX_TEXTURE_SIZE on common GPUs), and
// the most texels of all a scene's images together (4 GiB of float texels).
inline constexpr int kMaxTextureSide = 16384;
inline constexpr size_t kMaxSceneTexels = size_t(1) << 28;

// One image as an RGBA texture; texel (x, y) is number y * width + x, row 0 at the bottom
// (v = 0). An image read from an 8-bit file keeps its bytes, in rgba8 (R in the lowest byte,
// 4 bytes a texel); any other has float RGBA in rgba (4 floats a texel). eight_bit: every
// value is a byte / 255, so the image can be stored as RGBA8 without loss; such an image may
// give its texels in either form (images made in memory use rgba).
struct TextureImage {
    int width = 0, height = 0;
    std::vector<float> rgba;
    std::vector<uint32_t> rgba8;
    bool eight_bit = false;

    // Channel c (0 to 3) of texel i, as the kernels read it: a byte of rgba8 is byte / 255.
    float value(size_t i, int c) const
    {
        return rgba8.empty() ? rgba[4 * i + c] : static_cast<float>((rgba8[i] >> (8 * c)) & 0xFF) / 255.0f;
    }
};

// Loads `file` as a texture. `who` names its user for messages, e.g.
// `scene.json: materials[0] "brick".base_map`. Throws InputError naming `who` and the file
// for a missing, empty, unreadable, zero-sized or too large image, or non-finite texels.
TextureImage load_texture(const std::filesystem::path& file, const std::string& who);

// Every texture of a scene as the kernels, the reference and the rasterizer see it: all
// images back to back in one texel buffer, and per material what it samples. The buffer
// is packed RGBA8 when every image is 8-bit (4 bytes a texel: a quarter of the memory
// traffic of floats, and the kernel variant CLS_TEX_RGBA8), else float RGBA.
struct SceneTextures {
    explicit SceneTextures(bool packed_rgba8) : rgba8(packed_rgba8) {}

    bool rgba8;                                 // texels8 holds the images, else texels
    AlignedVector<uint32_t> texels8;            // one per texel, R in the lowest byte
    AlignedVector<float> texels;                // four per texel
    std::vector<ClsMaterialTextures> materials; // one per scene material
    std::vector<ClsTextureBinding> masks;       // one per material; flags 0 without a mask
    std::vector<double> mask_thresholds;        // one per material
    std::vector<uint8_t> mask_inverts;          // one per material: 1 discards below the threshold
    bool any_texture = false; // some material has a base_map (the kernels sample)
    bool any_second = false;  // some material has a second_map
    bool any_mask = false;    // some material has a mask_map (the rasterizer tests)
    // Surface mapping (kernels/surface_mapping.h): one record per material, and which
    // techniques the materials use (bit 1 << CLS_MAPPING_*), and whether a mapped material
    // samples a normal map (mapping "normal", or a height technique with a normal_map).
    std::vector<ClsMaterialMapping> mappings;
    uint32_t techniques = 0;
    bool any_normal_map = false;
    std::vector<std::filesystem::path> files; // the images loaded, in texel buffer order
    size_t from_cache = 0; // of those, how many the texture cache gave (host/texture/texture_cache.h)

    // Appends an image's texels (an RGBA8 buffer takes only eight_bit images); returns its
    // binding with CLS_TEX_PRESENT set (wrap and filter flags are the caller's). Throws
    // InputError past kMaxSceneTexels.
    ClsTextureBinding add(const TextureImage& image, const std::string& who = "texture");

    // The texel buffer for the sampling code, and its size in bytes.
    ClsTexelStore store() const;
    size_t bytes() const;
};

// Loads the images of the scene's materials (each file once, decoded on every core, through
// the texture cache: host/texture/texture_cache.h) and binds them. Returns null when no
// material has a map. Throws InputError (see load_texture).
std::shared_ptr<const SceneTextures> load_scene_textures(const Scene& scene);

// Binds already loaded images to the scene's materials without reading files: `images`
// maps each path a material names to its image (for tests and generated textures).
std::shared_ptr<const SceneTextures> bind_scene_textures(
    const Scene& scene, const std::vector<std::pair<std::filesystem::path, TextureImage>>& images);

// Whether the kernels sample base maps (some material has a base_map).
inline bool kernel_samples_textures(const SceneTextures* textures)
{
    return textures != nullptr && textures->any_texture;
}

// Whether the per-pixel kernel maps surfaces (some material has a mapping): it then takes
// the texture arguments, the G-buffer's tangent planes and the materials' mappings.
inline bool kernel_maps_surfaces(const SceneTextures* textures)
{
    return textures != nullptr && textures->techniques != 0;
}

} // namespace clshade
