// What a mesh file says about its size before any of it is parsed.
//
// A reader that reserves memory for the element counts a PLY or OFF header (or a binary
// STL's triangle count) claims would let a 100-byte file that claims 1e9 faces allocate
// gigabytes. load_mesh calls check_mesh_size first: a header that claims more elements
// than the rest of the file can hold is refused as malformed, and a mesh whose estimated
// memory exceeds the limit is refused before anything is allocated (or read: the readers
// of host/mesh/mesh_readers.h take the whole file). The header is read here as OpenMesh's
// readers (which clshade used before its own) read it, and refused where they would loop.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>

namespace clshade {

struct MeshFileClaim {
    uint64_t file_bytes = 0;
    bool counted = false;   // the header states element counts (PLY, OFF, binary STL)
    uint64_t vertices = 0;  // as claimed, when counted
    uint64_t faces = 0;     // as claimed, when counted
    uint64_t estimated_bytes = 0; // peak memory of loading it (upper estimate)
};

// Peak bytes load_mesh and the renderer's geometry take per claimed vertex and face
// (OpenMesh's half-edge mesh, clshade's flat mesh and its placed copy), and per file byte
// of a format without counts (OBJ, ASCII STL: at least 8 bytes a face).
inline constexpr uint64_t kMeshBytesPerVertex = 160;
inline constexpr uint64_t kMeshBytesPerFace = 320;
inline constexpr uint64_t kMeshBytesPerFileByte = 40;

// Reads the header of a mesh file (extension .obj, .ply, .off or .stl, any case) and
// returns what it claims. Throws InputError naming the file when the header is
// malformed or claims more elements than the file's remaining bytes can hold. A file
// whose header it cannot recognise is returned uncounted (OpenMesh then rejects it).
MeshFileClaim inspect_mesh_header(const std::filesystem::path& file);

// inspect_mesh_header, then throws InputError when the estimate exceeds max_bytes.
void check_mesh_size(const std::filesystem::path& file, size_t max_bytes);

} // namespace clshade
