// The MTL parser and the binding of an OBJ's usemtl names to scene materials.
#include "host/scene/mtl.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <fstream>
#include <iterator>
#include <optional>
#include <set>

#include <string.h> // memmem

#include "host/common/errors.h"
#include "host/mesh/mesh_readers.h"
#include "host/mesh/mesh_text.h"
#include "host/scene/asset_path.h"

namespace clshade {
namespace {

bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\v' || c == '\f'; }

std::string_view trim(std::string_view s)
{
    while (!s.empty() && is_space(s.front()))
        s.remove_prefix(1);
    while (!s.empty() && is_space(s.back()))
        s.remove_suffix(1);
    return s;
}

std::vector<std::string_view> tokens(std::string_view s)
{
    std::vector<std::string_view> out;
    size_t at = 0;
    while (at < s.size()) {
        while (at < s.size() && is_space(s[at]))
            ++at;
        const size_t start = at;
        while (at < s.size() && !is_space(s[at]))
            ++at;
        if (at > start)
            out.push_back(s.substr(start, at - start));
    }
    return out;
}

std::string in_quotes(std::string_view s)
{
    return "\"" + std::string(s.substr(0, 60)) + (s.size() > 60 ? "...\"" : "\"");
}

std::string lower(std::string_view s)
{
    std::string out(s);
    for (char& c : out)
        c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return out;
}

// A whole token as a finite decimal number.
std::optional<double> number(std::string_view token)
{
    double d = 0;
    const char* begin = token.data();
    if (!token.empty() && token[0] == '+')
        ++begin;
    const auto [end, ec] = std::from_chars(begin, token.data() + token.size(), d);
    if (ec != std::errc() || end != token.data() + token.size() || !std::isfinite(d))
        return std::nullopt;
    return d;
}

// The text before a '#' comment (a '#' that starts a token).
std::string_view before_comment(std::string_view line)
{
    for (size_t i = 0; i < line.size(); ++i)
        if (line[i] == '#' && (i == 0 || is_space(line[i - 1])))
            return line.substr(0, i);
    return line;
}

// Statements that are accepted and ignored: illumination models, refraction, transmission
// filter, reflection and the maps of channels clshade's model has no texture for.
const std::set<std::string>& ignored_statements()
{
    static const std::set<std::string> s = {"illum",  "ni",     "tf",     "sharpness", "map_ka", "map_ks",
                                            "map_ns", "map_ke", "refl",   "decal",     "map_aat", "pr",
                                            "pm",     "ps",     "pc",     "pcr",       "aniso",  "anisor",
                                            "map_pr", "map_pm", "map_ps"};
    return s;
}

class MtlParser {
public:
    MtlParser(std::string_view text, const std::filesystem::path& file) : text_(text), file_(file) {}

