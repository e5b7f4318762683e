// Wavefront MTL material libraries and the per-face materials of an OBJ that names them
// (mtllib, usemtl). docs/mtl.md has the table of MTL statements and
// what each becomes in a Material (host/scene/scene.h).
#pragma once

#include <cstddef>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "host/scene/scene.h"
#include "host/scene/warnings.h"

namespace clshade {

// The materials of one MTL file, in the order of their newmtl statements. Each has
// name = mtl_name = its newmtl name and from_mtl = the file.
struct MtlLibrary {
    std::filesystem::path file; // absolute (weakly canonical)
    std::vector<Material> materials;
    Warnings warnings; // unknown statements, missing maps (left out)

    const Material* find(const std::string& name) const;
    std::string names() const; // "\"a\", \"b\"" for messages
};

// Parses MTL text; `file` names it in messages and its folder resolves the maps' paths
// (backslashes are separators, host/scene/asset_path.h). An unknown statement (once a
// statement) and a map whose file does not exist (once a file; the map is left out) are
// warnings. Throws InputError naming the file, the line, the statement, the value and
// what was expected, for a malformed statement or a texture option clshade cannot apply
// (-o, -s other than the identity).
MtlLibrary parse_mtl(std::string_view text, const std::filesystem::path& file);

// Reads and parses an MTL file. A missing or unreadable file throws InputError naming
// `who` (for example "scene.json: materials[0].from_mtl") and the file.
MtlLibrary load_mtl(const std::filesystem::path& file, const std::string& who);

// The mtllib and usemtl statements of OBJ text, with their line numbers: every file of
// every mtllib, and each usemtl name once (its first line).
struct ObjMaterialRefs {
    struct Ref {
        std::string name;
        size_t line = 0;
    };
    std::vector<Ref> libraries, names;
};
ObjMaterialRefs scan_obj_materials(std::string_view text);

// What the scene takes from object `index`'s OBJ before its mesh loads. Does nothing for
// a mesh that is not a readable .obj file (its loading reports that), except that
// Required ("material": "mtl") makes that an error. Statements the OBJ reader does not
// know are warnings (host/mesh/mesh_readers.h, unknown_obj_statements). With Optional or
// Required, fills the object's face_materials from its mtllib and usemtl: each usemtl
// name becomes the scene material that overrides it (a materials[] entry with from_mtl
// naming the same file and the same name), or else a material appended to
// scene.materials, named "FILE.mtl:NAME" (one per file and name, shared by the objects).
// A missing mtllib file is a warning (its names then take the object's material); so are
// the MTL files' own warnings. A usemtl name that no library defines, while every
// library is there, throws InputError naming the OBJ's line; with Required, so does an
// OBJ without mtllib or usemtl.
enum class ObjMaterials { None, Optional, Required };
void read_obj_statements(Scene& scene, size_t index, const std::string& field, ObjMaterials materials);
} // namespace clshade
