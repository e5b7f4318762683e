#include "host/scene/scene.h"

#include <cmath>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include <nlohmann/json.hpp>

#include "host/common/errors.h"
#include "host/scene/mtl.h"

namespace clshade {
namespace {

using nlohmann::json;

// Reads the fields of one JSON object, remembering which were read, so that whatever is
// left at the end is an unknown key. Messages read "FILE: FIELD: got VALUE, expected ...".
class ObjectReader {
public:
    ObjectReader(const json& value, std::string path, const std::filesystem::path& file)
        : value_(value), path_(std::move(path)), file_(file)
    {
        if (!value_.is_object())
            fail(path_, value_, "an object");
    }

    bool has(const char* key) const { return value_.contains(key); }

    const json* get(const char* key)
    {
        seen_.insert(key);
        auto it = value_.find(key);
        return it == value_.end() ? nullptr : &*it;
    }

    std::string field(const char* key) const { return path_.empty() ? key : path_ + "." + key; }

    double number(const char* key, double fallback, double min, double max)
    {
        const json* v = get(key);
        if (v == nullptr)
            return fallback;
        return checked_number(*v, field(key), min, max);
    }

    int integer(const char* key, int fallback, int min, int max)
    {
        const json* v = get(key);
        if (v == nullptr)
            return fallback;
        if (!v->is_number_integer() && !v->is_number_unsigned())
            fail(field(key), *v, "a whole number");
        double d = v->get<double>();
        if (d < min || d > max) {
            std::ostringstream expected;
            expected << "a whole number from " << min << " to " << max;
            fail(field(key), *v, expected.str());
        }
        return static_cast<int>(d);
    }

    std::string string(const char* key, const std::string& fallback)
    {
        const json* v = get(key);
        if (v == nullptr)
            return fallback;
        if (!v->is_string())
            fail(field(key), *v, "a string");
        return v->get<std::string>();
    }

    // `who` follows the field in messages, e.g. ` (material "brick")`.
    template <typename Enum>
    Enum choice(const char* key, Enum fallback,
                std::initializer_list<std::pair<const char*, Enum>> options, const std::string& who = "")
    {
        const json* v = get(key);
        if (v == nullptr)
            return fallback;
        std::string expected = "one of";
        for (const auto& [name, value] : options) {
            if (v->is_string() && v->get<std::string>() == name)
                return value;
            expected += std::string(" \"") + name + "\"";
        }
        fail(field(key) + who, *v, expected);
    }

    // A fixed-size array of finite numbers within [min, max].
    template <int N>
    glm::vec<N, double> vector(const char* key, const glm::vec<N, double>& fallback,
                               double min = -HUGE_VAL, double max = HUGE_VAL)
    {
        const json* v = get(key);
        if (v == nullptr)
            return fallback;
        return checked_vector<N>(*v, field(key), min, max);
    }

    // A colour: 3 finite numbers (RGB, alpha 1) or 4 (RGBA).
    glm::dvec4 colour(const char* key, const glm::dvec4& fallback)
    {
        const json* v = get(key);
        if (v == nullptr)
            return fallback;
        if (v->is_array() && v->size() == 3)
            return glm::dvec4(checked_vector<3>(*v, field(key), -HUGE_VAL, HUGE_VAL), 1.0);
        if (!v->is_array() || v->size() != 4)
            fail(field(key), *v, "a colour: an array of 3 finite numbers (RGB, alpha 1) or 4 (RGBA)");
        return checked_vector<4>(*v, field(key), -HUGE_VAL, HUGE_VAL);
    }

    template <int N>
    glm::vec<N, double> checked_vector(const json& v, const std::string& where, double min,
                                       double max)
    {
        std::string expected = "an array of " + std::to_string(N) + " finite numbers";
        if (!v.is_array() || v.size() != static_cast<size_t>(N))
            fail(where, v, expected);
        glm::vec<N, double> out;
        for (int i = 0; i < N; ++i)
            out[i] = checked_number(v[i], where + "[" + std::to_string(i) + "]", min, max);
        return out;
    }

