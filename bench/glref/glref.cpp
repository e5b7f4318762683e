// clshade-glref: an independent OpenGL reference for clshade.
//
// Renders a clshade scene file with the classic GLSL Phong / Gouraud lighting shaders (with
// textures, a mask, tangent-space surface mapping and OBJ + MTL per-face materials) on Mesa's
// llvmpipe, offscreen through OSMesa (no window, no GPU), and writes the image as an 8-bit RGBA
// PNG, top row first. It shares no code with clshade on purpose: it is the thing clshade's images
// are checked against, and the llvmpipe timing baseline.
//
//   clshade-glref SCENE.json -o OUT.png [--size WxH] [--mode pixel|vertex]
//                 [--repeat N] [--time-json T.json]
//
// Layout of this file: GL entry points, scene file (with the MTL materials of mtl_reader.h),
// meshes (tangents from tangent_frame.h), camera, shaders, OSMesa context and framebuffer,
// drawing, PNG output, main.

// The GL 3.x prototypes are declared only so that decltype() below can name their types; every
// call goes through a pointer from OSMesaGetProcAddress (see GlApi).
#define GL_GLEXT_PROTOTYPES 1

// GCC 12 -O2/-O3 reports a false -Wmaybe-uninitialized inside libstdc++ for OpenMesh's property
// vectors (PropertyT<VectorT>::push_back of a default-constructed vector). The warning points at
// the library headers, so it is silenced for the headers only.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif

#include <GL/osmesa.h>

#include <CLI/CLI.hpp>
#include <OpenImageIO/imageio.h>
#include <OpenMesh/Core/IO/MeshIO.hh>
#include <OpenMesh/Core/Mesh/PolyMesh_ArrayKernelT.hh>
#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>
#include <glm/glm.hpp>
#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/type_ptr.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <tuple>
#include <vector>

#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic pop
#endif

#include "mtl_reader.h"
#include "tangent_frame.h"

namespace fs = std::filesystem;
using json = nlohmann::json;

namespace {

// Bad input (scene file, mesh, command line) or an unusable GL: a message the user can act on.
struct Error : std::runtime_error {
    using std::runtime_error::runtime_error;
};

// ------------------------------------------------------------------------------------------------
// GL entry points
//
// libOSMesa exports the GL API itself, but a process can also have libGL (GLVND) loaded by some
// dependency, and then plain glFoo() calls may bind to the wrong library and silently draw
// nothing. Fetching every entry point from OSMesaGetProcAddress avoids that. Use: gl.Clear(...).
// ------------------------------------------------------------------------------------------------
// clang-format off
#define GLREF_GL_FUNCTIONS(X)                                                                      \
    X(GetString) X(GetError) X(Viewport) X(ClearColor) X(ClearDepth) X(Clear) X(Enable)            \
    X(Disable) X(DepthFunc) X(CullFace) X(FrontFace) X(Finish) X(ReadPixels) X(PixelStorei)        \
    X(DrawElements) X(CreateShader) X(ShaderSource) X(CompileShader) X(GetShaderiv)                \
    X(GetShaderInfoLog) X(DeleteShader) X(CreateProgram) X(AttachShader) X(BindAttribLocation)     \
    X(BindFragDataLocation) X(LinkProgram) X(GetProgramiv) X(GetProgramInfoLog) X(DeleteProgram)   \
    X(UseProgram) X(GetUniformLocation) X(Uniform1i) X(Uniform1f) X(Uniform1fv) X(Uniform3fv)      \
    X(Uniform4fv) X(UniformMatrix3fv) X(UniformMatrix4fv) X(GenVertexArrays) X(BindVertexArray)    \
    X(DeleteVertexArrays) X(GenBuffers) X(BindBuffer) X(BufferData) X(DeleteBuffers)               \
    X(VertexAttribPointer) X(EnableVertexAttribArray) X(GenFramebuffers) X(BindFramebuffer)        \
    X(DeleteFramebuffers) X(FramebufferRenderbuffer) X(CheckFramebufferStatus)                     \
    X(GenRenderbuffers) X(BindRenderbuffer) X(RenderbufferStorage) X(DeleteRenderbuffers)          \
    X(GenTextures) X(BindTexture) X(TexImage2D) X(TexParameteri) X(ActiveTexture)                  \
    X(DeleteTextures)
// clang-format on

struct GlApi {
#define GLREF_DECLARE(name) decltype(&::gl##name) name = nullptr;
    GLREF_GL_FUNCTIONS(GLREF_DECLARE)
#undef GLREF_DECLARE

