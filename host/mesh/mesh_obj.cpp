// The OBJ reader: one pass over the lines, with the rules of host/mesh.h's contract.
#include <algorithm>
#include <unordered_map>
#include <unordered_set>
#include <vector>

#include "host/common/errors.h"
#include "host/mesh/mesh_readers.h"
#include "host/mesh/mesh_text.h"

namespace clshade {

using mesh_text::checked_coordinate;
using mesh_text::quoted;

RawMesh read_obj(std::string_view text, const std::string& name)
{
    static const char* const kind_name[3] = {"vertex", "texture coordinate", "normal"};
    static const char* const kind_plural[3] = {"vertices", "texture coordinates", "normals"};
    RawMesh raw;
    raw.drop_repeating_polygons = false;
    std::vector<glm::vec2> texcoords;
    std::vector<glm::vec3> normals;
    // Per corner (beside raw.corners): 1-based texture coordinate and normal indices, 0
    // where the corner has none.
    std::vector<uint32_t> corner_vt, corner_vn;
    long long count[3] = {0, 0, 0}; // v, vt, vn seen so far
    // References past the count seen so far (OBJ allows forward references), checked at
    // the end against the file's totals.
    struct Forward {
        size_t line;
        int kind;
        long long index;
    };
    std::vector<Forward> forward;
    std::vector<std::string_view> t; // the tokens of a line
    uint32_t current_material = 0;   // the usemtl in force (an index into raw.material_names)
    std::unordered_map<std::string, uint32_t> material_index; // usemtl name -> raw.material_names
    mesh_text::Lines lines(text);
    std::string_view line;
    while (lines.next(line)) {
        size_t at = 0;
        const std::string_view key = mesh_text::next_token(line, at);
        if (key.empty() || key[0] == '#')
            continue;
        const size_t number = lines.number();
        // A line that starts (after " \t\r\n") with a vertical tab or form feed is refused:
        // readers that trim only " \t\r\n" skip such a line, so its meaning is unclear.
        size_t first = 0;
        while (line[first] == ' ' || line[first] == '\t' || line[first] == '\r' || line[first] == '\n')
            ++first;
        if (line[first] == '\v' || line[first] == '\f')
            throw input_error(name, ": line ", number, ": starts with a ",
                              line[first] == '\v' ? "vertical tab" : "form feed",
                              ", expected a keyword (OpenMesh would skip the line)");
        auto where = [&] { return name + ": line " + std::to_string(number) + ": " + std::string(key); };
        const int kind = key == "v" ? 0 : key == "vt" ? 1 : key == "vn" ? 2 : -1;
        if (kind >= 0) {
            // Numbers up to a '#' comment; the first three are read (a vertex colour after
            // x y z is ignored).
            std::string_view value[3];
            size_t values = 0;
            for (std::string_view token = mesh_text::next_token(line, at); !token.empty() && token[0] != '#';
                 token = mesh_text::next_token(line, at)) {
                if (values < 3)
                    value[values] = token;
                ++values;
            }
            const size_t needed = kind == 1 ? 2 : 3;
            if (values < needed)
                throw input_error(where(), ": ", values, " numbers, expected ", needed, kind == 1 ? " or more" : "");
            double x[3] = {0, 0, 0};
            for (size_t k = 0; k < std::min<size_t>(values, 3); ++k)
                x[k] = checked_coordinate(value[k], where);
            if (kind == 0)
                raw.positions.emplace_back(static_cast<float>(x[0]), static_cast<float>(x[1]),
                                           static_cast<float>(x[2]));
            else if (kind == 1)
                texcoords.emplace_back(static_cast<float>(x[0]), static_cast<float>(x[1]));
            else
                normals.emplace_back(static_cast<float>(x[0]), static_cast<float>(x[1]), static_cast<float>(x[2]));
            ++count[kind];
        } else if (key == "mtllib" || key == "usemtl") {
            // The rest of the line, up to a '#' comment, is the name (it may hold spaces);
            // mtllib may name several files, separated by spaces.
            std::string_view rest = line.substr(std::min(at, line.size()));
            rest = rest.substr(0, rest.find('#'));
            while (!rest.empty() && mesh_text::is_space(rest.front()))
                rest.remove_prefix(1);
            while (!rest.empty() && mesh_text::is_space(rest.back()))
                rest.remove_suffix(1);
            if (rest.empty())
                throw input_error(where(), ": no name, expected ",
                                  key == "usemtl" ? "a material name" : "an MTL file name");
            if (key == "mtllib") {
                size_t k = 0;
                for (std::string_view f = mesh_text::next_token(rest, k); !f.empty(); f = mesh_text::next_token(rest, k))
                    raw.material_libraries.emplace_back(f);
                continue;
            }
            if (raw.material_names.empty()) {
                raw.material_names.emplace_back(); // the faces before the first usemtl
                raw.polygon_material.assign(raw.polygon_count(), 0);
            }
            const auto [it, inserted] =
                material_index.try_emplace(std::string(rest), static_cast<uint32_t>(raw.material_names.size()));
            if (inserted)
                raw.material_names.emplace_back(rest);
            current_material = it->second;
        } else if (key == "f") {
            // Every token, '#' included: a comment cannot end a face line (readers differ on
            // it), so a '#' there is refused as an index.
            t.clear();
            for (std::string_view token = mesh_text::next_token(line, at); !token.empty();
                 token = mesh_text::next_token(line, at))
                t.push_back(token);
            if (t.size() < 3)
                throw input_error(where(), ": ", t.size(), " vertices, expected 3 or more");
            for (std::string_view corner : t) {
                // v, v/vt, v//vn or v/vt/vn
                std::string_view ref = corner;
                long long index[3] = {0, 0, 0};
                for (int part = 0; part < 3 && !ref.empty(); ++part) {
                    const size_t slash = ref.find('/');
                    const std::string_view field = ref.substr(0, slash);
                    ref = slash == std::string_view::npos ? std::string_view() : ref.substr(slash + 1);
                    if (field.empty() && part > 0)
                        continue;
                    long long& i = index[part];
                    if (!mesh_text::parse_integer(field, i) || i == 0)
                        throw input_error(
                            where(), ": ", quoted(corner), ": ", kind_name[part], " index ", quoted(field),
                            ", expected a whole number other than 0",
                            field.find('#') != std::string_view::npos ? " (a face line cannot hold a comment)" : "");
                    if (i < 0 && count[part] + i < 0)
                        throw input_error(where(), ": ", kind_name[part], " index ", i,
                                          " is out of range, expected -1 to -", count[part], " (", count[part], " ",
                                          kind_plural[part], " before this line)");
                    if (i > count[part])
                        forward.push_back({number, part, i});
                    if (i < 0)
                        i = count[part] + i + 1;
                }
                // Forward references beyond the file's totals are refused below, before
                // these (then truncated) values are used.
                raw.corners.push_back(static_cast<uint32_t>(index[0] - 1));
                corner_vt.push_back(static_cast<uint32_t>(index[1]));
                corner_vn.push_back(static_cast<uint32_t>(index[2]));
            }
            raw.end_polygon();
            if (!raw.material_names.empty())
                raw.polygon_material.push_back(current_material);
        }
    }
    for (const Forward& f : forward)
        if (f.index > count[f.kind])
            throw input_error(name, ": line ", f.line, ": f: ", kind_name[f.kind], " index ", f.index,
                              " is out of range, expected 1 to ", count[f.kind], " (the file has ", count[f.kind], " ",
                              kind_plural[f.kind], ")");

    // Texture coordinates per corner; normals per vertex, the last corner's that names one.
    raw.has_uvs = count[1] > 0;
    if (raw.has_uvs) {
        raw.corner_uvs.resize(raw.corners.size(), glm::vec2(0));
        for (size_t c = 0; c < raw.corners.size(); ++c)
            if (corner_vt[c] != 0)
                raw.corner_uvs[c] = texcoords[corner_vt[c] - 1];
    }
    raw.has_normals = count[2] > 0;
    if (raw.has_normals) {
        raw.normals.assign(raw.positions.size(), glm::vec3(0));
        for (size_t c = 0; c < raw.corners.size(); ++c)
            if (corner_vn[c] != 0)
                raw.normals[raw.corners[c]] = normals[corner_vn[c] - 1];
    }
    return raw;
}

std::vector<ObjStatement> unknown_obj_statements(std::string_view text)
{
    // The OBJ format's other statements (Wavefront's specification, appendix B1): grouping,
    // display and render attributes, free-form geometry, points and lines.
    static const std::unordered_set<std::string_view> other = {
        "vp",    "o",      "g",        "s",        "mg",    "l",       "p",       "cstype",   "deg",
        "bmat",  "step",   "curv",     "curv2",    "surf",  "parm",    "trim",    "hole",     "scrv",
        "sp",    "end",    "con",      "bevel",    "c_interp", "d_interp", "lod", "usemap",   "maplib",
        "shadow_obj", "trace_obj", "ctech", "stech", "res",  "bsp",     "bzp",     "cdc",      "cdp"};
    std::vector<ObjStatement> out;
    std::unordered_set<std::string_view> seen;
    mesh_text::Lines lines(text);
    std::string_view line;
    while (lines.next(line)) {
        size_t first = 0;
        while (first < line.size() && (line[first] == ' ' || line[first] == '\t' || line[first] == '\r'))
            ++first;
        if (first == line.size() || line[first] == '#' || line[first] == '\v' || line[first] == '\f')
            continue;
        // The lines of almost every file (v, vt, vn, f) without a token or a lookup.
        const char c0 = line[first], c1 = first + 1 < line.size() ? line[first + 1] : ' ';
        const char c2 = first + 2 < line.size() ? line[first + 2] : ' ';
        if ((c0 == 'v' || c0 == 'f') && (c1 == ' ' || c1 == '\t'))
            continue;
        if (c0 == 'v' && (c1 == 't' || c1 == 'n') && (c2 == ' ' || c2 == '\t'))
            continue;
        size_t at = first;
        const std::string_view key = mesh_text::next_token(line, at);
        if (key == "v" || key == "f" || key == "vt" || key == "vn" || key == "usemtl" || key == "mtllib" ||
            other.count(key) != 0)
            continue;
        if (seen.insert(key).second)
            out.push_back({std::string(key), lines.number()});
    }
    return out;
}

} // namespace clshade