    double checked_number(const json& v, const std::string& where, double min, double max)
    {
        if (!v.is_number())
            fail(where, v, "a number");
        double d = v.get<double>();
        if (!std::isfinite(d) || d < min || d > max) {
            std::ostringstream expected;
            expected << "a finite number";
            if (min != -HUGE_VAL && max != HUGE_VAL)
                expected << " from " << min << " to " << max;
            else if (min != -HUGE_VAL)
                expected << " >= " << min;
            else if (max != HUGE_VAL)
                expected << " <= " << max;
            fail(where, v, expected.str());
        }
        return d;
    }

    // Throws for the first key that nothing read.
    void finish() const
    {
        for (auto it = value_.begin(); it != value_.end(); ++it) {
            if (seen_.count(it.key()) == 0) {
                std::string known;
                for (const auto& k : seen_)
                    known += (known.empty() ? "" : ", ") + k;
                throw input_error(file_.string(), ": ", field(it.key().c_str()),
                                  ": unknown key (expected one of: ", known, ")");
            }
        }
    }

    [[noreturn]] void fail(const std::string& where, const json& v,
                           const std::string& expected) const
    {
        std::string shown = v.dump();
        if (shown.size() > 60)
            shown = shown.substr(0, 57) + "...";
        throw input_error(file_.string(), ": ", where.empty() ? "(top level)" : where, ": got ",
                          shown, ", expected ", expected);
    }

    const std::filesystem::path& file() const { return file_; }

private:
    const json& value_;
    std::string path_;
    const std::filesystem::path& file_;
    std::set<std::string> seen_;
};

// Each element of an optional array field, with its JSON path.
template <typename Visit>
void for_each_element(ObjectReader& parent, const char* key, Visit visit)
{
    const json* v = parent.get(key);
    if (v == nullptr)
        return;
    if (!v->is_array())
        parent.fail(parent.field(key), *v, "an array");
    for (size_t i = 0; i < v->size(); ++i)
        visit((*v)[i], parent.field(key) + "[" + std::to_string(i) + "]");
}

ImageSettings parse_image(ObjectReader& top)
{
    ImageSettings image;
    const json* v = top.get("image");
    if (v == nullptr)
        return image;
    ObjectReader r(*v, "image", top.file());
    image.width = r.integer("width", image.width, 1, kMaxImageSide);
    image.height = r.integer("height", image.height, 1, kMaxImageSide);
    image.background = r.colour("background", image.background);
    r.finish();
    if (static_cast<long long>(image.width) * image.height > kMaxImagePixels)
        throw input_error(top.file().string(), ": image: ", image.width, "x", image.height,
                          " is ", static_cast<long long>(image.width) * image.height,
                          " pixels, expected at most ", kMaxImagePixels);
    return image;
}

Camera parse_camera(const json& v, const std::filesystem::path& file)
{
    Camera c;
    ObjectReader r(v, "camera", file);
    c.eye = r.vector<3>("eye", c.eye);
    c.target = r.vector<3>("target", c.target);
    c.up = r.vector<3>("up", c.up);
    c.fovy_deg = r.number("fovy_deg", c.fovy_deg, 1e-3, 179.9);
    c.near_plane = r.number("near", c.near_plane, 1e-9, HUGE_VAL);
    c.far_plane = r.number("far", c.far_plane, 1e-9, HUGE_VAL);
    r.finish();
    if (!(c.far_plane > c.near_plane))
        throw input_error(file.string(), ": camera.far: got ", c.far_plane,
                          ", expected a value greater than camera.near (", c.near_plane, ")");
    glm::dvec3 forward = c.target - c.eye;
    if (glm::length(forward) == 0)
        throw input_error(file.string(), ": camera.target: equals camera.eye, expected a point "
                                         "the camera can look at");
    if (glm::length(glm::cross(forward, c.up)) <= 1e-12 * glm::length(forward) * glm::length(c.up))
        throw input_error(file.string(), ": camera.up: parallel to the viewing direction, "
                                         "expected a vector that is not");
    return c;
}

Light parse_light(const json& v, const std::string& path, const std::filesystem::path& file)
{
    Light l;
    ObjectReader r(v, path, file);
    l.position = r.vector<4>("position", l.position);
    if (l.position.w != 0 && l.position.w != 1)
        r.fail(r.field("position") + "[3]", l.position.w,
               "0 (directional light) or 1 (point light)");
    if (l.position.w == 0 && glm::length(glm::dvec3(l.position)) == 0)
        r.fail(r.field("position"), r.get("position") ? *r.get("position") : json(),
               "a non-zero direction for a directional light (w = 0)");
    l.space = r.choice("space", l.space, {{"view", Space::View}, {"world", Space::World}});
    l.ambient = r.colour("ambient", l.ambient);
    l.diffuse = r.colour("diffuse", l.diffuse);
    l.specular = r.colour("specular", l.specular);
    l.attenuation = r.vector<3>("attenuation", l.attenuation, 0.0);
    if (l.attenuation == glm::dvec3(0))
        r.fail(r.field("attenuation"), *r.get("attenuation"),
               "kc, kl, kq >= 0 and not all 0 (1/(kc + kl*d + kq*d^2) must be finite)");
    l.range = r.number("range", l.range, 0.0, HUGE_VAL);
    r.finish();
    return l;
}

// What both groups of a material's fields need: the material's name for messages, map
// paths (relative to the scene's folder), and fields that only mean something together
// with another.
struct MaterialFields {
    MaterialFields(ObjectReader& reader, const Material& m, const std::filesystem::path& base_dir)
        : r(reader), who(" (material \"" + m.name + "\")"), base_dir_(base_dir)
    {
    }

