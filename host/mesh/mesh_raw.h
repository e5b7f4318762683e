// A mesh as a reader finds it in a file, in the file's numbering, and the one step that
// turns it into clshade's Mesh (host/mesh.h): polygons triangulated as a fan, vertices
// split where their corners carry different texture coordinates, normals from the file
// normalised or area-weighted.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "host/mesh/mesh.h"

namespace clshade {

struct RawMesh {
    std::vector<glm::vec3> positions;
    std::vector<glm::vec3> normals; // one per position when has_normals (zero: none given)
    std::vector<glm::vec2> uvs;     // one per position when the file gives vertex UVs
    // Polygons, one after another: the position index of each corner, and where each
    // polygon ends in `corners`. polygon_ends stays empty while every polygon is a
    // triangle (the common case, which needs no list); `triangles` counts them then.
    std::vector<uint32_t> corners;
    std::vector<uint32_t> polygon_ends;
    size_t triangles = 0;
    // One per corner when the file gives texture coordinates per corner (OBJ vt, PLY
    // face texcoord); they win over `uvs`. A corner without one has (0, 0).
    std::vector<glm::vec2> corner_uvs;
    bool has_normals = false;
    bool has_uvs = false;
    // What becomes of a polygon that names a vertex twice: OBJ drops the repeats (and
    // keeps the polygon when three vertices remain); the other formats drop the polygon.
    bool drop_repeating_polygons = true;
    // OBJ mtllib and usemtl (see Mesh): polygon_material, one per polygon, indexes
    // material_names; empty while the file has no usemtl.
    std::vector<std::string> material_libraries;
    std::vector<std::string> material_names;
    std::vector<uint32_t> polygon_material;

    // Ends the polygon whose corners were pushed since the last one ended.
    void end_polygon()
    {
        const size_t end = corners.size();
        if (polygon_ends.empty() && end == 3 * (triangles + 1)) {
            ++triangles;
            return;
        }
        if (polygon_ends.empty())
            for (size_t t = 1; t <= triangles; ++t)
                polygon_ends.push_back(static_cast<uint32_t>(3 * t));
        polygon_ends.push_back(static_cast<uint32_t>(end));
    }
    size_t polygon_count() const { return polygon_ends.empty() ? triangles : polygon_ends.size(); }
    uint32_t polygon_end(size_t p) const
    {
        return polygon_ends.empty() ? static_cast<uint32_t>(3 * (p + 1)) : polygon_ends[p];
    }
};

// Builds the Mesh from `raw` (indices already checked against raw.positions). A polygon
// that repeats a vertex is dropped, or loses the repeating corners and is dropped when
// fewer than three remain (raw.drop_repeating_polygons); positions no polygon uses are dropped; output vertices are numbered
// in the order the polygons first use them. Throws InputError naming `file` when no
// polygon remains.
Mesh build_mesh(RawMesh& raw, const std::string& file);

} // namespace clshade