    MtlLibrary parse()
    {
        MtlLibrary lib;
        lib.file = file_;
        mesh_text::Lines lines(text_);
        std::string_view line;
        while (lines.next(line)) {
            line_ = lines.number();
            const std::vector<std::string_view> t = tokens(before_comment(line));
            if (t.empty())
                continue;
            key_ = std::string(t[0]);
            const std::string key = lower(t[0]);
            const std::vector<std::string_view> args(t.begin() + 1, t.end());
            if (key == "newmtl") {
                // The rest of the line before a comment (a name may hold spaces).
                const std::string_view code = before_comment(line);
                const std::string name(trim(code.substr(code.find(t[0]) + t[0].size())));
                if (name.empty())
                    fail("no name", "a material name");
                if (lib.find(name) != nullptr)
                    fail(in_quotes(name) + " is already defined", "a unique material name");
                Material m;
                m.name = m.mtl_name = name;
                m.from_mtl = file_;
                lib.materials.push_back(m);
                wrap_set_ = false;
                continue;
            }
            if (ignored_statements().count(key) != 0)
                continue;
            const bool known = key == "ka" || key == "kd" || key == "ks" || key == "ke" || key == "ns" ||
                               key == "d" || key == "tr" || key == "map_kd" || key == "map_d" || key == "bump" ||
                               key == "map_bump" || key == "norm" || key == "map_disp" || key == "disp";
            if (!known) {
                // Once a statement a file (26 materials with map_refl give one warning).
                warn("statement:" + key, key_ + ": unknown statement",
                     "ignored (clshade reads newmtl, Ka, Kd, Ks, Ke, Ns, d, Tr, map_Kd, map_d, map_bump, bump, "
                     "norm, map_Disp, disp; README.md's MTL table lists those it ignores silently)");
                continue;
            }
            if (lib.materials.empty())
                fail("before any newmtl", "newmtl NAME first");
            Material& m = lib.materials.back();
            if (key == "ka" || key == "kd" || key == "ks" || key == "ke") {
                glm::dvec4& k = key == "ka" ? m.ka : key == "kd" ? m.kd : key == "ks" ? m.ks : m.ke;
                const glm::dvec3 c = colour(args);
                k = glm::dvec4(c, k.w);
            } else if (key == "ns") {
                m.shininess = scalar(args, 0, 1e6);
            } else if (key == "d" || key == "tr") {
                if (!args.empty() && args[0] == "-halo")
                    fail("-halo", "a number from 0 to 1 (d -halo is not supported)");
                const double v = scalar(args, 0, 1);
                // The dissolve is the alpha of Ke: with the Ka, Kd and Ks alphas 0, it is
                // the alpha of every covered pixel (the seed's Ke alpha of 1 is opaque).
                m.ke.w = key == "d" ? v : 1 - v;
            } else {
                texture(key, args, m);
            }
        }
        lib.warnings = std::move(warnings_);
        return lib;
    }

private:
    [[noreturn]] void fail(const std::string& got, const std::string& expected) const
    {
        throw input_error(file_.string(), ": line ", line_, ": ", key_, ": ", got, ", expected ", expected);
    }

    // A warning at the current line, kept once a key.
    void warn(const std::string& key, const std::string& message, const std::string& outcome)
    {
        warnings_.add(file_.string() + "|" + key, Warning{file_.string(), line_, message, outcome});
    }

    double value(std::string_view token, double min, double max, const std::string& expected) const
    {
        const std::optional<double> d = number(token);
        if (!d || *d < min || *d > max)
            fail("got " + in_quotes(token), expected);
        return *d;
    }

    glm::dvec3 colour(const std::vector<std::string_view>& args) const
    {
        const std::string expected = "1 or 3 finite numbers >= 0 (r [g b]; spectral and xyz are not supported)";
        if (args.size() != 1 && args.size() != 3)
            fail(std::to_string(args.size()) + " values", expected);
        glm::dvec3 c;
        for (int i = 0; i < 3; ++i)
            c[i] = value(args[args.size() == 1 ? 0 : i], 0, HUGE_VAL, expected);
        return c;
    }

    double scalar(const std::vector<std::string_view>& args, double min, double max) const
    {
        const std::string expected = "one finite number from " + format(min) + " to " + format(max);
        if (args.size() != 1)
            fail(std::to_string(args.size()) + " values", expected);
        return value(args[0], min, max, expected);
    }

    static std::string format(double d)
    {
        std::string s = std::to_string(d);
        s.erase(s.find_last_not_of('0') + 1);
        if (!s.empty() && s.back() == '.')
            s.pop_back();
        return s;
    }