    // Needs a current OSMesa context. Throws if an entry point is missing.
    void load()
    {
#define GLREF_LOAD(name)                                                                                               \
    name = reinterpret_cast<decltype(name)>(OSMesaGetProcAddress("gl" #name));                                         \
    if (!name)                                                                                                         \
        throw Error("OSMesa has no entry point gl" #name);
        GLREF_GL_FUNCTIONS(GLREF_LOAD)
#undef GLREF_LOAD
    }
};
GlApi gl;

void checkGl(const char* what)
{
    GLenum e = gl.GetError();
    if (e != GL_NO_ERROR) {
        std::ostringstream s;
        s << "OpenGL error 0x" << std::hex << e << " after " << what;
        throw Error(s.str());
    }
}

// ------------------------------------------------------------------------------------------------
// Scene file. Strict: a key this renderer does not implement is refused (an image that
// ignored it would not be the scene clshade renders); missing keys take the defaults of the
// scene format's reference example (see README.md).
// ------------------------------------------------------------------------------------------------
constexpr int kMaxLights = 16;

struct Light {
    glm::dvec4 position{2, 2, 2, 1}; // w = 1: point light, w = 0: direction towards the light
    bool worldSpace = false;         // "space": "world" (else "view")
    glm::dvec4 ambient{0.1, 0.1, 0.1, 1}, diffuse{1, 1, 1, 1}, specular{1, 1, 1, 1};
    glm::dvec3 attenuation{1, 0, 0}; // kc, kl, kq
    double range = -1;               // "range": attenuated terms are 0 beyond it; < 0: none
};

// Texture fields, as clshade's README documents them. Map paths are resolved against the
// scene file's folder; empty means none.
//   modulate: colour = Ke + lit * T        replace: colour = T (unlit)
//   T = texture(base) [* or + texture(second)]
//   mask: if (texture(mask).r < maskThreshold) shade; else discard;
// "mapping": how the material's normal or height map perturbs the surface.
enum class Mapping { None, Normal, Bump, Parallax, Occlusion, Relief };
constexpr const char* kMappingNames[] = {"none", "normal", "bump", "parallax", "occlusion", "relief"};

struct Material {
    std::string name = "default";
    glm::dvec4 Ke{0, 0, 0, 0}, Ka{0.2, 0.2, 0.2, 0}, Kd{0.8, 0.5, 0.3, 0}, Ks{0.5, 0.5, 0.5, 0};
    double shininess = 32;
    fs::path baseMap, secondMap, maskMap;
    bool combineAdd = false; // "combine": "add" (else "multiply")
    double maskThreshold = 0.6;
    bool replace = false; // "texture_mode": "replace" (else "modulate")
    bool clamp = false;   // "wrap": "clamp" -> GL_CLAMP_TO_EDGE (else GL_REPEAT)
    bool nearest = false; // "filter": "nearest" -> GL_NEAREST (else GL_LINEAR)
    bool maskInvert = false; // MTL map_d (opacity): discard where texture(mask).r < maskThreshold
    // Surface mapping (the mapping specification, kernels/surface_mapping.md in the project).
    fs::path normalMap, heightMap;
    bool normalMapFlipY = false; // "normal_map_y": "-y" (DirectX convention)
    Mapping mapping = Mapping::None;
    double bumpMultiplier = 1, heightScale = 0.05;
    int layers = 32, refinement = 5;
    bool usesUvs() const { return !baseMap.empty() || !maskMap.empty() || mapping != Mapping::None; }
    bool usesTangents() const { return mapping != Mapping::None; }
};

struct Camera {
    glm::dvec3 eye{0, 0, 3}, target{0, 0, 0}, up{0, 1, 0};
    double fovyDeg = 45, zNear = 0.1, zFar = 100;
};

enum class Cull { None, Back, Front };

struct Object {
    fs::path mesh; // resolved against the scene file's folder
    Material material;
    // Per-face materials from the OBJ's MTL files: faceGroup[k] is the index in faceMaterials
    // of the OBJ's k-th face. Empty: `material` for every face.
    std::vector<Material> faceMaterials;
    std::vector<int> faceGroup;
    bool usesUvs() const;
    bool usesTangents() const;
    glm::dmat4 model{1.0}; // translate * rotate * scale
    Cull cull = Cull::None;
};

bool Object::usesUvs() const
{
    bool any = faceMaterials.empty() && material.usesUvs();
    for (const Material& m : faceMaterials)
        any = any || m.usesUvs();
    return any;
}
bool Object::usesTangents() const
{
    bool any = faceMaterials.empty() && material.usesTangents();
    for (const Material& m : faceMaterials)
        any = any || m.usesTangents();
    return any;
}

struct Scene {
    int width = 1280, height = 720;
    glm::dvec4 background{0, 0, 0, 1};
    std::optional<Camera> camera; // absent: frame the objects
    std::vector<Light> lights;
    std::vector<Object> objects;
    std::string mode = "pixel"; // "shading.mode": the default of --mode
};

// Refuses any key of `obj` not in `known`: clshade's scene format has more fields than this
// renderer implements (light_cutoff != 0, generated UVs), and a misspelt key is an error
// there too.
void checkKeys(const json& obj, const std::string& where, std::initializer_list<const char*> known)
{
    if (!obj.is_object())
        throw Error(where + ": expected a JSON object, got " + obj.dump());
    for (auto it = obj.begin(); it != obj.end(); ++it) {
        bool found = false;
        for (const char* k : known)
            found = found || it.key() == k;
        if (!found) {
            std::string list;
            for (const char* k : known)
                list += std::string(list.empty() ? "" : ", ") + k;
            throw Error((where.empty() ? "" : where + ".") + it.key() +
                        ": unknown or unsupported key, clshade-glref implements: " + list);
        }
    }
}

// Reads `n` numbers (n = 3 or 4) at obj[key]; a 3-vector given for a 4-vector keeps def.w.
glm::dvec4 readVec(const json& obj, const char* key, glm::dvec4 def, const std::string& where, int n = 4)
{
    if (!obj.contains(key))
        return def;
    const json& a = obj[key];
    bool ok = a.is_array() && (a.size() == size_t(n) || (n == 4 && a.size() == 3));
    for (size_t i = 0; ok && i < a.size(); ++i)
        ok = a[i].is_number();
    if (!ok) {
        throw Error(where + "." + key + ": expected an array of " + std::to_string(n) + " numbers, got " + a.dump());
    }
    for (size_t i = 0; i < a.size(); ++i)
        def[int(i)] = a[i].get<double>();
    return def;
}
glm::dvec3 readVec3(const json& obj, const char* key, glm::dvec3 def, const std::string& where)
{
    return glm::dvec3(readVec(obj, key, glm::dvec4(def, 0), where, 3));
}
double readNumber(const json& obj, const char* key, double def, const std::string& where)
{
    if (!obj.contains(key))
        return def;
    if (!obj[key].is_number()) {
        throw Error(where + "." + key + ": expected a number, got " + obj[key].dump());
    }
    return obj[key].get<double>();
}
std::string readString(const json& obj, const char* key, const std::string& def, const std::string& where)
{
    if (!obj.contains(key))
        return def;
    if (!obj[key].is_string()) {
        throw Error(where + "." + key + ": expected a string, got " + obj[key].dump());
    }
    return obj[key].get<std::string>();
}

// translate * rotate(axis, degrees) * scale, from {"translate":[x,y,z], "rotate":[ax,ay,az,deg],
// "scale": s or [sx,sy,sz]}.
glm::dmat4 readTransform(const json& t, const std::string& where)
{
    checkKeys(t, where, {"translate", "rotate", "scale"});
    glm::dvec3 translate = readVec3(t, "translate", {0, 0, 0}, where);
    glm::dvec4 rotate = readVec(t, "rotate", {0, 0, 1, 0}, where);
    glm::dvec3 scale{1, 1, 1};
    if (t.contains("scale") && t["scale"].is_number()) {
        scale = glm::dvec3(t["scale"].get<double>());
    } else {
        scale = readVec3(t, "scale", scale, where);
    }
    glm::dmat4 m = glm::translate(glm::dmat4(1.0), translate);
    glm::dvec3 axis(rotate);
    if (rotate.w != 0 && glm::length(axis) > 0) {
        m = glm::rotate(m, glm::radians(rotate.w), glm::normalize(axis));
    }
    return glm::scale(m, scale);
}

// One of two string values at j[key]: true for `second`, false for `first` (the default).
bool readChoice(const json& j, const char* key, const char* first, const char* second, const std::string& where)
{
    std::string v = readString(j, key, first, where);
    if (v != first && v != second) {
        throw Error(where + "." + key + ": expected \"" + first + "\" or \"" + second + "\", got \"" + v + "\"");
    }
    return v == second;
}

// The image path at j[key], relative to `folder`, into `out` (empty: none); `out` stays as it
// is without the key.
void readPath(const json& j, const char* key, const std::string& where, const fs::path& folder, fs::path& out)
{
    if (!j.contains(key))
        return;
    const std::string file = readString(j, key, "", where);
    out = file.empty() ? fs::path() : (fs::path(file).is_absolute() ? fs::path(file) : folder / file).lexically_normal();
}

// An integer in [lo, hi] at j[key], or def.
int readInteger(const json& j, const char* key, int def, int lo, int hi, const std::string& where)
{
    if (!j.contains(key))
        return def;
    const json& v = j[key];
    if (!v.is_number() || v.get<double>() != std::floor(v.get<double>()) || v.get<double>() < lo ||
        v.get<double>() > hi) {
        throw Error(where + "." + key + ": got " + v.dump() + ", expected an integer from " + std::to_string(lo) +
                    " to " + std::to_string(hi));
    }
    return v.get<int>();
}

// The mapping fields of a material (the mapping specification's table), on top of `m`.
void readMapping(const json& j, const std::string& where, const fs::path& folder, Material& m)
{
    auto map = [&](const char* key, fs::path& out) { readPath(j, key, where, folder, out); };
    map("normal_map", m.normalMap);
    map("height_map", m.heightMap);
    if (j.contains("normal_map_y")) {
        const std::string y = readString(j, "normal_map_y", "+y", where);
        if (y != "+y" && y != "-y")
            throw Error(where + ".normal_map_y: got \"" + y + "\", expected \"+y\" or \"-y\"");
        m.normalMapFlipY = y == "-y";
    }
    if (j.contains("mapping")) {
        const std::string v = readString(j, "mapping", "none", where);
        const auto* end = std::end(kMappingNames);
        const auto* it = std::find_if(std::begin(kMappingNames), end, [&](const char* n) { return v == n; });
        if (it == end) {
            throw Error(where + ".mapping: got \"" + v +
                        "\", expected \"none\", \"normal\", \"bump\", \"parallax\", \"occlusion\" or \"relief\"");
        }
        m.mapping = Mapping(it - std::begin(kMappingNames));
    }
    m.bumpMultiplier = readNumber(j, "bump_multiplier", m.bumpMultiplier, where);
    if (!(m.bumpMultiplier > 0) || !std::isfinite(m.bumpMultiplier))
        throw Error(where + ".bump_multiplier: got " + j["bump_multiplier"].dump() + ", expected a number > 0");
    m.heightScale = readNumber(j, "height_scale", m.heightScale, where);
    if (!(m.heightScale >= 0) || !std::isfinite(m.heightScale))
        throw Error(where + ".height_scale: got " + j["height_scale"].dump() + ", expected a number >= 0");
    m.layers = readInteger(j, "layers", m.layers, 1, 256, where);
    m.refinement = readInteger(j, "refinement", m.refinement, 0, 16, where);
}

// A mapped material's maps: normal needs normal_map, the others height_map.
void checkMappingMaps(const Material& m, const std::string& where)
{
    if (m.mapping == Mapping::Normal && m.normalMap.empty())
        throw Error(where + ".mapping: \"normal\" needs a normal_map");
    if (m.mapping != Mapping::None && m.mapping != Mapping::Normal && m.heightMap.empty()) {
        throw Error(where + ".mapping: \"" + kMappingNames[int(m.mapping)] + "\" needs a height_map");
    }
}

// Reads a scene material on top of `m` (the defaults, or an MTL material for from_mtl).
Material readMaterial(const json& j, const std::string& where, const fs::path& folder, Material m = Material{})
{
    if (j.is_object() && j.contains("from_mtl") && j.contains("uv"))
        throw Error(where + ".uv: not in a from_mtl material (MTL materials take the mesh's uvs)");
    checkKeys(j, where,
              {"name", "Ke", "Ka", "Kd", "Ks", "shininess", "base_map", "second_map", "mask_map", "combine",
               "mask_threshold", "texture_mode", "wrap", "filter", "uv", "normal_map", "normal_map_y", "height_map",
               "mapping", "bump_multiplier", "height_scale", "layers", "refinement", "from_mtl"});
    m.name = readString(j, "name", "", where);
    m.Ke = readVec(j, "Ke", m.Ke, where);
    m.Ka = readVec(j, "Ka", m.Ka, where);
    m.Kd = readVec(j, "Kd", m.Kd, where);
    m.Ks = readVec(j, "Ks", m.Ks, where);
    m.shininess = readNumber(j, "shininess", m.shininess, where);
    auto map = [&](const char* key, fs::path& out) { readPath(j, key, where, folder, out); };
    map("base_map", m.baseMap);
    map("second_map", m.secondMap);
    map("mask_map", m.maskMap);
    if (!m.secondMap.empty() && m.baseMap.empty()) {
        throw Error(where + ".second_map: needs a base_map to combine with");
    }
    m.combineAdd = j.contains("combine") ? readChoice(j, "combine", "multiply", "add", where) : m.combineAdd;
    m.maskThreshold = readNumber(j, "mask_threshold", m.maskThreshold, where);
    if (!(m.maskThreshold >= 0 && m.maskThreshold <= 1)) {
        throw Error(where + ".mask_threshold: expected a number in [0, 1], got " + std::to_string(m.maskThreshold));
    }
    m.replace = j.contains("texture_mode") ? readChoice(j, "texture_mode", "modulate", "replace", where) : m.replace;
    m.clamp = j.contains("wrap") ? readChoice(j, "wrap", "repeat", "clamp", where) : m.clamp;
    m.nearest = j.contains("filter") ? readChoice(j, "filter", "linear", "nearest", where) : m.nearest;
    // Generated mappings are clshade's own; ignoring the key would render a different image.
    if (readString(j, "uv", "mesh", where) != "mesh") {
        throw Error(where + ".uv: only \"mesh\" (the file's texture coordinates) is supported");
    }
    readMapping(j, where, folder, m);
    checkMappingMaps(m, where);
    return m;
}

std::string lower(std::string s)
{
    for (char& c : s)
        c = char(std::tolower(static_cast<unsigned char>(c)));
    return s;
}

// An MTL material as a scene material, as clshade's README ("OBJ and MTL materials") defines
// it: starting from clshade's default material (Ke (0,0,0,1), Ka 0.2, Kd 0.8, Ks 0.5, alphas
// 0, shininess 32), Ka/Kd/Ks/Ke set RGB, d sets Ke's alpha (default 1), map_Kd is base_map,
// map_d an inverted mask (discard where r < 0.5), norm gives normal_map and mapping
// "normal", map_bump/bump gives height_map, bump_multiplier and mapping "bump".
Material fromMtl(const glref::MtlMaterial& mtl, const glref::MtlLibrary& lib)
{
    Material m;
    m.name = lib.file.filename().string() + ":" + mtl.name;
    m.Ke = {0, 0, 0, 1};
    m.Ka = {0.2, 0.2, 0.2, 0};
    m.Kd = {0.8, 0.8, 0.8, 0};
    m.Ks = {0.5, 0.5, 0.5, 0};
    auto rgb = [](const std::optional<glm::dvec3>& c, glm::dvec4& k) {
        if (c)
            k = glm::dvec4(*c, k.a);
    };
    rgb(mtl.Ka, m.Ka);
    rgb(mtl.Kd, m.Kd);
    rgb(mtl.Ks, m.Ks);
    rgb(mtl.Ke, m.Ke);
    m.Ke.a = mtl.opacity.value_or(1.0);
    m.shininess = mtl.Ns.value_or(m.shininess);
    m.clamp = mtl.clamp.value_or(false);
    m.baseMap = mtl.mapKd;
    if (!mtl.mapD.empty()) {
        m.maskMap = mtl.mapD;
        m.maskInvert = true;
        m.maskThreshold = 0.5;
    }
    m.normalMap = mtl.norm;
    m.heightMap = mtl.bump;
    m.bumpMultiplier = mtl.bumpMultiplier;
    m.mapping = !mtl.norm.empty() ? Mapping::Normal : !mtl.bump.empty() ? Mapping::Bump : Mapping::None;
    return m;
}

// The scene's MTL libraries, each read once, and the from_mtl entries of "materials" by
// (MTL file, material name).
struct MtlMaterials {
    std::map<fs::path, glref::MtlLibrary> libraries;
    std::map<std::pair<fs::path, std::string>, Material> overrides;
    const glref::MtlLibrary& library(const fs::path& file)
    {
        const fs::path key = fs::absolute(file).lexically_normal();
        auto it = libraries.find(key);
        if (it == libraries.end())
            it = libraries.emplace(key, glref::readMtl(key)).first;
        return it->second;
    }
};

// The material an OBJ's `usemtl name` gives: the first of its libraries that defines it, or
// the from_mtl entry that overrides it.
Material objMaterial(const std::string& name, const glref::ObjMaterials& om, MtlMaterials& mtl, const fs::path& obj)
{
    std::string names;
    for (const fs::path& file : om.libraries) {
        const glref::MtlLibrary& lib = mtl.library(file);
        if (const glref::MtlMaterial* m = lib.find(name)) {
            auto it = mtl.overrides.find({lib.file, name});
            Material out = it != mtl.overrides.end() ? it->second : fromMtl(*m, lib);
            checkMappingMaps(out, lib.file.string() + ": " + name);
            return out;
        }
        names += (names.empty() ? "" : ", ") + file.string();
    }
    throw Error(obj.string() + ": usemtl " + name + ": no such material in " + names);
}

// "materials", in order. An entry with "from_mtl" starts from that MTL file's material of
// its name and replaces the fields it gives; it also overrides that material where an OBJ
// uses it.
std::vector<Material> readMaterials(const json& j, const fs::path& folder, MtlMaterials& mtl)
{
    std::vector<Material> out;
    if (!j.contains("materials"))
        return out;
    if (!j["materials"].is_array())
        throw Error("materials: expected an array");
    for (size_t i = 0; i < j["materials"].size(); ++i) {
        const json& m = j["materials"][i];
        const std::string where = "materials[" + std::to_string(i) + "]";
        if (!m.is_object() || !m.contains("from_mtl")) {
            out.push_back(readMaterial(m, where, folder));
            continue;
        }
        const std::string file = readString(m, "from_mtl", "", where);
        const glref::MtlLibrary& lib = mtl.library(fs::path(file).is_absolute() ? fs::path(file) : folder / file);
        const std::string name = readString(m, "name", "", where);
        const glref::MtlMaterial* found = lib.find(name);
        if (!found)
            throw Error(where + ".name: no material \"" + name + "\" in " + lib.file.string());
        out.push_back(readMaterial(m, where, folder, fromMtl(*found, lib)));
        mtl.overrides[{lib.file, name}] = out.back();
    }
    return out;
}

// An object without a material (or with "mtl") on an OBJ with mtllib statements: its faces
// take the materials their usemtl names (overridden by from_mtl entries), those before the
// first usemtl `beforeUsemtl`. Without mtllib the object keeps its material, unless it asked
// for "mtl" (`required`).
void bindObjMaterials(Object& obj, bool required, const Material& beforeUsemtl, MtlMaterials& mtl,
                      const std::string& where)
{
    const std::string ext = lower(obj.mesh.extension().string());
    if (ext != ".obj" || !fs::is_regular_file(obj.mesh)) {
        if (required)
            throw Error(where + ".material: \"mtl\" needs an OBJ file with mtllib, got " + obj.mesh.string());
        return;
    }
    const glref::ObjMaterials om = glref::scanObjMaterials(obj.mesh);
    if (om.libraries.empty()) {
        if (required)
            throw Error(where + ".material: \"mtl\", but " + obj.mesh.string() + " has no mtllib");
        return;
    }
    std::map<std::string, int> groups; // usemtl name -> index in faceMaterials
    for (const std::string& name : om.faceMaterial) {
        auto [it, inserted] = groups.try_emplace(name, int(obj.faceMaterials.size()));
        if (inserted)
            obj.faceMaterials.push_back(name.empty() ? beforeUsemtl : objMaterial(name, om, mtl, obj.mesh));
        obj.faceGroup.push_back(it->second);
    }
}

// One of "objects". Without "material" (or with "mtl") an OBJ with mtllib statements gets
// per-face materials; faces before its first usemtl take the scene's first material.
Object readObject(const json& o, const std::string& where, const fs::path& folder,
                  const std::vector<Material>& materials, MtlMaterials& mtl)
{
    checkKeys(o, where, {"mesh", "material", "cull", "transform"});
    Object obj;
    std::string mesh = readString(o, "mesh", "", where);
    if (mesh.empty())
        throw Error(where + ".mesh: missing");
    obj.mesh = (fs::path(mesh).is_absolute() ? fs::path(mesh) : folder / mesh).lexically_normal();
    const std::string name = readString(o, "material", "", where);
    if (o.contains("material") && name != "mtl") {
        // The last of that name, as a later entry replaces an earlier one.
        auto it = std::find_if(materials.rbegin(), materials.rend(), [&](const Material& m) { return m.name == name; });
        if (it == materials.rend()) {
            throw Error(where + ".material: no material named \"" + name + "\" in \"materials\"");
        }
        obj.material = *it;
    } else {
        bindObjMaterials(obj, name == "mtl", materials.empty() ? obj.material : materials.front(), mtl, where);
    }
    if (o.contains("transform"))
        obj.model = readTransform(o["transform"], where + ".transform");
    std::string cull = readString(o, "cull", "none", where);
    obj.cull = cull == "back" ? Cull::Back : cull == "front" ? Cull::Front : Cull::None;
    return obj;
}

Scene loadScene(const fs::path& file)
{
    std::ifstream in(file);
    if (!in)
        throw Error("cannot open scene file " + file.string());
    json j;
    try {
        j = json::parse(in);
    } catch (const json::parse_error& e) {
        throw Error(file.string() + ": invalid JSON: " + e.what());
    }
    if (!j.is_object())
        throw Error(file.string() + ": the top level must be a JSON object");

    checkKeys(j, "", {"image", "camera", "lights", "materials", "objects", "shading", "light_cutoff"});
    Scene s;
    if (j.contains("image")) {
        const json& im = j["image"];
        checkKeys(im, "image", {"width", "height", "background"});
        s.width = int(readNumber(im, "width", s.width, "image"));
        s.height = int(readNumber(im, "height", s.height, "image"));
        s.background = readVec(im, "background", s.background, "image");
    }
    if (j.contains("camera")) {
        const json& c = j["camera"];
        checkKeys(c, "camera", {"eye", "target", "up", "fovy_deg", "near", "far"});
        Camera cam;
        cam.eye = readVec3(c, "eye", cam.eye, "camera");
        cam.target = readVec3(c, "target", cam.target, "camera");
        cam.up = readVec3(c, "up", cam.up, "camera");
        cam.fovyDeg = readNumber(c, "fovy_deg", cam.fovyDeg, "camera");
        cam.zNear = readNumber(c, "near", cam.zNear, "camera");
        cam.zFar = readNumber(c, "far", cam.zFar, "camera");
        s.camera = cam;
    }

    if (!j.contains("lights")) {
        s.lights.push_back(Light{});
    } else {
        const json& ls = j["lights"];
        if (!ls.is_array())
            throw Error("lights: expected an array");
        if (ls.size() > size_t(kMaxLights)) {
            throw Error("lights: " + std::to_string(ls.size()) + " lights, at most " + std::to_string(kMaxLights) +
                        " are supported");
        }
        for (size_t i = 0; i < ls.size(); ++i) {
            std::string where = "lights[" + std::to_string(i) + "]";
            checkKeys(ls[i], where, {"position", "space", "ambient", "diffuse", "specular", "attenuation", "range"});
            Light l;
            l.position = readVec(ls[i], "position", l.position, where);
            std::string space = readString(ls[i], "space", "view", where);
            if (space != "view" && space != "world") {
                throw Error(where + ".space: expected \"view\" or \"world\", got \"" + space + "\"");
            }
            l.worldSpace = space == "world";
            l.ambient = readVec(ls[i], "ambient", l.ambient, where);
            l.diffuse = readVec(ls[i], "diffuse", l.diffuse, where);
            l.specular = readVec(ls[i], "specular", l.specular, where);
            l.attenuation = readVec3(ls[i], "attenuation", l.attenuation, where);
            l.range = readNumber(ls[i], "range", l.range, where);
            if (ls[i].contains("range") && !(l.range >= 0)) {
                throw Error(where + ".range: expected a number >= 0, got " + ls[i]["range"].dump());
            }
            s.lights.push_back(l);
        }
    }

    MtlMaterials mtl;
    const fs::path folder = file.parent_path();
    const std::vector<Material> materialList = readMaterials(j, folder, mtl);

    if (!j.contains("objects") || !j["objects"].is_array() || j["objects"].empty()) {
        throw Error(file.string() + ": \"objects\" must be a non-empty array");
    }
    for (size_t i = 0; i < j["objects"].size(); ++i)
        s.objects.push_back(readObject(j["objects"][i], "objects[" + std::to_string(i) + "]", folder, materialList, mtl));

    // Shading: space "world" is the same model in other coordinates (clshade's README: the
    // two agree to float rounding), so it is drawn in view space like "view". precision and
    // power choose clshade's arithmetic, not the model: this renderer always uses GL floats
    // and the built-in pow. mode is the default of --mode.
    if (j.contains("shading")) {
        const json& sh = j["shading"];
        checkKeys(sh, "shading", {"space", "mode", "precision", "power"});
        readChoice(sh, "space", "view", "world", "shading");
        s.mode = readString(sh, "mode", "pixel", "shading");
        if (s.mode != "pixel" && s.mode != "vertex") {
            throw Error("shading.mode: expected \"pixel\" or \"vertex\", got \"" + s.mode + "\"");
        }
        const std::string precision = readString(sh, "precision", "precise", "shading");
        if (precision != "precise" && precision != "fast" && precision != "double") {
            throw Error("shading.precision: expected \"precise\", \"fast\" or \"double\", got \"" + precision +
                        "\"");
        }
        readChoice(sh, "power", "stable", "naive", "shading");
    }
    // The cutoff skips lights whose contribution is small: not implemented, only 0 (exact).
    if (readNumber(j, "light_cutoff", 0, "scene") != 0) {
        throw Error("light_cutoff: got " + j["light_cutoff"].dump() + ", clshade-glref implements only 0 (every light)");
    }
    return s;
}

// ------------------------------------------------------------------------------------------------
// Meshes
// ------------------------------------------------------------------------------------------------
using OmTriMesh = OpenMesh::TriMesh_ArrayKernelT<>;
// For meshes that need texture coordinates: OpenMesh's TriMesh triangulates a polygon before
// its reader assigns the per-corner texture coordinates and then puts them on the wrong
// halfedges, so textured meshes are read as polygons and triangulated here.
using OmPolyMesh = OpenMesh::PolyMesh_ArrayKernelT<>;

// How a mesh is read: with uvs (textured or mapped materials), with tangents (mapped
// materials; needs uvs), and with the triangles grouped by `faceGroup` (per-face materials:
// the group of each of the file's faces, in order).
struct MeshOptions {
    bool withUvs = false, withTangents = false;
    std::vector<int> faceGroup;
    bool operator<(const MeshOptions& o) const
    {
        return std::tie(withUvs, withTangents, faceGroup) < std::tie(o.withUvs, o.withTangents, o.faceGroup);
    }
};

struct Mesh {
    // Interleaved position.xyz, normal.xyz, then uv when withUvs, then tangent.xyzw (w: the
    // handedness) when withTangents: `stride` floats a vertex.
    std::vector<float> vertices;
    std::vector<uint32_t> indices; // sorted by group
    // groupStart[g] .. groupStart[g + 1]: the indices of the triangles of face group g.
    std::vector<size_t> groupStart;
    bool withUvs = false, withTangents = false;
    size_t stride() const { return 6 + (withUvs ? 2 : 0) + (withTangents ? 4 : 0); }
    size_t vertexCount() const { return vertices.size() / stride(); }
    size_t triangleCount() const { return indices.size() / 3; }
    glm::dvec3 position(size_t v) const
    {
        const float* p = &vertices[stride() * v];
        return {p[0], p[1], p[2]};
    }
};

// Area-weighted normals over the welded triangles (OpenMesh vertex indices, 3 each): the sum
// of the unnormalised face cross products, normalised; a vertex in no triangle gets +Z.
template <class OmMesh>
std::vector<glm::dvec3> areaWeightedNormals(const OmMesh& om, const std::vector<uint32_t>& triangles)
{
    auto point = [&](uint32_t v) {
        const auto& p = om.point(typename OmMesh::VertexHandle(int(v)));
        return glm::dvec3(p[0], p[1], p[2]);
    };
    std::vector<glm::dvec3> normals(om.n_vertices(), glm::dvec3(0));
    for (size_t t = 0; t < triangles.size(); t += 3) {
        uint32_t a = triangles[t], b = triangles[t + 1], c = triangles[t + 2];
        glm::dvec3 n = glm::cross(point(b) - point(a), point(c) - point(a)); // length = 2 * area
        normals[a] += n;
        normals[b] += n;
        normals[c] += n;
    }
    return normals;
}

// The triangles of `triangles` (3 indices each) reordered by group; groupStart as in Mesh.
void sortByGroup(std::vector<uint32_t>& triangles, const std::vector<int>& triangleGroup, size_t groups,
                 std::vector<size_t>& groupStart)
{
    std::vector<uint32_t> sorted;
    sorted.reserve(triangles.size());
    groupStart.assign(1, 0);
    for (size_t g = 0; g < groups; ++g) {
        for (size_t t = 0; t < triangleGroup.size(); ++t) {
            if (triangleGroup[t] == int(g))
                sorted.insert(sorted.end(), triangles.begin() + 3 * t, triangles.begin() + 3 * t + 3);
        }
        groupStart.push_back(sorted.size());
    }
    triangles.swap(sorted);
}

// What OpenMesh found in a file.
struct FileContents {
    bool fileNormals = false, cornerUvs = false, vertexUvs = false;
};

// Reads `path` into `om` (with its uvs when options.withUvs); checks that a mesh that needs
// uvs has them and that per-face materials match OpenMesh's faces.
template <class OmMesh>
FileContents readOpenMesh(const fs::path& path, const MeshOptions& options, OmMesh& om)
{
    const bool withUvs = options.withUvs;
    om.request_vertex_normals();
    om.request_vertex_texcoords2D();
    if (withUvs)
        om.request_halfedge_texcoords2D();
    OpenMesh::IO::Options opt = OpenMesh::IO::Options::VertexNormal;
    opt += OpenMesh::IO::Options::VertexTexCoord;
    if (withUvs)
        opt += OpenMesh::IO::Options::FaceTexCoord;
    if (!fs::exists(path))
        throw Error("mesh file not found: " + path.string());
    if (!OpenMesh::IO::read_mesh(om, path.string(), opt)) {
        throw Error("cannot read mesh " + path.string());
    }
    FileContents c;
    c.fileNormals = opt.check(OpenMesh::IO::Options::VertexNormal);
    c.cornerUvs = withUvs && opt.check(OpenMesh::IO::Options::FaceTexCoord);
    c.vertexUvs = withUvs && opt.check(OpenMesh::IO::Options::VertexTexCoord);
    if (withUvs && !c.cornerUvs && !c.vertexUvs) {
        throw Error("mesh " + path.string() +
                    " has no texture coordinates, and its material maps a texture or uses a mapping");
    }
    if (!options.faceGroup.empty() && options.faceGroup.size() != om.n_faces()) {
        throw Error("mesh " + path.string() + ": OpenMesh read " + std::to_string(om.n_faces()) + " faces of its " +
                    std::to_string(options.faceGroup.size()) + " f lines, so its usemtl materials cannot be assigned");
    }
    return c;
}

// The mesh's triangles over output vertices: one per distinct (OpenMesh vertex, uv) pair.
struct SplitTriangles {
    std::vector<int> source;         // per output vertex: the OpenMesh vertex
    std::vector<glm::vec2> uvs;      // per output vertex
    std::vector<uint32_t> indices;   // output vertices, 3 per triangle
    std::vector<uint32_t> welded;    // OpenMesh vertices, 3 per triangle
    std::vector<int> triangleGroup;  // per triangle: its face's group
};

// Fans every polygon from its first corner. Without uvs the output vertices are OpenMesh's,
// in its order; vertices in no face are kept (they count for the framing camera).
template <class OmMesh>
SplitTriangles splitAtUvSeams(const OmMesh& om, const FileContents& c, const MeshOptions& options)
{
    SplitTriangles out;
    std::map<std::tuple<int, float, float>, uint32_t> remap;
    auto addVertex = [&](int v, glm::vec2 uv) {
        auto [it, inserted] = remap.try_emplace(std::make_tuple(v, uv.x, uv.y), uint32_t(out.source.size()));
        if (inserted) {
            out.source.push_back(v);
            out.uvs.push_back(uv);
        }
        return it->second;
    };
    if (!options.withUvs) {
        for (auto v : om.vertices())
            addVertex(v.idx(), glm::vec2(0));
    }
    std::vector<uint32_t> corners, cornerSources;
    for (auto f : om.faces()) {
        corners.clear();
        cornerSources.clear();
        for (auto he : om.fh_range(f)) {
            auto v = om.to_vertex_handle(he);
            glm::vec2 uv(0);
            if (c.cornerUvs) {
                uv = {om.texcoord2D(he)[0], om.texcoord2D(he)[1]};
            } else if (c.vertexUvs) {
                uv = {om.texcoord2D(v)[0], om.texcoord2D(v)[1]};
            }
            corners.push_back(addVertex(v.idx(), uv));
            cornerSources.push_back(uint32_t(v.idx()));
        }
        for (size_t k = 1; k + 1 < corners.size(); ++k) {
            out.indices.insert(out.indices.end(), {corners[0], corners[k], corners[k + 1]});
            out.welded.insert(out.welded.end(), {cornerSources[0], cornerSources[k], cornerSources[k + 1]});
            out.triangleGroup.push_back(options.faceGroup.empty() ? 0 : options.faceGroup[size_t(f.idx())]);
        }
    }
    std::vector<bool> used(om.n_vertices(), false);
    for (int v : out.source)
        used[size_t(v)] = true;
    for (auto v : om.vertices()) {
        if (!used[size_t(v.idx())])
            addVertex(v.idx(), glm::vec2(0));
    }
    return out;
}

// Per OpenMesh vertex: the file's normal (normalised) where it has one, else the area-weighted
// one. OpenMesh also adds vertices of its own (copies of a vertex on a "complex edge") that get
// no file normal: those use the area-weighted one too. `computed` counts those.
template <class OmMesh>
std::vector<glm::dvec3> vertexNormals(const OmMesh& om, const FileContents& c, const std::vector<uint32_t>& welded,
                                      size_t& computed)
{
    std::vector<glm::dvec3> normals = areaWeightedNormals(om, welded);
    computed = 0;
    for (auto v : om.vertices()) {
        glm::dvec3& n = normals[v.idx()];
        const auto& fn = om.normal(v);
        if (c.fileNormals && fn.sqrnorm() > 0) {
            n = {fn[0], fn[1], fn[2]};
        } else {
            ++computed;
        }
        double len = glm::length(n);
        n = len > 0 ? n / len : glm::dvec3(0, 0, 1); // a vertex in no triangle
    }
    return normals;
}

// Loads any format OpenMesh reads; polygons become fans from their first corner (as TriMesh
// does). Normals from the file are used (normalised) when it has them; otherwise area-weighted
// vertex normals are computed: the sum of the unnormalised face cross products around each
// vertex, normalised. With `withUvs`, texture coordinates come from the file, per corner (OBJ
// vt) or per vertex, and a vertex whose corners have different ones is split into one vertex
// per distinct coordinate (normals stay those of the welded vertex, so seams stay invisible);
// a file without any is an error. With `withTangents`, each vertex gets its tangent frame
// (tangent_frame.h), which splits the vertices where mirrored uvs meet.
template <class OmMesh>
Mesh loadMeshAs(const fs::path& path, const MeshOptions& options)
{
    OmMesh om;
    const FileContents contents = readOpenMesh(path, options, om);
    SplitTriangles split = splitAtUvSeams(om, contents, options);
    size_t computed = 0;
    const std::vector<glm::dvec3> normals = vertexNormals(om, contents, split.welded, computed);
    auto point = [&](int v) {
        const auto& p = om.point(typename OmMesh::VertexHandle(v));
        return glm::dvec3(p[0], p[1], p[2]);
    };

    Mesh mesh;
    mesh.withUvs = options.withUvs;
    mesh.withTangents = options.withTangents;
    // Tangents, on the vertices split at uv seams; a mirrored-uv vertex is split again.
    glref::TangentFrame frame;
    if (options.withTangents) {
        glref::TangentInput in;
        for (size_t i = 0; i < split.source.size(); ++i) {
            in.positions.push_back(point(split.source[i]));
            in.normals.push_back(normals[size_t(split.source[i])]);
            in.uvs.push_back(glm::dvec2(split.uvs[i]));
        }
        in.triangles = split.indices;
        frame = glref::computeTangents(in);
        mesh.indices = frame.triangles;
    } else {
        for (uint32_t i = 0; i < split.source.size(); ++i)
            frame.source.push_back(i);
        mesh.indices = split.indices;
    }
    const size_t groups =
        options.faceGroup.empty() ? 1 : size_t(*std::max_element(options.faceGroup.begin(), options.faceGroup.end())) + 1;
    sortByGroup(mesh.indices, split.triangleGroup, groups, mesh.groupStart);

    const size_t stride = mesh.stride();
    mesh.vertices.resize(stride * frame.source.size());
    for (size_t i = 0; i < frame.source.size(); ++i) {
        float* out = &mesh.vertices[stride * i];
        const size_t s = frame.source[i];
        const glm::dvec3 p = point(split.source[s]), n = normals[size_t(split.source[s])];
        for (int k = 0; k < 3; ++k) {
            out[k] = float(p[k]);
            out[3 + k] = float(n[k]);
        }
        if (mesh.withUvs) {
            out[6] = split.uvs[s].x;
            out[7] = split.uvs[s].y;
        }
        for (int k = 0; mesh.withTangents && k < 4; ++k)
            out[8 + k] = float(frame.tangents[i][k]);
    }
    std::cerr << "mesh " << path.string() << ": " << mesh.vertexCount() << " vertices";
    if (mesh.withUvs) {
        std::cerr << " (" << om.n_vertices() << " before splitting at texture seams), uvs per "
                  << (contents.cornerUvs ? "corner" : "vertex");
    }
    if (mesh.withTangents)
        std::cerr << ", tangents (" << frame.splitVertices << " vertices split at mirrored uvs)";
    std::cerr << ", " << mesh.triangleCount() << " triangles, normals ";
    if (!contents.fileNormals) {
        std::cerr << "computed (area-weighted)\n";
    } else {
        std::cerr << "from the file (" << computed << " vertices without one: area-weighted)\n";
    }
    return mesh;
}

// Meshes with uvs or per-face materials are read as polygons; the others as triangles
// (OpenMesh's TriMesh), as before uvs existed.
Mesh loadMesh(const fs::path& path, const MeshOptions& options)
{
    if (options.withUvs || !options.faceGroup.empty())
        return loadMeshAs<OmPolyMesh>(path, options);
    return loadMeshAs<OmTriMesh>(path, options);
}

// ------------------------------------------------------------------------------------------------
// Camera
// ------------------------------------------------------------------------------------------------

// Frames the world-space bounding sphere of all objects (centre of their box, radius to the
// farthest vertex), looking down -Z, with a 10 % margin for the narrower of the two fields of view.
Camera frameObjects(const Scene& scene, const std::vector<const Mesh*>& meshes, double aspect)
{
    glm::dvec3 lo(HUGE_VAL), hi(-HUGE_VAL);
    std::vector<glm::dvec3> world;
    for (size_t i = 0; i < scene.objects.size(); ++i) {
        for (size_t v = 0; v < meshes[i]->vertexCount(); ++v) {
            glm::dvec3 p = glm::dvec3(scene.objects[i].model * glm::dvec4(meshes[i]->position(v), 1));
            lo = glm::min(lo, p);
            hi = glm::max(hi, p);
            world.push_back(p);
        }
    }
    Camera cam;
    glm::dvec3 c = world.empty() ? glm::dvec3(0) : 0.5 * (lo + hi);
    double r = 0;
    for (const auto& p : world)
        r = std::max(r, glm::length(p - c));
    if (r == 0)
        r = 1;
    double halfFovy = glm::radians(cam.fovyDeg) / 2;
    double halfFov = std::min(halfFovy, std::atan(std::tan(halfFovy) * aspect));
    double dist = r / std::sin(halfFov) * 1.1;
    cam.target = c;
    cam.eye = c + glm::dvec3(0, 0, dist);
    cam.up = {0, 1, 0};
    cam.zNear = std::max(dist - 2 * r, dist * 1e-3);
    cam.zFar = dist + 2 * r;
    return cam;
}

std::string cameraJson(const Camera& c)
{
    json j = {{"eye", {c.eye.x, c.eye.y, c.eye.z}},
              {"target", {c.target.x, c.target.y, c.target.z}},
              {"up", {c.up.x, c.up.y, c.up.z}},
              {"fovy_deg", c.fovyDeg},
              {"near", c.zNear},
              {"far", c.zFar}};
    return j.dump();
}

// ------------------------------------------------------------------------------------------------
// Shaders. The lighting model, in view space, for both modes:
//   colour = Ke + sum_i [ Ka*La_i + att_i * (Kd*Ld_i*max(N.L,0) + Ks*Ls_i*max(R.V,0)^shininess) ]
// component-wise RGBA; the specular term is not gated by N.L; shininess 0 means power 1; the
// framebuffer clamps to [0,1].
//
// Textures (the classic textured GLSL shaders; texture() is GLSL 1.30's name for texture2D()):
//   T = texture(base, uv), times or plus texture(second, uv)
//   modulate: colour = Ke + lit * T, lit = sum_i [ Ka*La_i + att_i * (...) ];  replace: colour = T
//   mask: if (texture(mask, uv).r < threshold) { colour as above } else discard;
// Per vertex, the vertex shader lights (lit, without Ke) and the fragment shader samples and
// combines: Ke + interpolated lit * T. Each program is compiled for the maps it uses (BASE_MAP,
// SECOND_MAP, MASK_MAP defined or not): without any, it is the untextured shader exactly.
// ------------------------------------------------------------------------------------------------
const char* kLightingGlsl = R"(
const int MAX_LIGHTS = 16;
uniform int  uNumLights;
uniform vec4 uLightPos[MAX_LIGHTS];  // view space; w = 0: direction towards the light
uniform vec4 uLightAmbient[MAX_LIGHTS];
uniform vec4 uLightDiffuse[MAX_LIGHTS];
uniform vec4 uLightSpecular[MAX_LIGHTS];
uniform vec3 uLightAtten[MAX_LIGHTS];  // kc, kl, kq
uniform float uLightRange[MAX_LIGHTS]; // point lights: no diffuse or specular beyond it; < 0: none
uniform vec4 uKe, uKa, uKd, uKs;
uniform float uShininess;

// Adds every light's terms to `colour`. P: view-space position, n: view-space normal (not
// necessarily unit).
vec4 addLights(vec4 colour, vec3 P, vec3 n) {
  vec3 N = normalize(n);
  vec3 V = normalize(-P);
  for (int i = 0; i < uNumLights; ++i) {
    vec3 L;
    float att;
    if (uLightPos[i].w == 0.0) {
      L = normalize(uLightPos[i].xyz);
      att = 1.0;
    } else {
      L = normalize(uLightPos[i].xyz - P);
      float d = length(uLightPos[i].xyz - P);
      att = 1.0 / (uLightAtten[i].x + uLightAtten[i].y * d + uLightAtten[i].z * d * d);
      if (uLightRange[i] >= 0.0 && d > uLightRange[i])
        att = 0.0;
    }
    vec3 R = reflect(-L, N);
    float rv = max(dot(R, V), 0.0);
    // Shininess 0 gives power 1 everywhere, also where R.V <= 0 (clshade's 0^0 = 1).
    float spec = uShininess > 0.0 ? pow(rv, uShininess) : 1.0;
    colour += uKa * uLightAmbient[i]
            + att * (uKd * uLightDiffuse[i] * max(dot(N, L), 0.0) + uKs * uLightSpecular[i] * spec);
  }
  return colour;
}

vec4 shade(vec3 P, vec3 n) { return addLights(uKe, P, n); }
)";

// The samplers of the fragment shaders. Texture unit 0: base, 1: second, 2: mask.
const char* kTextureGlsl = R"(
#if defined(BASE_MAP) || defined(MASK_MAP) || defined(MAPPING)
in vec2 vUV;
#endif
#ifdef BASE_MAP
uniform sampler2D uBaseMap;
uniform bool uReplace;  // texture_mode "replace"
#ifdef SECOND_MAP
uniform sampler2D uSecondMap;
uniform bool uCombineAdd;  // combine "add" (else "multiply")
#endif
vec4 textureColour(vec2 uv) {
  vec4 tex = texture(uBaseMap, uv);
#ifdef SECOND_MAP
  vec4 second = texture(uSecondMap, uv);
  tex = uCombineAdd ? tex + second : tex * second;
#endif
  return tex;
}
#endif
#ifdef MASK_MAP
uniform sampler2D uMaskMap;
uniform float uMaskThreshold;
// Whether the fragment is kept: mask.r < threshold, or (MTL map_d, opacity) the opposite.
bool maskKeeps(vec2 uv) {
  bool below = texture(uMaskMap, uv).r < uMaskThreshold;
#ifdef MASK_INVERT
  return !below;
#else
  return below;
#endif
}
#endif
)";

// Surface mapping, per pixel (the mapping specification). Texture unit 3: normal map, 4: height
// map. MAPPING is defined with one of MAPPING_NORMAL, _BUMP, _PARALLAX, _OCCLUSION, _RELIEF;
// NORMAL_MAP where the normal comes from the normal map (at the shifted uv for parallax,
// occlusion and relief). The searches sample with textureLod level 0: there are no mipmaps, and
// inside non-uniform loops implicit derivatives are undefined.
const char* kMappingGlsl = R"(
#ifdef MAPPING
in vec4 vTangent;  // view space; w: the handedness
uniform sampler2D uNormalMap;
uniform sampler2D uHeightMap;
uniform bool uNormalFlipY;  // normal_map_y "-y"
uniform float uBumpMultiplier;
uniform float uHeightScale;
uniform int uLayers;
uniform int uRefinement;

float heightAt(vec2 uv) { return textureLod(uHeightMap, uv, 0.0).r; }
float depthAt(vec2 uv) { return 1.0 - heightAt(uv); }
// A tangent-space normal in view space; N where it has zero length.
vec3 toView(vec3 nts, vec3 T, vec3 B, vec3 N) {
  vec3 v = nts.x * T + nts.y * B + nts.z * N;
  float l = length(v);
  return l > 0.0 ? v / l : N;
}

bool usable(vec3 v) {
  float l = length(v);
  return l > 0.0 && !isinf(l) && !isnan(l);
}

// n = max(1, round(mix(layers, ceil(layers / 4), |V_ts.z|))), rounding half away from zero.
int layerCount(float vz) {
  float l = float(uLayers);
  return int(max(1.0, floor(mix(l, ceil(l / 4.0), abs(vz)) + 0.5)));
}

// The search's offset P for the whole depth: V_ts.xy / max(V_ts.z, 1e-3) * height_scale.
vec2 searchOffset(vec3 Vts) { return Vts.xy / max(Vts.z, 1e-3) * uHeightScale; }

// Steep parallax with parallax occlusion's interpolation (Tatarchuk).
vec2 occlusionUv(vec2 uv, vec3 Vts) {
  int n = layerCount(Vts.z);
  vec2 delta = searchOffset(Vts) / float(n);
  float stepDepth = 1.0 / float(n);
  vec2 uvc = uv, uvPrev = uv;
  float layer = 0.0;
  int i = 0;
  while (i < n && depthAt(uvc) > layer) {
    uvPrev = uvc;
    uvc -= delta;
    layer += stepDepth;
    ++i;
  }
  if (i == 0) return uv;
  float after = depthAt(uvc) - layer;
  float before = depthAt(uvPrev) - (layer - stepDepth);
  float wgt = after - before == 0.0 ? 0.0 : after / (after - before);
  return uvPrev * wgt + uvc * (1.0 - wgt);
}

// Relief mapping (Policarpo): linear search, then binary refinement.
vec2 reliefUv(vec2 uv, vec3 Vts) {
  int n = layerCount(Vts.z);
  vec2 P = searchOffset(Vts);
  int found = 0;
  for (int i = 1; i <= n; ++i) {
    float s = float(i) / float(n);
    if (depthAt(uv - s * P) <= s) { found = i; break; }
  }
  float s = 1.0;
  if (found > 0) {
    float lo = float(found - 1) / float(n), hi = float(found) / float(n);
    for (int r = 0; r < uRefinement; ++r) {
      float mid = (lo + hi) / 2.0;
      if (depthAt(uv - mid * P) <= mid) hi = mid; else lo = mid;
    }
    s = hi;
  }
  return uv - s * P;
}

// Replaces uv (parallax, occlusion, relief) and the normal n (normal map or bump) of the pixel
// at view-space position P. Where N, the projected tangent or the direction to the eye has no
// length, the pixel is not mapped.
void mapSurface(vec3 P, inout vec2 uv, inout vec3 n) {
  if (!usable(n) || !usable(P)) return;
  vec3 N = normalize(n);
  vec3 t = vTangent.xyz - N * dot(N, vTangent.xyz);
  if (!usable(t)) return;
  vec3 T = normalize(t);
  vec3 B = (vTangent.w < 0.0 ? -1.0 : 1.0) * cross(N, T);
  vec3 V = normalize(-P);
  vec3 Vts = vec3(dot(V, T), dot(V, B), dot(V, N));
#if defined(MAPPING_BUMP)
  vec2 d = 1.0 / vec2(textureSize(uHeightMap, 0));
  float hu = (heightAt(uv + vec2(d.x, 0.0)) - heightAt(uv - vec2(d.x, 0.0))) / (2.0 * d.x);
  float hv = (heightAt(uv + vec2(0.0, d.y)) - heightAt(uv - vec2(0.0, d.y))) / (2.0 * d.y);
  n = toView(vec3(-uBumpMultiplier * hu, -uBumpMultiplier * hv, 1.0), T, B, N);
#elif defined(MAPPING_PARALLAX)
  uv = uv + uHeightScale * (heightAt(uv) - 0.5) * Vts.xy;
#elif defined(MAPPING_OCCLUSION)
  uv = occlusionUv(uv, Vts);
#elif defined(MAPPING_RELIEF)
  uv = reliefUv(uv, Vts);
#endif
#ifdef NORMAL_MAP
  vec3 nts = 2.0 * texture(uNormalMap, uv).rgb - 1.0;
  if (uNormalFlipY) nts.y = -nts.y;
  n = toView(nts, T, B, N);
#endif
}
#endif
)";

const char* kVertexPixelMode = R"(
in vec3 aPosition;
in vec3 aNormal;
uniform mat4 uModelView;
uniform mat4 uProjection;
uniform mat3 uNormalMatrix;
out vec3 vPosition;  // view space
out vec3 vNormal;    // view space, unnormalised
#if defined(BASE_MAP) || defined(MASK_MAP) || defined(MAPPING)
in vec2 aUV;
out vec2 vUV;
#endif
#ifdef MAPPING
in vec4 aTangent;    // w: the handedness
out vec4 vTangent;   // the model-view matrix's upper 3x3 applied to xyz, unnormalised
#endif
void main() {
  vec4 P = uModelView * vec4(aPosition, 1.0);
  vPosition = P.xyz;
  vNormal = uNormalMatrix * aNormal;
#if defined(BASE_MAP) || defined(MASK_MAP) || defined(MAPPING)
  vUV = aUV;
#endif
#ifdef MAPPING
  vTangent = vec4(mat3(uModelView) * aTangent.xyz, aTangent.w);
#endif
  gl_Position = uProjection * P;
}
)";

