// clshade-glref's own reader of OBJ material libraries (MTL) and of an OBJ's mtllib / usemtl
// statements, written independently of clshade's (host/scene/mtl.cpp), for the statements
// clshade's README documents under "OBJ and MTL materials" that the oracle implements.
#pragma once

#include <glm/glm.hpp>

#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace glref {

// Bad input in an OBJ or MTL file: the message names the file, the line and the statement.
struct InputError : std::runtime_error {
    using std::runtime_error::runtime_error;
};

// One newmtl block; a field the file does not give is empty. Map paths are resolved against
// the MTL file's folder.
struct MtlMaterial {
    std::string name;
    std::optional<glm::dvec3> Ka, Kd, Ks, Ke;
    std::optional<double> Ns;
    std::optional<double> opacity;     // d, or 1 - Tr
    std::optional<bool> clamp;         // -clamp on|off of map_Kd / map_d
    std::filesystem::path mapKd, mapD; // map_Kd, map_d
    std::filesystem::path norm;        // norm
    std::filesystem::path bump;        // map_bump or bump
    double bumpMultiplier = 1;         // their -bm
};

struct MtlLibrary {
    std::filesystem::path file; // absolute, lexically normal
    std::vector<MtlMaterial> materials;
    const MtlMaterial* find(const std::string& name) const;
};

// Reads an MTL file: newmtl, Ka, Kd, Ks, Ke (r [g b], one number is grey), Ns, d, Tr, map_Kd,
// map_d, norm, map_bump and bump (options -bm m and -clamp on|off; the file name is the rest of
// the line); illum, Ni, Tf, sharpness and the maps of channels glref does not draw are ignored;
// anything else is an error.
MtlLibrary readMtl(const std::filesystem::path& file);

// An OBJ's material statements: its mtllib files (resolved against the OBJ's folder, in order)
// and, per face ("f" line, in file order), the usemtl name in force ("" before the first).
struct ObjMaterials {
    std::vector<std::filesystem::path> libraries;
    std::vector<std::string> faceMaterial;
};
ObjMaterials scanObjMaterials(const std::filesystem::path& obj);

} // namespace glref