    // The map path in `key`, or `current` when there is none (none, or the MTL
    // material's: from_mtl).
    std::filesystem::path map(const char* key, const std::filesystem::path& current) const
    {
        const json* v = r.get(key);
        if (v == nullptr)
            return current;
        if (!v->is_string() || v->get<std::string>().empty())
            r.fail(r.field(key) + who, *v, "an image file path (PNG, JPEG, TIFF or EXR)");
        std::filesystem::path p = v->get<std::string>();
        return p.is_absolute() ? p : base_dir_ / p;
    }

    // Fails when `key` is given but `ok` is false: it needs `what`, which the material lacks.
    void needs(const char* key, bool ok, const char* what) const
    {
        if (r.has(key) && !ok)
            r.fail(r.field(key) + who, *r.get(key),
                   std::string(key) + " only together with " + what + " (the material has none)");
    }

    ObjectReader& r;
    const std::string who;

private:
    const std::filesystem::path& base_dir_;
};

// The texture fields of a material (see Material in host/scene/scene.h). Fields that only
// mean something with a map (combine without second_map, ...) are errors without it.
void parse_material_textures(ObjectReader& r, Material& m, const std::filesystem::path& base_dir)
{
    const MaterialFields f(r, m, base_dir);
    const std::string& who = f.who;
    m.base_map = f.map("base_map", m.base_map);
    m.second_map = f.map("second_map", m.second_map);
    m.mask_map = f.map("mask_map", m.mask_map);
    if (!m.second_map.empty() && m.base_map.empty())
        r.fail(r.field("second_map") + who, *r.get("second_map"),
               "a base_map too (second_map combines with it)");
    f.needs("combine", !m.second_map.empty(), "second_map");
    f.needs("mask_threshold", m.has_mask(), "mask_map");
    f.needs("texture_mode", m.has_texture(), "base_map");
    f.needs("wrap", m.uses_uvs(), "base_map or mask_map or a mapping");
    f.needs("filter", m.uses_uvs(), "base_map or mask_map or a mapping");
    f.needs("uv", m.uses_uvs(), "base_map or mask_map or a mapping");
    m.combine = r.choice("combine", m.combine,
                         {{"multiply", CombineMode::Multiply}, {"add", CombineMode::Add}});
    if (const json* t = r.get("mask_threshold"))
        m.mask_threshold = r.checked_number(*t, r.field("mask_threshold") + who, 0.0, 1.0);
    m.texture_mode = r.choice("texture_mode", m.texture_mode,
                              {{"modulate", TextureMode::Modulate}, {"replace", TextureMode::Replace}});
    m.wrap = r.choice("wrap", m.wrap, {{"repeat", WrapMode::Repeat}, {"clamp", WrapMode::Clamp}});
    m.filter = r.choice("filter", m.filter,
                        {{"linear", FilterMode::Linear}, {"nearest", FilterMode::Nearest}});
    m.uv = r.choice("uv", m.uv,
                    {{"mesh", UvMapping::Mesh}, {"spherical", UvMapping::Spherical},
                     {"planar", UvMapping::Planar}});
}

// The surface mapping fields of a material (kernels/surface_mapping.md): the maps, the
// technique and its parameters. An MTL material's values (norm, map_bump -bm) are the
// defaults. Each technique needs its map; parameters need the map they act on.
void parse_material_mapping(ObjectReader& r, Material& m, const std::filesystem::path& base_dir)
{
    const MaterialFields f(r, m, base_dir);
    const std::string& who = f.who;
    m.normal_map = f.map("normal_map", m.normal_map);
    m.height_map = f.map("height_map", m.height_map);
    f.needs("normal_map_y", !m.normal_map.empty(), "normal_map");
    for (const char* key : {"bump_multiplier", "height_scale", "layers", "refinement"})
        f.needs(key, !m.height_map.empty(), "height_map");
    m.normal_flip_y = r.choice("normal_map_y", m.normal_flip_y, {{"+y", false}, {"-y", true}}, who);
    m.mapping = r.choice("mapping", m.mapping,
                         {{"none", SurfaceMapping::None}, {"normal", SurfaceMapping::Normal},
                          {"bump", SurfaceMapping::Bump}, {"parallax", SurfaceMapping::Parallax},
                          {"occlusion", SurfaceMapping::Occlusion}, {"relief", SurfaceMapping::Relief}},
                         who);
    auto whole = [&](const char* key, int current, int lo, int hi) {
        const json* v = r.get(key);
        if (v == nullptr)
            return current;
        if ((!v->is_number_integer() && !v->is_number_unsigned()) || v->get<double>() < lo || v->get<double>() > hi)
            r.fail(r.field(key) + who, *v, "a whole number from " + std::to_string(lo) + " to " + std::to_string(hi));
        return v->get<int>();
    };
    if (const json* b = r.get("bump_multiplier")) {
        const double v = b->is_number() ? b->get<double>() : 0.0;
        if (!(v > 0) || !std::isfinite(v))
            r.fail(r.field("bump_multiplier") + who, *b, "a finite number > 0");
        m.bump_multiplier = v;
    }
    if (const json* h = r.get("height_scale"))
        m.height_scale = r.checked_number(*h, r.field("height_scale") + who, 0.0, HUGE_VAL);
    m.layers = whole("layers", m.layers, 1, 256);
    m.refinement = whole("refinement", m.refinement, 0, 16);
    const char* mapping_field = r.has("mapping") ? "mapping" : "from_mtl";
    const json shown = r.has("mapping") ? *r.get("mapping") : json(mapping_name(m.mapping));
    if (m.mapping == SurfaceMapping::Normal && m.normal_map.empty())
        r.fail(r.field(mapping_field) + who, shown, "a normal_map too (mapping \"normal\" samples it)");
    if (m.uses_mapping() && m.mapping != SurfaceMapping::Normal && m.height_map.empty())
        r.fail(r.field(mapping_field) + who, shown,
               std::string("a height_map too (mapping \"") + mapping_name(m.mapping) + "\" samples it)");
}

Material parse_material(const json& v, const std::string& path, const std::filesystem::path& file,
                        const std::filesystem::path& base_dir, Warnings& warnings)
{
    Material m;
    ObjectReader r(v, path, file);
    m.name = r.string("name", m.name);
    if (const json* from = r.get("from_mtl")) {
        // An override of the MTL material of this name: its values are the defaults.
        if (!from->is_string() || from->get<std::string>().empty())
            r.fail(r.field("from_mtl"), *from, "an MTL file path");
        std::filesystem::path p = from->get<std::string>();
        if (p.is_relative())
            p = base_dir / p;
        const MtlLibrary lib = load_mtl(p, file.string() + ": " + r.field("from_mtl"));
        warnings.add_all(lib.warnings);
        const Material* found = lib.find(m.name);
        if (found == nullptr)
            throw input_error(file.string(), ": ", r.field("name"), ": got \"", m.name, "\", but ",
                              lib.file.string(), " has no such material, expected one of ", lib.names());
        m = *found;
        if (r.has("uv"))
            r.fail(r.field("uv"), *r.get("uv"), "no uv in a from_mtl material (MTL materials take the mesh's)");
    }
    m.ke = r.colour("Ke", m.ke);
    m.ka = r.colour("Ka", m.ka);
    m.kd = r.colour("Kd", m.kd);
    m.ks = r.colour("Ks", m.ks);
    m.shininess = r.number("shininess", m.shininess, 0.0, 1e6);
    parse_material_mapping(r, m, base_dir); // first: a mapping samples with wrap and filter too
    parse_material_textures(r, m, base_dir);
    r.finish();
    return m;
}

Object parse_object(const json& v, const std::string& path, const Scene& scene,
                    const std::filesystem::path& base_dir)
{
    Object o;
    ObjectReader r(v, path, scene.file);
    if (!r.has("mesh"))
        throw input_error(scene.file.string(), ": ", path, ".mesh: missing, expected a mesh file "
                                                           "path (OBJ, PLY, OFF or STL)");
    std::filesystem::path mesh = r.string("mesh", "");
    o.mesh = mesh.is_absolute() ? mesh : base_dir / mesh;
    if (const json* mat = r.get("material")) {
        if (!mat->is_string())
            r.fail(r.field("material"), *mat, "a material name (string)");
        std::string name = mat->get<std::string>();
        o.material = -1;
        for (size_t i = 0; i < scene.materials.size(); ++i)
            if (scene.materials[i].name == name)
                o.material = static_cast<int>(i);
        if (o.material < 0 && name == "mtl")
            o.material = 0; // the faces' materials, which parse_scene binds
        if (o.material < 0) {
            std::string names;
            for (const auto& m : scene.materials)
                names += (names.empty() ? "\"" : ", \"") + m.name + "\"";
            throw input_error(scene.file.string(), ": ", r.field("material"), ": no material named \"",
                              name, "\" (the scene's materials: ", names, ")");
        }
    }
    if (const json* t = r.get("transform")) {
        ObjectReader tr(*t, r.field("transform"), scene.file);
        o.transform.translate = tr.vector<3>("translate", o.transform.translate);
        if (tr.has("rotate")) {
            glm::dvec4 rot = tr.vector<4>("rotate", glm::dvec4(0, 1, 0, 0));
            o.transform.rotate_axis = glm::dvec3(rot);
            o.transform.rotate_deg = rot.w;
            if (glm::length(o.transform.rotate_axis) == 0 && rot.w != 0)
                tr.fail(tr.field("rotate"), *tr.get("rotate"),
                        "[axis x, y, z, degrees] with a non-zero axis");
        }
        if (const json* s = tr.get("scale")) {
            if (s->is_number()) {
                double k = tr.checked_number(*s, tr.field("scale"), -HUGE_VAL, HUGE_VAL);
                o.transform.scale = glm::dvec3(k);
            } else {
                o.transform.scale = tr.checked_vector<3>(*s, tr.field("scale"), -HUGE_VAL, HUGE_VAL);
            }
            if (o.transform.scale.x * o.transform.scale.y * o.transform.scale.z == 0)
                tr.fail(tr.field("scale"), *s, "a non-zero scale (a number or 3 numbers)");
        }
        tr.finish();
    }
    o.cull_back = r.choice("cull", false, {{"none", false}, {"back", true}});
    r.finish();
    return o;
}

ShadingSettings parse_shading(ObjectReader& top)
{
    ShadingSettings s;
    const json* v = top.get("shading");
    if (v == nullptr)
        return s;
    ObjectReader r(*v, "shading", top.file());
    s.space = r.choice("space", s.space, {{"view", Space::View}, {"world", Space::World}});
    s.mode = r.choice("mode", s.mode,
                      {{"pixel", ShadingMode::Pixel},
                       {"vertex", ShadingMode::Vertex},
                       {"compare", ShadingMode::Compare}});
    s.precision = r.choice("precision", s.precision,
                           {{"precise", Precision::Precise},
                            {"fast", Precision::Fast},
                            {"double", Precision::Double}});
    s.power = r.choice("power", s.power,
                       {{"stable", PowerFormula::Stable}, {"naive", PowerFormula::Naive}});
    r.finish();
    return s;
}

} // namespace

const nlohmann::json& default_lights_document()
{
    static const json lights = [] {
        const double d = 1 / std::sqrt(3.0);
        return json::array({{{"position", {d, d, d, 0}}, {"ambient", {0.1, 0.1, 0.1, 0}}}});
    }();
    return lights;
}

Scene parse_scene(const json& document, const std::filesystem::path& file,
                  const std::filesystem::path& base_dir, SceneUse use)
{
    Scene scene;
    scene.file = file;
    ObjectReader top(document, "", scene.file);
    scene.image = parse_image(top);
    if (const json* c = top.get("camera"))
        scene.camera = parse_camera(*c, scene.file);
    const auto add_light = [&](const json& v, const std::string& path) {
        scene.lights.push_back(parse_light(v, path, scene.file));
    };
    if (top.has("lights"))
        for_each_element(top, "lights", add_light);
    else
        add_light(default_lights_document()[0], "lights[0] (the default light)");
    for_each_element(top, "materials", [&](const json& v, const std::string& path) {
        scene.materials.push_back(parse_material(v, path, scene.file, base_dir, scene.warnings));
        for (size_t i = 0; i + 1 < scene.materials.size(); ++i)
            if (scene.materials[i].name == scene.materials.back().name)
                throw input_error(scene.file.string(), ": ", path, ".name: \"",
                                  scene.materials.back().name, "\" is already the name of materials[",
                                  i, "], expected a unique name");
    });
    if (scene.materials.empty())
        scene.materials.push_back(Material{});
    if (!top.has("objects") && use == SceneUse::Render)
        throw input_error(scene.file.string(), ": objects: missing, expected an array of objects "
                                               "such as [{\"mesh\": \"sphere.obj\"}]");
    for_each_element(top, "objects", [&](const json& v, const std::string& path) {
        scene.objects.push_back(parse_object(v, path, scene, base_dir));
        // No material, or "mtl": the OBJ's mtllib and usemtl give each face its material.
        const auto mat = v.find("material");
        const ObjMaterials materials = mat == v.end()  ? ObjMaterials::Optional
                                       : *mat == "mtl" ? ObjMaterials::Required
                                                       : ObjMaterials::None;
        read_obj_statements(scene, scene.objects.size() - 1, path + ".material", materials);
    });
    if (scene.objects.empty() && use == SceneUse::Render)
        throw input_error(scene.file.string(), ": objects: empty, expected at least one object");
    scene.shading = parse_shading(top);
    scene.light_cutoff = top.number("light_cutoff", 0.0, 0.0, HUGE_VAL);
    top.finish();
    return scene;
}

namespace {

// Follows a JSON document's structure as the parser reads it, so that an error the
// parser reports without a field (a number too large for a double, such as 1e999) can be
// named by its path ("materials[0].shininess").
class PathTracker : public nlohmann::json_sax<json> {
public:
    std::string path, token;
    bool failed = false;