// The mask is tested at the unshifted uv (it decides coverage); the maps are sampled at the
// uv mapSurface gives.
const char* kFragmentPixelMode = R"(
in vec3 vPosition;
in vec3 vNormal;
out vec4 fragColour;
void main() {
#ifdef MASK_MAP
  if (maskKeeps(vUV)) {
#endif
  vec3 n = vNormal;
#if defined(BASE_MAP) || defined(MAPPING)
  vec2 uv = vUV;
#endif
#ifdef MAPPING
  mapSurface(vPosition, uv, n);
#endif
#ifdef BASE_MAP
  vec4 tex = textureColour(uv);
  fragColour = uReplace ? tex : uKe + addLights(vec4(0.0), vPosition, n) * tex;
#else
  fragColour = shade(vPosition, n);
#endif
#ifdef MASK_MAP
  } else discard;
#endif
}
)";

const char* kVertexVertexMode = R"(
in vec3 aPosition;
in vec3 aNormal;
uniform mat4 uModelView;
uniform mat4 uProjection;
uniform mat3 uNormalMatrix;
smooth out vec4 vColour;  // with BASE_MAP the lit part only (no Ke), else the colour
#if defined(BASE_MAP) || defined(MASK_MAP)
in vec2 aUV;
out vec2 vUV;
#endif
void main() {
  vec4 P = uModelView * vec4(aPosition, 1.0);
#ifdef BASE_MAP
  vColour = addLights(vec4(0.0), P.xyz, uNormalMatrix * aNormal);
#else
  vColour = shade(P.xyz, uNormalMatrix * aNormal);
#endif
#if defined(BASE_MAP) || defined(MASK_MAP)
  vUV = aUV;
#endif
  gl_Position = uProjection * P;
}
)";

