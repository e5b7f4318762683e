// The mesh file readers behind load_mesh (host/mesh.h): one parser per format, each
// reading the file's bytes once and refusing every defect with an InputError that names
// the file, the place (line or element), the field and the value. `text` is the whole
// file; `file` names it in messages. The RawMesh's indices are checked against its
// positions; build_mesh (host/mesh/mesh_raw.h) turns it into a Mesh.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "host/mesh/mesh_raw.h"

namespace clshade {

// OBJ (host/mesh/mesh_obj.cpp): v, vt, vn and f lines (v, v/vt, v//vn, v/vt/vn corners,
// negative indices relative, forward references allowed); mtllib and usemtl recorded
// (host/mesh/mesh.h, Mesh); other lines are ignored.
RawMesh read_obj(std::string_view text, const std::string& file);

// The statements of OBJ text that are neither read by read_obj nor others of the OBJ
// format (o, g, s, l, p, curves and surfaces, ...: read_obj ignores those without a word),
// each keyword once with the line of its first use. Lines read_obj refuses (starting with
// a vertical tab or form feed) are not listed.
struct ObjStatement {
    std::string keyword;
    size_t line = 0;
};
std::vector<ObjStatement> unknown_obj_statements(std::string_view text);

// PLY (host/mesh/mesh_ply.cpp), ASCII and binary of either byte order: vertex x y z [nx ny nz]
// [u v | s t], face vertex_indices [texcoord], and tristrips vertex_indices (-1 restarts
// a strip) read as triangles.
RawMesh read_ply(std::string_view text, const std::string& file);

// OFF (host/mesh/mesh_off.cpp): [ST][C][N]OFF, ASCII or BINARY.
RawMesh read_off(std::string_view text, const std::string& file);

// STL (host/mesh/mesh_stl.cpp): binary when the file's size is the one its triangle count
// implies, ASCII otherwise. Vertices with equal coordinates are welded.
RawMesh read_stl(std::string_view text, const std::string& file);

} // namespace clshade