    // A map statement: options, then the file name (the rest of the line).
    void texture(const std::string& key, const std::vector<std::string_view>& args, Material& m)
    {
        const bool bump = key == "bump" || key == "map_bump";
        std::optional<bool> clamp;
        double bm = 1;
        size_t i = 0;
        auto on_off = [&](std::string_view option) {
            if (i + 1 >= args.size() || (args[i + 1] != "on" && args[i + 1] != "off"))
                fail(std::string(option) + " " + (i + 1 < args.size() ? in_quotes(args[i + 1]) : "(nothing)"),
                     "on or off after " + std::string(option));
            return args[(i += 2) - 1] == "on";
        };
        while (i < args.size() && args[i].size() > 1 && args[i][0] == '-') {
            const std::string option = lower(args[i]);
            if (option == "-o" || option == "-s") {
                // 1 to 3 numbers; only the identity can be applied (the kernels' texture
                // bindings have no offset or scale).
                const double identity = option == "-o" ? 0 : 1;
                size_t n = 0;
                std::string shown = option;
                while (i + 1 < args.size() && n < 3 && number(args[i + 1])) {
                    const double v = *number(args[i + 1]);
                    shown += " " + std::string(args[i + 1]);
                    if (v != identity)
                        fail(shown + ": texture " + (option == "-o" ? "offsets" : "scales") + " are not supported",
                             option + (option == "-o" ? " 0 0 0" : " 1 1 1") + " (the identity) or no " + option);
                    ++i;
                    ++n;
                }
                if (n == 0)
                    fail(option + " " + (i + 1 < args.size() ? in_quotes(args[i + 1]) : "(nothing)"),
                         "1 to 3 numbers after " + option);
                ++i;
            } else if (option == "-clamp") {
                clamp = on_off("-clamp");
            } else if (option == "-blendu" || option == "-blendv" || option == "-cc") {
                on_off(option); // accepted, without effect
            } else if (option == "-bm" && bump) {
                if (i + 1 >= args.size())
                    fail("-bm (nothing)", "a number after -bm");
                bm = value(args[i + 1], -HUGE_VAL, HUGE_VAL, "a finite number > 0 after -bm");
                if (!(bm > 0))
                    fail("got \"-bm " + std::string(args[i + 1]) + "\" (material \"" + m.name + "\")",
                         "a finite number > 0 after -bm");
                i += 2;
            } else {
                fail("option " + in_quotes(args[i]),
                     std::string("-o, -s, -clamp, -blendu, -blendv, -cc") + (bump ? ", -bm" : "") +
                         " followed by the file name");
            }
        }
        if (i >= args.size())
            fail("no file name", "an image file name after the options");
        std::string name(args[i]);
        for (size_t k = i + 1; k < args.size(); ++k)
            name += " " + std::string(args[k]);
        const AssetPath found = resolve_asset_path(name, file_.parent_path());
        const std::filesystem::path& path = found.resolved;
        if (!found.found) {
            std::error_code ec;
            if (std::filesystem::exists(path, ec))
                fail(found.both_spellings() + ": not a regular file",
                     "an image file (PNG, JPEG, TIFF or EXR), relative to the MTL file's folder");
            // One warning a missing file, however many statements name it.
            warn("texture:" + path.string(), key_ + " " + found.both_spellings() + ": no such file",
                 "the map is left out (material \"" + m.name + "\")");
            return;
        }
        if (key == "map_kd" || key == "map_d") {
            // One wrap mode for every map of a material.
            if (clamp) {
                const WrapMode w = *clamp ? WrapMode::Clamp : WrapMode::Repeat;
                if (wrap_set_ && w != m.wrap)
                    fail(std::string("-clamp ") + (*clamp ? "on" : "off"),
                         "the same -clamp as the material's other map (clshade has one wrap mode a material)");
                m.wrap = w;
                wrap_set_ = true;
            }
            if (key == "map_kd") {
                m.base_map = path;
            } else {
                // Opacity: discard where it is below 0.5.
                m.mask_map = path;
                m.mask_invert = true;
                m.mask_threshold = 0.5;
            }
        } else if (bump) {
            // The technique the map implies, unless the material has a normal map (the
            // more direct of the two; a scene file's mapping may choose another).
            m.height_map = path;
            m.bump_multiplier = bm;
            if (m.mapping == SurfaceMapping::None)
                m.mapping = SurfaceMapping::Bump;
        } else if (key == "norm") {
            m.normal_map = path;
            m.mapping = SurfaceMapping::Normal;
        } else {
            m.displacement_map = path;
        }
    }