const char* kFragmentVertexMode = R"(
smooth in vec4 vColour;
out vec4 fragColour;
#ifdef BASE_MAP
uniform vec4 uKe;
#endif
void main() {
#ifdef MASK_MAP
  if (maskKeeps(vUV)) {
#endif
#ifdef BASE_MAP
  vec4 tex = textureColour(vUV);
  fragColour = uReplace ? tex : uKe + vColour * tex;
#else
  fragColour = vColour;
#endif
#ifdef MASK_MAP
  } else discard;
#endif
}
)";

GLuint compileShader(GLenum type, const std::vector<const char*>& parts, const char* name)
{
    GLuint s = gl.CreateShader(type);
    gl.ShaderSource(s, GLsizei(parts.size()), parts.data(), nullptr);
    gl.CompileShader(s);
    GLint ok = 0, logLength = 0;
    gl.GetShaderiv(s, GL_COMPILE_STATUS, &ok);
    gl.GetShaderiv(s, GL_INFO_LOG_LENGTH, &logLength);
    if (!ok) {
        std::string log(size_t(std::max(logLength, 1)), '\0');
        gl.GetShaderInfoLog(s, GLsizei(log.size()), nullptr, log.data());
        gl.DeleteShader(s);
        throw Error(std::string("cannot compile the ") + name + " shader:\n" + log);
    }
    return s;
}

