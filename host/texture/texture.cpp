#include "host/texture/texture.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <functional>

#include "host/common/errors.h"
#include "host/common/parallel.h"
#include "host/image/oiio_module.h"
#include "host/image/rgba8.h"
#include "host/texture/texture_cache.h"

namespace clshade {
namespace {

// What a material's field is called in messages: `scene.json: materials[1] "brick".base_map`.
std::string material_field(const Scene& scene, size_t material, const char* field)
{
    return scene.file.string() + ": materials[" + std::to_string(material) + "] \"" +
           scene.materials[material].name + "\"." + field;
}

// The path of a map a material does not sample.
const std::filesystem::path kNoMap;

// A material's surface mapping as the kernels read it; `bind` gives a map's binding
// (flags 0 for an empty path). The maps of an unmapped material are not bound.
template <typename Bind>
ClsMaterialMapping material_mapping(const Material& m, const Bind& bind)
{
    ClsMaterialMapping r{};
    r.normal = bind(m.uses_mapping() ? m.normal_map : kNoMap);
    r.height = bind(m.uses_mapping() ? m.height_map : kNoMap);
    static const uint32_t technique[] = {CLS_MAPPING_NONE,     CLS_MAPPING_NORMAL,    CLS_MAPPING_BUMP,
                                         CLS_MAPPING_PARALLAX, CLS_MAPPING_OCCLUSION, CLS_MAPPING_RELIEF};
    r.technique = technique[static_cast<int>(m.mapping)];
    r.flags = m.normal_flip_y ? CLS_MAPPING_FLIP_Y : 0u;
    r.layers = static_cast<uint32_t>(m.layers);
    r.refinement = static_cast<uint32_t>(m.refinement);
    r.bump_multiplier = static_cast<float>(m.bump_multiplier);
    r.height_scale = static_cast<float>(m.height_scale);
    return r;
}

using ImageSource = std::function<TextureImage(const std::filesystem::path&, const std::string&)>;

// Binds the scene's materials to their images, asking `source` for each file once. All
// images are loaded first: the buffer is RGBA8 only when every one of them is 8-bit.
std::shared_ptr<SceneTextures> bind_textures(const Scene& scene, const ImageSource& source)
{
    bool any = false;
    for (const Material& m : scene.materials)
        any = any || m.uses_uvs();
    if (!any)
        return nullptr;
    struct Loaded {
        std::filesystem::path file;
        std::string who;
        TextureImage image;
    };
    std::vector<Loaded> images;
    auto index_of = [&](const std::filesystem::path& file) {
        for (size_t k = 0; k < images.size(); ++k)
            if (images[k].file == file)
                return k;
        return images.size();
    };
    for (size_t i = 0; i < scene.materials.size(); ++i) {
        const Material& m = scene.materials[i];
        const std::pair<const std::filesystem::path*, const char*> maps[] = {
            {&m.base_map, "base_map"}, {&m.second_map, "second_map"}, {&m.mask_map, "mask_map"},
            {m.uses_mapping() ? &m.normal_map : &kNoMap, "normal_map"},
            {m.uses_mapping() ? &m.height_map : &kNoMap, "height_map"}};
        for (const auto& [file, field] : maps)
            if (!file->empty() && index_of(*file) == images.size())
                images.push_back({*file, material_field(scene, i, field), {}});
    }
    // Each file once, decoded on every core (decoding is most of a textured scene's wait); a
    // bad file is reported as the first in the materials' order, whatever the timing.
    for_each_in_parallel(images.size(), [&](size_t k) { images[k].image = source(images[k].file, images[k].who); });
    bool eight_bit = true;
    for (const Loaded& l : images)
        eight_bit = eight_bit && l.image.eight_bit;
    auto t = std::make_shared<SceneTextures>(eight_bit);
    size_t texels = 0; // the buffer is sized once: growing it would copy every image placed
    for (const Loaded& l : images)
        texels += static_cast<size_t>(l.image.width) * l.image.height;
    if (texels <= kMaxSceneTexels)
        eight_bit ? t->texels8.reserve(texels) : t->texels.reserve(texels * 4);
    std::vector<ClsTextureBinding> placed;
    for (Loaded& l : images) {
        placed.push_back(t->add(l.image, l.who));
        t->files.push_back(l.file);
        l.image = TextureImage{}; // its texels are in the buffer now
    }
    for (size_t i = 0; i < scene.materials.size(); ++i) {
        const Material& m = scene.materials[i];
        const uint32_t sampler = (m.wrap == WrapMode::Clamp ? CLS_TEX_CLAMP : 0u) |
                                 (m.filter == FilterMode::Nearest ? CLS_TEX_NEAREST : 0u);
        auto bind = [&](const std::filesystem::path& file) {
            if (file.empty())
                return ClsTextureBinding{0, 1, 1, 0}; // absent: white, and a safe 1x1 size
            ClsTextureBinding b = placed[index_of(file)];
            b.flags = CLS_TEX_PRESENT | sampler;
            return b;
        };
        ClsMaterialTextures mt{};
        mt.base = bind(m.base_map);
        mt.second = bind(m.second_map);
        mt.mode = (m.texture_mode == TextureMode::Replace ? CLS_TEX_REPLACE : 0u) |
                  (m.combine == CombineMode::Add && !m.second_map.empty() ? CLS_TEX_ADD : 0u);
        t->materials.push_back(mt);
        t->masks.push_back(bind(m.mask_map));
        t->mask_thresholds.push_back(m.mask_threshold);
        t->mask_inverts.push_back(m.mask_invert ? 1 : 0);
        t->any_texture = t->any_texture || m.has_texture();
        t->any_second = t->any_second || !m.second_map.empty();
        t->any_mask = t->any_mask || m.has_mask();
        t->mappings.push_back(material_mapping(m, bind));
        if (m.uses_mapping()) {
            t->techniques |= 1u << t->mappings.back().technique;
            t->any_normal_map = t->any_normal_map || (!m.normal_map.empty() && m.mapping != SurfaceMapping::Bump);
        }
    }
    // OpenCL buffers may not be empty.
    if (t->texels8.empty())
        t->texels8.push_back(0);
    if (t->texels.empty())
        t->texels.assign(4, 0.0f);
    return t;
}

} // namespace

TextureImage load_texture(const std::filesystem::path& file, const std::string& who)
{
    const std::string name = file.string();
    const char* expected = "expected an image file (PNG, JPEG, TIFF or EXR)";
    std::error_code ec;
    if (!std::filesystem::exists(file, ec))
        throw input_error(who, ": \"", name, "\": no such file, ", expected);
    if (!std::filesystem::is_regular_file(file, ec))
        throw input_error(who, ": \"", name, "\": not a regular file, ", expected);
    if (std::filesystem::file_size(file, ec) == 0 && !ec)
        throw input_error(who, ": \"", name, "\": the file is empty (0 bytes), ", expected);
    // Straight alpha, as stored (the module asks OpenImageIO not to premultiply PNG and
    // TIFF colours by alpha, which an OpenGL texture does not).
    const OiioModule& oiio = oiio_module(who + ": \"" + name + "\"");
    ImageFile file_pixels;
    const ImageReadResult read = oiio.read_image(name, ReadAs::Native, [&](const ImageFile& spec) {
        if (spec.width <= 0 || spec.height <= 0 || spec.channels <= 0)
            throw input_error(who, ": \"", name, "\": the image is ", spec.width, "x", spec.height,
                              " with ", spec.channels, " channels, expected a non-empty image");
        if (spec.width > kMaxTextureSide || spec.height > kMaxTextureSide)
            throw input_error(who, ": \"", name, "\": the image is ", spec.width, "x", spec.height,
                              ", expected at most ", kMaxTextureSide, " texels a side");
    }, file_pixels);
    if (read.status == ImageReadResult::OpenFailed)
        throw input_error(who, ": \"", name, "\": cannot read the image (",
                          read.error.empty() ? "unknown format" : read.error, "), ", expected);
    if (read.status == ImageReadResult::ReadFailed)
        throw input_error(who, ": \"", name, "\": cannot read the image: ", read.error);
    const int w = file_pixels.width, h = file_pixels.height, nc = file_pixels.channels;
    const size_t pixels = static_cast<size_t>(w) * h;
    TextureImage t;
    t.width = w;
    t.height = h;
    t.eight_bit = file_pixels.eight_bit;
    // OpenImageIO gives the top row first; texture row 0 is the bottom one. Grey, grey +
    // alpha and RGB expand as OpenGL does.
    const auto expand = [nc](const auto* p, auto one, auto* q) {
        const bool rgb = nc >= 3;
        q[0] = p[0];
        q[1] = rgb ? p[1] : p[0];
        q[2] = rgb ? p[2] : p[0];
        q[3] = nc == 2 ? p[1] : nc >= 4 ? p[3] : one;
    };
    if (t.eight_bit) {
        // The bytes as they are: an OpenGL RGBA8 texture reads byte / 255.
        t.rgba8.resize(pixels);
        for (int y = 0; y < h; ++y) {
            const uint8_t* row = &file_pixels.bytes[static_cast<size_t>(h - 1 - y) * w * nc];
            uint32_t* out = &t.rgba8[static_cast<size_t>(y) * w];
            for (int x = 0; x < w; ++x) {
                uint8_t q[4];
                expand(row + static_cast<size_t>(x) * nc, uint8_t(255), q);
                out[x] = q[0] | (uint32_t(q[1]) << 8) | (uint32_t(q[2]) << 16) | (uint32_t(q[3]) << 24);
            }
        }
        return t;
    }
    t.rgba.resize(pixels * 4);
    for (int y = 0; y < h; ++y) {
        const float* row = &file_pixels.floats[static_cast<size_t>(h - 1 - y) * w * nc];
        float* out = &t.rgba[static_cast<size_t>(y) * w * 4];
        for (int x = 0; x < w; ++x) {
            float* q = out + static_cast<size_t>(x) * 4;
            expand(row + static_cast<size_t>(x) * nc, 1.0f, q);
            for (int c = 0; c < 4; ++c)
                if (!std::isfinite(q[c]))
                    throw input_error(who, ": \"", name, "\": texel (", x, ", ", h - 1 - y,
                                      ") channel ", c, " is ", q[c], ", expected finite values");
        }
    }
    return t;
}

ClsTextureBinding SceneTextures::add(const TextureImage& image, const std::string& who)
{
    const size_t count = static_cast<size_t>(image.width) * image.height;
    CLS_CHECK(image.width > 0 && image.height > 0);
    CLS_CHECK(image.rgba8.empty() ? image.rgba.size() == count * 4 : image.eight_bit && image.rgba8.size() == count);
    CLS_CHECK(!rgba8 || image.eight_bit);
    const size_t first = rgba8 ? texels8.size() : texels.size() / 4;
    if (first + count > kMaxSceneTexels)
        throw input_error(who, ": the scene's textures would hold ", first + count,
                          " texels, expected at most ", kMaxSceneTexels);
    if (rgba8 && !image.rgba8.empty()) {
        texels8.insert(texels8.end(), image.rgba8.begin(), image.rgba8.end());
    } else if (rgba8) {
        texels8.reserve(first + count);
        for (size_t i = 0; i < count; ++i)
            texels8.push_back(pack_rgba8(&image.rgba[4 * i])); // exact: eight_bit texels are byte / 255
    } else if (!image.rgba8.empty()) {
        texels.reserve(texels.size() + count * 4);
        for (size_t i = 0; i < count; ++i)
            for (int c = 0; c < 4; ++c)
                texels.push_back(image.value(i, c));
    } else {
        texels.insert(texels.end(), image.rgba.begin(), image.rgba.end());
    }
    return ClsTextureBinding{static_cast<uint32_t>(first), static_cast<uint32_t>(image.width),
                             static_cast<uint32_t>(image.height), CLS_TEX_PRESENT};
}

ClsTexelStore SceneTextures::store() const
{
    return rgba8 ? ClsTexelStore{nullptr, texels8.data()} : ClsTexelStore{texels.data(), nullptr};
}

size_t SceneTextures::bytes() const
{
    return rgba8 ? texels8.size() * sizeof(uint32_t) : texels.size() * sizeof(float);
}

std::shared_ptr<const SceneTextures> load_scene_textures(const Scene& scene)
{
    const TextureCache cache;
    std::atomic<size_t> hits{0};
    std::shared_ptr<SceneTextures> t =
        bind_textures(scene, [&](const std::filesystem::path& file, const std::string& who) {
            bool hit = false;
            TextureImage image = load_texture_cached(file, who, cache, &hit);
            hits += hit ? 1 : 0;
            return image;
        });
    if (t)
        t->from_cache = hits.load();
    return t;
}

std::shared_ptr<const SceneTextures> bind_scene_textures(
    const Scene& scene, const std::vector<std::pair<std::filesystem::path, TextureImage>>& images)
{
    return bind_textures(scene, [&](const std::filesystem::path& file, const std::string& who) {
        for (const auto& [path, image] : images)
            if (path == file)
                return image;
        throw input_error(who, ": \"", file.string(), "\": no such image was given");
    });
}

} // namespace clshade