    std::string_view text_;
    std::filesystem::path file_;
    size_t line_ = 0;
    std::string key_;
    bool wrap_set_ = false; // the current material's maps have set -clamp
    Warnings warnings_;
};

std::filesystem::path absolute_path(const std::filesystem::path& p)
{
    std::error_code ec;
    std::filesystem::path out = std::filesystem::weakly_canonical(p, ec);
    return ec ? std::filesystem::absolute(p) : out;
}

bool read_file(const std::filesystem::path& file, std::string& text)
{
    std::error_code ec;
    if (!std::filesystem::is_regular_file(file, ec))
        return false;
    std::ifstream in(file, std::ios::binary | std::ios::ate);
    if (!in)
        return false;
    const std::streamoff size = in.tellg();
    if (size < 0)
        return false;
    text.resize(static_cast<size_t>(size));
    in.seekg(0);
    return static_cast<bool>(in.read(text.data(), size)) || size == 0;
}

} // namespace

const Material* MtlLibrary::find(const std::string& name) const
{
    for (const Material& m : materials)
        if (m.mtl_name == name)
            return &m;
    return nullptr;
}

std::string MtlLibrary::names() const
{
    std::string out;
    for (const Material& m : materials)
        out += (out.empty() ? "\"" : ", \"") + m.mtl_name + "\"";
    return out.empty() ? "none" : out;
}

MtlLibrary parse_mtl(std::string_view text, const std::filesystem::path& file)
{
    return MtlParser(text, file).parse();
}

MtlLibrary load_mtl(const std::filesystem::path& file, const std::string& who)
{
    std::string text;
    if (!read_file(file, text)) {
        std::error_code ec;
        throw input_error(who, ": ", file.string(), ": cannot open MTL file (",
                          std::filesystem::exists(file, ec) ? "not a readable regular file" : "no such file",
                          "), expected a material library");
    }
    return parse_mtl(text, absolute_path(file));
}

ObjMaterialRefs scan_obj_materials(std::string_view text)
{
    // memmem for the two keywords (the scene parser scans every OBJ an object names
    // without a material, so this must cost little next to reading the mesh); lines are
    // counted only up to a hit.
    ObjMaterialRefs refs;
    std::set<std::string> seen;
    size_t counted = 0, line = 1; // newlines before `counted`
    for (const char* key : {"mtllib", "usemtl"}) {
        counted = 0;
        line = 1;
        size_t from = 0;
        while (from < text.size()) {
            const void* hit = memmem(text.data() + from, text.size() - from, key, 6);
            if (hit == nullptr)
                break;
            const size_t at = static_cast<size_t>(static_cast<const char*>(hit) - text.data());
            from = at + 6;
            // A statement: only white space before it on its line, white space after it.
            size_t start = at;
            while (start > 0 && (text[start - 1] == ' ' || text[start - 1] == '\t'))
                --start;
            if ((start > 0 && text[start - 1] != '\n') || at + 6 >= text.size() || !is_space(text[at + 6]))
                continue;
            line += static_cast<size_t>(std::count(text.begin() + counted, text.begin() + at, '\n'));
            counted = at;
            size_t end = text.find('\n', at);
            if (end == std::string_view::npos)
                end = text.size();
            std::string_view rest = text.substr(at + 6, end - at - 6);
            rest = trim(rest.substr(0, rest.find('#'))); // as the OBJ reader cuts the name
            if (key[0] == 'm') {
                for (std::string_view f : tokens(rest))
                    refs.libraries.push_back({std::string(f), line});
            } else if (!rest.empty() && seen.insert(std::string(rest)).second) {
                refs.names.push_back({std::string(rest), line});
            }
        }
    }
    return refs;
}

void read_obj_statements(Scene& scene, size_t index, const std::string& field, ObjMaterials materials)
{
    Object& o = scene.objects[index];
    std::string ext = o.mesh.extension().string();
    for (char& c : ext)
        c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    const bool required = materials == ObjMaterials::Required;
    std::string text;
    if (ext != ".obj" || !read_file(o.mesh, text)) {
        if (required)
            throw input_error(scene.file.string(), ": ", field, ": got \"mtl\" for the mesh \"", o.mesh.string(),
                              "\", expected a readable OBJ file with mtllib and usemtl");
        return;
    }
    const std::string obj = o.mesh.string();
    // Warnings are told apart by the file itself, however an object spells its path.
    std::error_code canonical_ec;
    const std::string obj_key = std::filesystem::weakly_canonical(o.mesh, canonical_ec).string();
    for (const ObjStatement& s : unknown_obj_statements(text))
        scene.warnings.add(obj_key + "|statement:" + s.keyword,
                           Warning{obj, s.line, s.keyword + ": unknown statement", "ignored"});
    if (materials == ObjMaterials::None)
        return;
    const ObjMaterialRefs refs = scan_obj_materials(text);
    if (refs.libraries.empty() || refs.names.empty()) {
        if (required)
            throw input_error(scene.file.string(), ": ", field, ": got \"mtl\", but \"", obj, "\" has no ",
                              refs.libraries.empty() ? "mtllib" : "usemtl",
                              ", expected an OBJ with mtllib and usemtl (or a material name)");
        if (refs.libraries.empty())
            return;
    }
    std::vector<MtlLibrary> libraries;
    bool missing = false; // a library that is not there: its names take the object's material
    for (const ObjMaterialRefs::Ref& ref : refs.libraries) {
        const AssetPath p = resolve_asset_path(ref.name, o.mesh.parent_path());
        std::error_code ec;
        if (!p.found && !std::filesystem::exists(p.resolved, ec)) {
            scene.warnings.add("mtllib:" + std::filesystem::weakly_canonical(p.resolved, ec).string(),
                               Warning{obj, ref.line, "mtllib " + p.both_spellings() + ": no such file",
                                       "its materials are left out (those faces take the object's material, \"" +
                                           scene.materials[o.material].name + "\")"});
            missing = true;
            continue;
        }
        libraries.push_back(
            load_mtl(p.resolved, obj + ": line " + std::to_string(ref.line) + ": mtllib \"" + p.written + "\""));
        scene.warnings.add_all(libraries.back().warnings);
    }
    for (const ObjMaterialRefs::Ref& use : refs.names) {
        const Material* found = nullptr;
        for (const MtlLibrary& lib : libraries)
            if ((found = lib.find(use.name)) != nullptr)
                break;
        if (found == nullptr && missing) {
            // With every library missing their warnings say it all; with some present the
            // name may be a typo of theirs.
            if (!libraries.empty())
                scene.warnings.add(obj_key + "|usemtl:" + use.name,
                                   Warning{obj, use.line, "usemtl \"" + use.name + "\": in none of the mtllib files found",
                                           "those faces take the object's material, \"" +
                                               scene.materials[o.material].name + "\""});
            continue;
        }
        if (found == nullptr) {
            std::string known;
            for (const MtlLibrary& lib : libraries)
                known += (known.empty() ? "" : "; ") + lib.file.filename().string() + ": " + lib.names();
            throw input_error(obj, ": line ", use.line, ": usemtl \"", use.name,
                              "\": no such material in its mtllib, expected one of (", known, ")");
        }
        // An override in the scene file, a material appended before, or a new one.
        int at = -1;
        for (size_t i = 0; i < scene.materials.size() && at < 0; ++i)
            if (scene.materials[i].from_mtl == found->from_mtl && scene.materials[i].mtl_name == found->mtl_name)
                at = static_cast<int>(i);
        if (at < 0) {
            scene.materials.push_back(*found);
            scene.materials.back().name = found->from_mtl.filename().string() + ":" + found->mtl_name;
            at = static_cast<int>(scene.materials.size() - 1);
        }
        o.face_materials[use.name] = at;
    }
}

} // namespace clshade