// Which maps a program samples and how it maps the surface.
struct ProgramKey {
    bool base = false, second = false, mask = false, maskInvert = false;
    Mapping mapping = Mapping::None;
    bool normalMap = false; // the normal comes from the normal map
    bool operator<(const ProgramKey& o) const
    {
        return std::tie(base, second, mask, maskInvert, mapping, normalMap) <
               std::tie(o.base, o.second, o.mask, o.maskInvert, o.mapping, o.normalMap);
    }
};

// Gouraud (per-vertex) mode ignores the mapping: maps are a per-pixel effect.
ProgramKey programKey(const Material& m, bool vertexMode)
{
    ProgramKey k{!m.baseMap.empty(), !m.secondMap.empty(), !m.maskMap.empty(), m.maskInvert};
    if (!vertexMode) {
        k.mapping = m.mapping;
        k.normalMap = m.mapping != Mapping::None && m.mapping != Mapping::Bump && !m.normalMap.empty();
    }
    return k;
}

// Builds the program for `vertexMode` (Gouraud) or pixel mode (Phong), sampling the maps of
// `key`. `versionLine` is "#version 330 core\n" or, on a compatibility context,
// "#version 130\n": the sources are valid in both. Leaves the program in use.
GLuint buildProgram(bool vertexMode, ProgramKey key, const char* versionLine)
{
    static const char* const kMappingDefines[] = {"", "MAPPING_NORMAL", "MAPPING_BUMP", "MAPPING_PARALLAX",
                                                  "MAPPING_OCCLUSION", "MAPPING_RELIEF"};
    std::string defines;
    if (key.base)
        defines += "#define BASE_MAP 1\n";
    if (key.second)
        defines += "#define SECOND_MAP 1\n";
    if (key.mask)
        defines += "#define MASK_MAP 1\n";
    if (key.maskInvert)
        defines += "#define MASK_INVERT 1\n";
    if (key.mapping != Mapping::None)
        defines += std::string("#define MAPPING 1\n#define ") + kMappingDefines[int(key.mapping)] + " 1\n";
    if (key.normalMap)
        defines += "#define NORMAL_MAP 1\n";
    const char* d = defines.c_str();
    GLuint vs, fs;
    if (vertexMode) {
        vs = compileShader(GL_VERTEX_SHADER, {versionLine, d, kLightingGlsl, kVertexVertexMode}, "vertex-mode vertex");
        fs = compileShader(GL_FRAGMENT_SHADER, {versionLine, d, kTextureGlsl, kFragmentVertexMode},
                           "vertex-mode fragment");
    } else {
        vs = compileShader(GL_VERTEX_SHADER, {versionLine, d, kVertexPixelMode}, "pixel-mode vertex");
        fs = compileShader(GL_FRAGMENT_SHADER, {versionLine, d, kLightingGlsl, kTextureGlsl, kMappingGlsl, kFragmentPixelMode},
                           "pixel-mode fragment");
    }
    GLuint p = gl.CreateProgram();
    gl.AttachShader(p, vs);
    gl.AttachShader(p, fs);
    gl.BindAttribLocation(p, 0, "aPosition");
    gl.BindAttribLocation(p, 1, "aNormal");
    gl.BindAttribLocation(p, 2, "aUV");
    gl.BindAttribLocation(p, 3, "aTangent");
    gl.BindFragDataLocation(p, 0, "fragColour");
    gl.LinkProgram(p);
    gl.DeleteShader(vs); // flagged; freed with the program
    gl.DeleteShader(fs);
    GLint ok = 0, logLength = 0;
    gl.GetProgramiv(p, GL_LINK_STATUS, &ok);
    gl.GetProgramiv(p, GL_INFO_LOG_LENGTH, &logLength);
    if (!ok) {
        std::string log(size_t(std::max(logLength, 1)), '\0');
        gl.GetProgramInfoLog(p, GLsizei(log.size()), nullptr, log.data());
        gl.DeleteProgram(p);
        throw Error("cannot link the shader program:\n" + log);
    }
    gl.UseProgram(p);
    gl.Uniform1i(gl.GetUniformLocation(p, "uBaseMap"), 0);
    gl.Uniform1i(gl.GetUniformLocation(p, "uSecondMap"), 1);
    gl.Uniform1i(gl.GetUniformLocation(p, "uMaskMap"), 2);
    gl.Uniform1i(gl.GetUniformLocation(p, "uNormalMap"), 3);
    gl.Uniform1i(gl.GetUniformLocation(p, "uHeightMap"), 4);
    checkGl("building the shader program");
    return p;
}

