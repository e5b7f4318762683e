// Triangle meshes as flat arrays, loaded from OBJ, PLY, OFF and STL (host/mesh/mesh_readers.h).
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <glm/glm.hpp>

namespace clshade {

// An indexed triangle mesh. positions, normals and uvs have one entry per vertex;
// indices three per triangle. Normals are unit length (area-weighted vertex normals
// when the file has none); uvs are zero when the file has none (has_uvs tells).
struct Mesh {
    std::vector<glm::vec3> positions;
    std::vector<glm::vec3> normals;
    std::vector<glm::vec2> uvs;
    std::vector<uint32_t> indices;
    // Per vertex: unit tangent (xyz) and handedness (w = +-1); empty unless computed
    // (host/mesh/tangents.h, for materials with surface mapping).
    std::vector<glm::vec4> tangents;
    bool has_normals = false; // the normals came from the file
    bool has_uvs = false;     // the uvs came from the file
    // OBJ materials: the mtllib files as the OBJ names them (relative to the OBJ's
    // folder), the usemtl names in the order of first use, and per triangle the index of
    // its name in material_names. triangle_material is empty when the file has no usemtl;
    // otherwise material_names[0] is "" and stands for the faces before the first usemtl.
    std::vector<std::string> material_libraries;
    std::vector<std::string> material_names;
    std::vector<uint32_t> triangle_material;

    size_t triangle_count() const { return indices.size() / 3; }
};

// Loads a mesh file; polygons are triangulated, vertices with different texture
// coordinates on different faces are split. Throws InputError naming the file for a
// missing or unreadable file, an unknown format, no faces, non-finite coordinates or
// face indices out of range; also, before reading it, when its header claims more than
// the file holds or the estimated memory exceeds max_bytes (host/mesh/mesh_header.h).
Mesh load_mesh(const std::filesystem::path& file, size_t max_bytes = SIZE_MAX);

// Fills mesh.normals with area-weighted vertex normals (the sum of the unnormalised face
// normals of the faces around each vertex, normalised; zero for a vertex whose faces all
// have zero area).
void compute_vertex_normals(Mesh& mesh);

// Checks the invariants load_mesh guarantees (finite values, indices in range, at least
// one triangle) and throws InputError naming `what` otherwise. For meshes built in code.
void validate_mesh(const Mesh& mesh, const std::string& what);

} // namespace clshade