    bool null() override { return value(); }
    bool boolean(bool) override { return value(); }
    bool number_integer(number_integer_t) override { return value(); }
    bool number_unsigned(number_unsigned_t) override { return value(); }
    bool number_float(number_float_t, const string_t&) override { return value(); }
    bool string(string_t&) override { return value(); }
    bool binary(binary_t&) override { return value(); }
    bool start_object(std::size_t) override { return open(false); }
    bool start_array(std::size_t) override { return open(true); }
    bool key(string_t& k) override
    {
        frames_.back().key = k;
        return true;
    }
    bool end_object() override { return close(); }
    bool end_array() override { return close(); }
    bool parse_error(std::size_t, const std::string& last_token, const nlohmann::detail::exception&) override
    {
        value(); // the value that failed is the next element of an array
        failed = true;
        token = last_token;
        for (const Frame& f : frames_)
            path += f.array ? "[" + std::to_string(f.index) + "]" : (path.empty() ? "" : ".") + f.key;
        return false;
    }

private:
    struct Frame {
        bool array;
        long long index = -1;
        std::string key;
    };
    bool value()
    {
        if (!frames_.empty() && frames_.back().array)
            ++frames_.back().index;
        return true;
    }
    bool open(bool array)
    {
        value();
        frames_.push_back({array, -1, {}});
        return true;
    }
    bool close()
    {
        frames_.pop_back();
        return true;
    }
    std::vector<Frame> frames_;
};

} // namespace

bool object_uses_mapping(const Scene& scene, size_t object)
{
    const Object& o = scene.objects[object];
    bool mapped = scene.materials[o.material].uses_mapping();
    for (const auto& [name, index] : o.face_materials)
        mapped = mapped || scene.materials[index].uses_mapping();
    return mapped;
}

bool scene_uses_mapping(const Scene& scene)
{
    for (size_t k = 0; k < scene.objects.size(); ++k)
        if (object_uses_mapping(scene, k))
            return true;
    return false;
}

const char* mapping_name(SurfaceMapping mapping)
{
    switch (mapping) {
    case SurfaceMapping::None: return "none";
    case SurfaceMapping::Normal: return "normal";
    case SurfaceMapping::Bump: return "bump";
    case SurfaceMapping::Parallax: return "parallax";
    case SurfaceMapping::Occlusion: return "occlusion";
    case SurfaceMapping::Relief: return "relief";
    }
    return "none";
}

// Refuses a key given twice in one object of well-formed JSON text (JSON parsers keep the
// last silently), naming the object, the key and both lines.
void check_duplicate_keys(const std::string& text, const std::string& where)
{
    struct Frame {
        bool object;
        bool expect_key = true;
        long index = 0;
        std::string key;
        std::map<std::string, int> lines; // key -> line
    };
    std::vector<Frame> frames;
    const auto path = [&frames]() {
        std::string p;
        for (size_t i = 0; i + 1 < frames.size(); ++i)
            p += frames[i].object ? (p.empty() ? "" : ".") + frames[i].key : "[" + std::to_string(frames[i].index) + "]";
        return p;
    };
    int line = 1;
    // The parser stops at a NUL byte (what follows is not part of the document), so the
    // scan does too; it never reads past the text, whatever the text.
    for (size_t i = 0; i < text.size() && text[i] != '\0'; ++i) {
        const char c = text[i];
        if (c == '\n') {
            ++line;
        } else if (c == '{' || c == '[') {
            frames.emplace_back();
            frames.back().object = c == '{';
        } else if ((c == '}' || c == ']') && !frames.empty()) {
            frames.pop_back();
        } else if (c == ',' && !frames.empty()) {
            frames.back().expect_key = frames.back().object;
            ++frames.back().index;
        } else if (c == '"') {
            const size_t start = i;
            for (++i; i < text.size() && text[i] != '"'; ++i)
                i += text[i] == '\\' ? 1 : 0;
            if (i >= text.size())
                return;
            if (frames.empty() || !frames.back().object || !frames.back().expect_key)
                continue;
            std::string key = text.substr(start + 1, i - start - 1);
            if (key.find('\\') != std::string::npos) {
                const json decoded = json::parse(text.substr(start, i - start + 1), nullptr, false);
                if (decoded.is_string())
                    key = decoded.get<std::string>();
            }
            Frame& f = frames.back();
            f.expect_key = false;
            f.key = key;
            if (const auto [it, added] = f.lines.emplace(key, line); !added) {
                const std::string object = path();
                throw input_error(where, ": ", object.empty() ? "(top level)" : object, ": key \"", key,
                                  "\" given twice (lines ", it->second, " and ", line,
                                  "), expected each key once");
            }
        }
    }
}

nlohmann::json parse_json_text(const std::string& text, const std::string& where)
{
    try {
        json document = json::parse(text);
        check_duplicate_keys(text, where);
        return document;
    } catch (const json::parse_error& e) {
        throw input_error(where, ": malformed JSON at byte ", e.byte, ": ", e.what());
    } catch (const json::exception& e) {
        // A number out of range of a double (out_of_range 406): find which field it is.
        PathTracker tracker;
        json::sax_parse(text, &tracker);
        if (tracker.failed)
            throw input_error(where, ": ", tracker.path.empty() ? "(top level)" : tracker.path, ": got ",
                              tracker.token, ", expected a finite number (it is out of the range of a double)");
        throw input_error(where, ": malformed JSON: ", e.what());
    }
}

json read_scene_document(const std::filesystem::path& file)
{
    std::error_code ec;
    if (!std::filesystem::is_regular_file(file, ec))
        throw input_error(file.string(), ": cannot open scene file (",
                          std::filesystem::exists(file, ec) ? "not a regular file" : "no such file", ")");
    std::ifstream in(file, std::ios::binary);
    if (!in)
        throw input_error(file.string(), ": cannot open scene file (not readable)");
    const std::string text{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
    return parse_json_text(text, file.string());
}

Scene load_scene(const std::filesystem::path& file, SceneUse use)
{
    return parse_scene(read_scene_document(file), file, file.parent_path(), use);
}

Camera frame_bounding_sphere(const glm::dvec3& centre, double radius, double aspect)
{
    Camera c;
    radius = radius > 0 ? radius : 1;
    double half_fovy = glm::radians(c.fovy_deg) / 2;
    double half_fovx = std::atan(std::tan(half_fovy) * aspect);
    double distance = radius / std::sin(std::min(half_fovy, half_fovx)) * 1.1;
    c.target = centre;
    c.eye = centre + glm::dvec3(0, 0, distance);
    c.near_plane = std::max(distance - 2 * radius, distance * 1e-3);
    c.far_plane = distance + 2 * radius;
    return c;
}

void parse_size(const std::string& text, int& width, int& height)
{
    int w = 0, h = 0;
    char x = 0, extra = 0;
    std::istringstream in(text);
    if (!(in >> w >> x >> h) || (x != 'x' && x != 'X') || (in >> extra) || w < 1 || h < 1 ||
        w > kMaxImageSide || h > kMaxImageSide || static_cast<long long>(w) * h > kMaxImagePixels)
        throw input_error("--size: got \"", text, "\", expected WxH with 1 <= W, H <= ",
                          kMaxImageSide, " and at most ", kMaxImagePixels, " pixels");
    width = w;
    height = h;
}

} // namespace clshade