// ------------------------------------------------------------------------------------------------
// Textures
// ------------------------------------------------------------------------------------------------

// An image as an OpenGL texture without mipmaps: RGBA8 for 8-bit files (value / 255, no
// gamma), RGBA32F otherwise. Grey becomes (g, g, g, 1), grey + alpha (g, g, g, a), RGB gets
// alpha 1. Row 0 of a GL texture is t = 0, the image's bottom row, so the rows are uploaded
// bottom first. One texture per (file, wrap, filter).
class Texture {
public:
    Texture(const fs::path& file, bool clamp, bool nearest, const std::string& where)
    {
        const std::string name = file.string();
        if (!fs::is_regular_file(file))
            throw Error(where + ": no such image file \"" + name + "\"");
        OIIO::ImageSpec config;
        config.attribute("oiio:UnassociatedAlpha", 1); // straight alpha, as stored
        auto in = OIIO::ImageInput::open(name, &config);
        if (!in)
            throw Error(where + ": cannot read the image \"" + name + "\": " + OIIO::geterror());
        const OIIO::ImageSpec& spec = in->spec();
        const int w = spec.width, h = spec.height, nc = spec.nchannels;
        if (w <= 0 || h <= 0 || nc <= 0)
            throw Error(where + ": \"" + name + "\" is empty");
        const bool bytes = spec.format == OIIO::TypeDesc::UINT8;
        const size_t pixels = size_t(w) * size_t(h);
        std::vector<uint8_t> raw;  // 8-bit files
        std::vector<float> source; // others
        bool ok;
        if (bytes) {
            raw.resize(pixels * size_t(nc));
            ok = in->read_image(0, 0, 0, nc, OIIO::TypeDesc::UINT8, raw.data());
        } else {
            source.resize(pixels * size_t(nc));
            ok = in->read_image(0, 0, 0, nc, OIIO::TypeDesc::FLOAT, source.data());
        }
        if (!ok)
            throw Error(where + ": cannot read the image \"" + name + "\": " + in->geterror());

        // RGBA, bottom row first; `one` is the alpha of images without one.
        auto expand = [&](const auto* src, auto* dst, auto one) {
            for (int y = 0; y < h; ++y) {
                const auto* row = src + size_t(h - 1 - y) * size_t(w) * size_t(nc);
                for (int x = 0; x < w; ++x) {
                    const auto* p = row + size_t(x) * size_t(nc);
                    auto* q = dst + (size_t(y) * size_t(w) + size_t(x)) * 4;
                    q[0] = p[0];
                    q[1] = nc >= 3 ? p[1] : p[0];
                    q[2] = nc >= 3 ? p[2] : p[0];
                    q[3] = nc == 2 ? p[1] : nc >= 4 ? p[3] : one;
                }
            }
        };
        gl.GenTextures(1, &id_);
        gl.BindTexture(GL_TEXTURE_2D, id_);
        gl.PixelStorei(GL_UNPACK_ALIGNMENT, 1);
        if (bytes) {
            std::vector<uint8_t> rgba(pixels * 4);
            expand(raw.data(), rgba.data(), uint8_t(255));
            gl.TexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, w, h, 0, GL_RGBA, GL_UNSIGNED_BYTE, rgba.data());
        } else {
            std::vector<float> rgba(pixels * 4);
            expand(source.data(), rgba.data(), 1.0f);
            gl.TexImage2D(GL_TEXTURE_2D, 0, GL_RGBA32F, w, h, 0, GL_RGBA, GL_FLOAT, rgba.data());
        }
        const GLint filter = nearest ? GL_NEAREST : GL_LINEAR, wrap = clamp ? GL_CLAMP_TO_EDGE : GL_REPEAT;
        gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, filter);
        gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, filter);
        gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, wrap);
        gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, wrap);
        gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_BASE_LEVEL, 0);
        gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAX_LEVEL, 0); // no mipmaps
        gl.BindTexture(GL_TEXTURE_2D, 0);
        checkGl("uploading a texture");
        std::cerr << "texture " << name << ": " << w << "x" << h << ", " << nc << " channels, "
                  << (bytes ? "RGBA8" : "RGBA32F") << ", " << (nearest ? "nearest" : "linear") << ", "
                  << (clamp ? "clamp" : "repeat") << "\n";
    }
    ~Texture() { gl.DeleteTextures(1, &id_); }
    Texture(const Texture&) = delete;
    Texture& operator=(const Texture&) = delete;

    GLuint id() const { return id_; }

private:
    GLuint id_ = 0;
};

// ------------------------------------------------------------------------------------------------
// OSMesa context and framebuffer
// ------------------------------------------------------------------------------------------------

// An OSMesa context, current for its lifetime. Prefers OpenGL 3.3 core (GLSL 330); falls back to
// a 3.0 compatibility context (GLSL 130).
class Context {
public:
    Context()
    {
        const int core[] = {OSMESA_FORMAT,
                            OSMESA_RGBA,
                            OSMESA_DEPTH_BITS,
                            24,
                            OSMESA_STENCIL_BITS,
                            0,
                            OSMESA_ACCUM_BITS,
                            0,
                            OSMESA_PROFILE,
                            OSMESA_CORE_PROFILE,
                            OSMESA_CONTEXT_MAJOR_VERSION,
                            3,
                            OSMESA_CONTEXT_MINOR_VERSION,
                            3,
                            0};
        ctx_ = OSMesaCreateContextAttribs(core, nullptr);
        if (ctx_) {
            glslVersion_ = "#version 330 core\n";
        } else {
            std::cerr << "warning: no OpenGL 3.3 core context; trying 3.0 compatibility, GLSL 130\n";
            const int compat[] = {OSMESA_FORMAT,
                                  OSMESA_RGBA,
                                  OSMESA_DEPTH_BITS,
                                  24,
                                  OSMESA_STENCIL_BITS,
                                  0,
                                  OSMESA_ACCUM_BITS,
                                  0,
                                  OSMESA_PROFILE,
                                  OSMESA_COMPAT_PROFILE,
                                  OSMESA_CONTEXT_MAJOR_VERSION,
                                  3,
                                  OSMESA_CONTEXT_MINOR_VERSION,
                                  0,
                                  0};
            ctx_ = OSMesaCreateContextAttribs(compat, nullptr);
            glslVersion_ = "#version 130\n";
        }
        if (!ctx_)
            throw Error("cannot create an OSMesa context (OpenGL 3.3 core or 3.0 compat)");
        // Rendering goes to an FBO (Framebuffer below); OSMesa's own buffer is only a placeholder.
        // This keeps OSMesa's copy of its buffer to client memory, done at every glFinish, out of
        // the timings.
        if (!OSMesaMakeCurrent(ctx_, placeholder_, GL_UNSIGNED_BYTE, 1, 1)) {
            OSMesaDestroyContext(ctx_);
            throw Error("OSMesaMakeCurrent failed");
        }
        gl.load();
    }
    ~Context() { OSMesaDestroyContext(ctx_); }
    Context(const Context&) = delete;
    Context& operator=(const Context&) = delete;

    const char* glslVersionLine() const { return glslVersion_; }

private:
    OSMesaContext ctx_ = nullptr;
    const char* glslVersion_ = nullptr;
    unsigned char placeholder_[4] = {};
};

// An RGBA8 colour + 24-bit depth framebuffer object, single-sampled, bound while it lives.
class Framebuffer {
public:
    Framebuffer(int width, int height)
    {
        gl.GenRenderbuffers(2, rbo_);
        gl.BindRenderbuffer(GL_RENDERBUFFER, rbo_[0]);
        gl.RenderbufferStorage(GL_RENDERBUFFER, GL_RGBA8, width, height);
        gl.BindRenderbuffer(GL_RENDERBUFFER, rbo_[1]);
        gl.RenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT24, width, height);
        gl.GenFramebuffers(1, &fbo_);
        gl.BindFramebuffer(GL_FRAMEBUFFER, fbo_);
        gl.FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, rbo_[0]);
        gl.FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, rbo_[1]);
        GLenum status = gl.CheckFramebufferStatus(GL_FRAMEBUFFER);
        checkGl("creating the framebuffer");
        if (status != GL_FRAMEBUFFER_COMPLETE) {
            throw Error("framebuffer " + std::to_string(width) + "x" + std::to_string(height) +
                        " is incomplete (status " + std::to_string(status) + ")");
        }
    }
    ~Framebuffer()
    {
        gl.BindFramebuffer(GL_FRAMEBUFFER, 0);
        gl.DeleteFramebuffers(1, &fbo_);
        gl.DeleteRenderbuffers(2, rbo_);
    }
    Framebuffer(const Framebuffer&) = delete;
    Framebuffer& operator=(const Framebuffer&) = delete;

private:
    GLuint fbo_ = 0, rbo_[2] = {0, 0};
};

// One mesh in GL buffers: a VBO of interleaved positions + normals (+ uvs, attribute 2, +
// tangents, attribute 3), an index buffer, a VAO.
class GpuMesh {
public:
    explicit GpuMesh(const Mesh& m)
    {
        gl.GenVertexArrays(1, &vao_);
        gl.BindVertexArray(vao_);
        gl.GenBuffers(2, buffers_);
        gl.BindBuffer(GL_ARRAY_BUFFER, buffers_[0]);
        gl.BufferData(GL_ARRAY_BUFFER, GLsizeiptr(m.vertices.size() * sizeof(float)), m.vertices.data(),
                      GL_STATIC_DRAW);
        gl.BindBuffer(GL_ELEMENT_ARRAY_BUFFER, buffers_[1]);
        gl.BufferData(GL_ELEMENT_ARRAY_BUFFER, GLsizeiptr(m.indices.size() * sizeof(uint32_t)), m.indices.data(),
                      GL_STATIC_DRAW);
        const GLsizei stride = GLsizei(m.stride() * sizeof(float));
        gl.VertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, stride, nullptr);
        gl.VertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, stride, reinterpret_cast<const void*>(3 * sizeof(float)));
        gl.EnableVertexAttribArray(0);
        gl.EnableVertexAttribArray(1);
        if (m.withUvs) {
            gl.VertexAttribPointer(2, 2, GL_FLOAT, GL_FALSE, stride, reinterpret_cast<const void*>(6 * sizeof(float)));
            gl.EnableVertexAttribArray(2);
        }
        if (m.withTangents) {
            gl.VertexAttribPointer(3, 4, GL_FLOAT, GL_FALSE, stride, reinterpret_cast<const void*>(8 * sizeof(float)));
            gl.EnableVertexAttribArray(3);
        }
        gl.BindVertexArray(0);
        checkGl("uploading a mesh");
    }
    ~GpuMesh()
    {
        gl.DeleteVertexArrays(1, &vao_);
        gl.DeleteBuffers(2, buffers_);
    }
    GpuMesh(const GpuMesh&) = delete;
    GpuMesh& operator=(const GpuMesh&) = delete;

    // Draws `count` indices from index `first`.
    void draw(size_t first, size_t count) const
    {
        gl.BindVertexArray(vao_);
        gl.DrawElements(GL_TRIANGLES, GLsizei(count), GL_UNSIGNED_INT,
                        reinterpret_cast<const void*>(first * sizeof(uint32_t)));
    }

private:
    GLuint vao_ = 0, buffers_[2] = {0, 0};
};

// ------------------------------------------------------------------------------------------------
// Drawing
// ------------------------------------------------------------------------------------------------
void setUniform(GLuint prog, const char* name, const glm::dvec4& v)
{
    glm::vec4 x(v);
    gl.Uniform4fv(gl.GetUniformLocation(prog, name), 1, glm::value_ptr(x));
}

// Uploads the lights, transformed to view space. Constant for the whole run.
void setLights(GLuint prog, const std::vector<Light>& lights, const glm::dmat4& view)
{
    std::vector<glm::vec4> pos, amb, dif, spe;
    std::vector<glm::vec3> att;
    std::vector<GLfloat> range;
    for (const Light& l : lights) {
        range.push_back(GLfloat(l.range));
        pos.push_back(glm::vec4(l.worldSpace ? view * l.position : l.position));
        amb.push_back(glm::vec4(l.ambient));
        dif.push_back(glm::vec4(l.diffuse));
        spe.push_back(glm::vec4(l.specular));
        att.push_back(glm::vec3(l.attenuation));
    }
    const GLsizei n = GLsizei(lights.size());
    gl.Uniform1i(gl.GetUniformLocation(prog, "uNumLights"), n);
    if (n == 0)
        return;
    gl.Uniform4fv(gl.GetUniformLocation(prog, "uLightPos"), n, glm::value_ptr(pos[0]));
    gl.Uniform4fv(gl.GetUniformLocation(prog, "uLightAmbient"), n, glm::value_ptr(amb[0]));
    gl.Uniform4fv(gl.GetUniformLocation(prog, "uLightDiffuse"), n, glm::value_ptr(dif[0]));
    gl.Uniform4fv(gl.GetUniformLocation(prog, "uLightSpecular"), n, glm::value_ptr(spe[0]));
    gl.Uniform3fv(gl.GetUniformLocation(prog, "uLightAtten"), n, glm::value_ptr(att[0]));
    gl.Uniform1fv(gl.GetUniformLocation(prog, "uLightRange"), n, range.data());
}

// The textures of one material, bound to units 0 (base), 1 (second), 2 (mask), 3 (normal
// map), 4 (height map); nullptr where the material has none.
struct MaterialTextures {
    const Texture* base = nullptr;
    const Texture* second = nullptr;
    const Texture* mask = nullptr;
    const Texture* normal = nullptr;
    const Texture* height = nullptr;
};

// One draw call: the triangles of one object that share a material.
struct DrawItem {
    const Object* object = nullptr;
    const Material* material = nullptr;
    const GpuMesh* mesh = nullptr;
    size_t first = 0, count = 0; // in the mesh's indices
    GLuint program = 0;
    MaterialTextures textures;
};

// Everything one frame needs, already on the GL side.
struct Frame {
    glm::dmat4 view{1.0}, projection{1.0};
    glm::dvec4 background{0, 0, 0, 1};
    std::vector<DrawItem> items;
};

void bindTexture(int unit, const Texture* t)
{
    if (!t)
        return;
    gl.ActiveTexture(GLenum(GL_TEXTURE0 + unit));
    gl.BindTexture(GL_TEXTURE_2D, t->id());
}

// The material's uniforms and textures in `program`.
void setMaterial(GLuint program, const Material& m, const MaterialTextures& t)
{
    setUniform(program, "uKe", m.Ke);
    setUniform(program, "uKa", m.Ka);
    setUniform(program, "uKd", m.Kd);
    setUniform(program, "uKs", m.Ks);
    gl.Uniform1f(gl.GetUniformLocation(program, "uShininess"), GLfloat(m.shininess));
    if (!m.usesUvs())
        return;
    gl.Uniform1i(gl.GetUniformLocation(program, "uReplace"), m.replace ? 1 : 0);
    gl.Uniform1i(gl.GetUniformLocation(program, "uCombineAdd"), m.combineAdd ? 1 : 0);
    gl.Uniform1f(gl.GetUniformLocation(program, "uMaskThreshold"), GLfloat(m.maskThreshold));
    gl.Uniform1i(gl.GetUniformLocation(program, "uNormalFlipY"), m.normalMapFlipY ? 1 : 0);
    gl.Uniform1f(gl.GetUniformLocation(program, "uBumpMultiplier"), GLfloat(m.bumpMultiplier));
    gl.Uniform1f(gl.GetUniformLocation(program, "uHeightScale"), GLfloat(m.heightScale));
    gl.Uniform1i(gl.GetUniformLocation(program, "uLayers"), m.layers);
    gl.Uniform1i(gl.GetUniformLocation(program, "uRefinement"), m.refinement);
    bindTexture(0, t.base);
    bindTexture(1, t.second);
    bindTexture(2, t.mask);
    bindTexture(3, t.normal);
    bindTexture(4, t.height);
}

// Clears and draws every item. The caller times this plus glFinish.
void drawFrame(const Frame& fr)
{
    gl.ClearColor(GLfloat(fr.background.r), GLfloat(fr.background.g), GLfloat(fr.background.b),
                  GLfloat(fr.background.a));
    gl.Clear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    const glm::mat4 proj(fr.projection);
    GLuint current = 0;
    for (const DrawItem& item : fr.items) {
        const GLuint program = item.program;
        if (program != current) {
            gl.UseProgram(program);
            gl.UniformMatrix4fv(gl.GetUniformLocation(program, "uProjection"), 1, GL_FALSE, glm::value_ptr(proj));
            current = program;
        }
        const Object& o = *item.object;
        const glm::dmat4 mv = fr.view * o.model;
        const glm::mat4 modelView(mv);
        const glm::mat3 normalMatrix(glm::transpose(glm::inverse(glm::dmat3(mv))));
        gl.UniformMatrix4fv(gl.GetUniformLocation(program, "uModelView"), 1, GL_FALSE, glm::value_ptr(modelView));
        gl.UniformMatrix3fv(gl.GetUniformLocation(program, "uNormalMatrix"), 1, GL_FALSE, glm::value_ptr(normalMatrix));
        setMaterial(program, *item.material, item.textures);
        if (o.cull == Cull::None) {
            gl.Disable(GL_CULL_FACE);
        } else {
            gl.Enable(GL_CULL_FACE);
            gl.CullFace(o.cull == Cull::Back ? GL_BACK : GL_FRONT);
        }
        item.mesh->draw(item.first, item.count);
    }
}

// The GL objects of a run, each made once: meshes, programs (one per ProgramKey) and textures
// (one per file, wrap and filter).
struct GpuResources {
    std::map<const Mesh*, std::unique_ptr<GpuMesh>> meshes;
    std::map<ProgramKey, GLuint> programs;
    std::map<std::tuple<fs::path, bool, bool>, std::unique_ptr<Texture>> textures;
    GpuResources() = default;
    GpuResources(const GpuResources&) = delete;
    GpuResources& operator=(const GpuResources&) = delete;
    ~GpuResources()
    {
        for (const auto& [key, p] : programs)
            gl.DeleteProgram(p);
    }

    const Texture* texture(const fs::path& file, const Material& m, const char* field)
    {
        if (file.empty())
            return nullptr;
        auto& t = textures[std::make_tuple(file, m.clamp, m.nearest)];
        if (!t)
            t = std::make_unique<Texture>(file, m.clamp, m.nearest, "material \"" + m.name + "\" " + field);
        return t.get();
    }
};

// Adds the draw items of object `o` drawn with `mesh`: one per face group (per-face materials),
// else one, each with its program and textures.
void addDrawItems(Frame& frame, const Object& o, const Mesh& mesh, GpuResources& res, const std::vector<Light>& lights,
                  bool vertexMode, const char* glslVersionLine)
{
    auto& g = res.meshes[&mesh];
    if (!g)
        g = std::make_unique<GpuMesh>(mesh);
    const std::vector<size_t>& start = mesh.groupStart;
    for (size_t group = 0; group + 1 < start.size(); ++group) {
        const Material& m = o.faceMaterials.empty() ? o.material : o.faceMaterials[group];
        const ProgramKey key = programKey(m, vertexMode);
        GLuint& p = res.programs[key];
        if (!p) {
            p = buildProgram(vertexMode, key, glslVersionLine);
            setLights(p, lights, frame.view);
        }
        DrawItem item{&o, &m, g.get(), start[group], start[group + 1] - start[group], p, {}};
        item.textures = {res.texture(m.baseMap, m, "base_map"), res.texture(m.secondMap, m, "second_map"),
                         res.texture(m.maskMap, m, "mask_map"), res.texture(m.normalMap, m, "normal_map"),
                         res.texture(m.heightMap, m, "height_map")};
        if (item.count > 0)
            frame.items.push_back(item);
    }
}

// Reads the bound framebuffer back as RGBA8, top row first.
std::vector<uint8_t> readPixelsTopDown(int width, int height)
{
    std::vector<uint8_t> bottomUp(size_t(width) * height * 4), topDown(bottomUp.size());
    gl.PixelStorei(GL_PACK_ALIGNMENT, 1);
    gl.ReadPixels(0, 0, width, height, GL_RGBA, GL_UNSIGNED_BYTE, bottomUp.data());
    checkGl("glReadPixels");
    const size_t row = size_t(width) * 4;
    for (int y = 0; y < height; ++y) {
        std::copy_n(bottomUp.data() + size_t(height - 1 - y) * row, row, topDown.data() + y * row);
    }
    return topDown;
}

void writePng(const std::string& path, int width, int height, const std::vector<uint8_t>& rgba)
{
    auto out = OIIO::ImageOutput::create(path);
    if (!out)
        throw Error("cannot write " + path + ": " + OIIO::geterror());
    OIIO::ImageSpec spec(width, height, 4, OIIO::TypeDesc::UINT8);
    // The pixels are straight (unassociated) alpha, as GL wrote them: without this OIIO would
    // un-premultiply RGB by alpha on the way to PNG.
    spec.attribute("oiio:UnassociatedAlpha", 1);
    if (!out->open(path, spec) || !out->write_image(OIIO::TypeDesc::UINT8, rgba.data()) || !out->close()) {
        throw Error("cannot write " + path + ": " + out->geterror());
    }
}

double median(std::vector<double> v)
{
    std::sort(v.begin(), v.end());
    size_t n = v.size();
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

int run(int argc, char** argv)
{
    std::string scenePath, outPath, size, mode, timeJson;
    int repeat = 1;
    CLI::App app{"clshade-glref: render a clshade scene with OpenGL (Mesa llvmpipe, OSMesa)"};
    app.add_option("scene", scenePath, "scene file (JSON)")->required()->check(CLI::ExistingFile);
    app.add_option("-o,--output", outPath, "output image (8-bit RGBA PNG)")->required();
    app.add_option("--size", size, "image size WxH, overrides image.width/height");
    app.add_option("--mode", mode, "lighting per pixel (Phong) or per vertex (Gouraud); default: shading.mode")
        ->check(CLI::IsMember({"pixel", "vertex"}));
    app.add_option("--repeat", repeat, "render N times, timing each")->check(CLI::PositiveNumber);
    app.add_option("--time-json", timeJson, "write the timings to this JSON file");
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        return app.exit(e);
    }

    Scene scene = loadScene(scenePath);
    if (mode.empty())
        mode = scene.mode;
    if (!size.empty()) {
        int w = 0, h = 0;
        char extra = 0;
        if (std::sscanf(size.c_str(), "%dx%d%c", &w, &h, &extra) != 2) {
            throw Error("--size: expected WxH (e.g. 1920x1080), got \"" + size + "\"");
        }
        scene.width = w;
        scene.height = h;
    }
    if (scene.width <= 0 || scene.height <= 0) {
        throw Error("image size " + std::to_string(scene.width) + "x" + std::to_string(scene.height) +
                    " is not positive");
    }

    // Meshes, each file loaded once per way of reading it (MeshOptions).
    std::map<std::pair<fs::path, MeshOptions>, Mesh> meshFiles;
    std::vector<const Mesh*> meshes;
    size_t triangles = 0;
    for (const Object& o : scene.objects) {
        const auto key = std::make_pair(o.mesh, MeshOptions{o.usesUvs(), o.usesTangents(), o.faceGroup});
        auto it = meshFiles.find(key);
        if (it == meshFiles.end())
            it = meshFiles.emplace(key, loadMesh(key.first, key.second)).first;
        meshes.push_back(&it->second);
        triangles += it->second.triangleCount();
    }

    const double aspect = double(scene.width) / scene.height;
    const Camera cam = scene.camera ? *scene.camera : frameObjects(scene, meshes, aspect);
    std::cerr << "camera" << (scene.camera ? "" : " (framed)") << ": " << cameraJson(cam) << "\n";

    Context context;
    std::cerr << "GL: " << gl.GetString(GL_RENDERER) << ", " << gl.GetString(GL_VERSION) << ", GLSL "
              << gl.GetString(GL_SHADING_LANGUAGE_VERSION) << "\n";
    Framebuffer framebuffer(scene.width, scene.height);
    gl.Viewport(0, 0, scene.width, scene.height);
    gl.Enable(GL_DEPTH_TEST);
    gl.DepthFunc(GL_LESS);
    gl.ClearDepth(1.0);
    gl.Disable(GL_DITHER);
    gl.FrontFace(GL_CCW);

    Frame frame;
    frame.view = glm::lookAt(cam.eye, cam.target, cam.up);
    frame.projection = glm::perspective(glm::radians(cam.fovyDeg), aspect, cam.zNear, cam.zFar);
    frame.background = scene.background;
    GpuResources resources;
    for (size_t i = 0; i < scene.objects.size(); ++i)
        addDrawItems(frame, scene.objects[i], *meshes[i], resources, scene.lights, mode == "vertex",
                     context.glslVersionLine());
    checkGl("setting up");

    // The timed part: clear + draw + glFinish, N times. The first run includes llvmpipe's
    // shader compilation; the median is meant to hide it.
    std::vector<double> ms;
    for (int i = 0; i < repeat; ++i) {
        auto t0 = std::chrono::steady_clock::now();
        drawFrame(frame);
        gl.Finish();
        auto t1 = std::chrono::steady_clock::now();
        ms.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
    }
    checkGl("drawing");
    std::cerr << "first run " << ms.front() << " ms (includes llvmpipe's shader compilation)\n";

    writePng(outPath, scene.width, scene.height, readPixelsTopDown(scene.width, scene.height));

    json timing = {{"median_ms", median(ms)}, {"min_ms", *std::min_element(ms.begin(), ms.end())},
                   {"runs", repeat},          {"width", scene.width},
                   {"height", scene.height},  {"triangles", triangles}};
    std::cout << timing.dump() << std::endl;
    if (!timeJson.empty()) {
        std::ofstream t(timeJson);
        t << timing.dump(2) << "\n";
        if (!t)
            throw Error("cannot write " + timeJson);
    }
    return 0;
}

} // namespace

int main(int argc, char** argv)
{
    try {
        return run(argc, argv);
    } catch (const Error& e) {
        std::cerr << "clshade-glref: " << e.what() << "\n";
        return 1;
    } catch (const glref::InputError& e) {
        std::cerr << "clshade-glref: " << e.what() << "\n";
        return 1;
    } catch (const std::exception& e) {
        std::cerr << "clshade-glref: unexpected error: " << e.what() << "\n";
        return 2;
    }
}
