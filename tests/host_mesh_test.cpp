// Mesh loading through OpenMesh (OBJ, PLY, OFF, STL) and the checks clshade adds in front
// of it: every defect a file can have is refused with an InputError that names the file,
// the place (line or element) and the value, never silently dropped.
#include <cmath>
#include <cstring>
#include <fstream>

#include <gtest/gtest.h>

#include "host/common/errors.h"
#include "host/mesh/mesh.h"
#include "tests/test_support.h"

namespace clshade {
namespace {

using test::mesh_load_error;
using test::source_dir;
using test::temp_dir;

std::filesystem::path data(const std::string& name) { return source_dir() / "tests" / "data" / name; }

double triangle_area_sum(const Mesh& m)
{
    double sum = 0;
    for (size_t t = 0; t < m.triangle_count(); ++t) {
        glm::dvec3 a(m.positions[m.indices[3 * t]]), b(m.positions[m.indices[3 * t + 1]]),
            c(m.positions[m.indices[3 * t + 2]]);
        sum += 0.5 * glm::length(glm::cross(b - a, c - a));
    }
    return sum;
}

// The unit square in each text format: two triangles of total area 1, unit normals +Z
// (from the file for OBJ, area-weighted otherwise).
TEST(MeshLoader, LoadsTheUnitSquareFromObjPlyOff)
{
    for (const char* name : {"quad.obj", "quad.ply", "quad.off"}) {
        SCOPED_TRACE(name);
        Mesh m = load_mesh(data(name));
        ASSERT_EQ(m.triangle_count(), 2u); // the OBJ and PLY quads are triangulated
        EXPECT_NEAR(triangle_area_sum(m), 1.0, 1e-6);
        ASSERT_EQ(m.normals.size(), m.positions.size());
        for (const glm::vec3& n : m.normals) {
            EXPECT_NEAR(n.x, 0.0, 1e-6);
            EXPECT_NEAR(n.y, 0.0, 1e-6);
            EXPECT_NEAR(n.z, 1.0, 1e-6);
        }
        EXPECT_EQ(m.has_normals, std::string(name) == "quad.obj");
        EXPECT_EQ(m.has_uvs, std::string(name) == "quad.obj");
        for (size_t i = 0; i < m.positions.size(); ++i) {
            if (m.has_uvs) { // quad.obj: uv = (x, y)
                EXPECT_EQ(m.uvs[i].x, m.positions[i].x);
                EXPECT_EQ(m.uvs[i].y, m.positions[i].y);
            } else {
                EXPECT_EQ(m.uvs[i], glm::vec2(0)); // no UVs: UV = 0
            }
        }
    }
}

TEST(MeshLoader, LoadsAsciiAndBinaryStl)
{
    Mesh ascii = load_mesh(data("tri.stl"));
    ASSERT_EQ(ascii.triangle_count(), 1u);
    EXPECT_NEAR(triangle_area_sum(ascii), 1.0, 1e-6);

    // The same triangle as binary STL: 80-byte header, count, then normal, 3 vertices and
    // a 2-byte attribute per triangle.
    std::string bytes(80, ' ');
    uint32_t count = 1;
    bytes.append(reinterpret_cast<const char*>(&count), 4);
    const float facet[12] = {0, 0, 1, 0, 0, 0, 2, 0, 0, 0, 1, 0};
    bytes.append(reinterpret_cast<const char*>(facet), sizeof facet);
    bytes.append(2, '\0');
    auto file = test::write_file(temp_dir() / "tri.stl", bytes);
    Mesh binary = load_mesh(file);
    ASSERT_EQ(binary.triangle_count(), 1u);
    EXPECT_NEAR(triangle_area_sum(binary), 1.0, 1e-6);
}

TEST(MeshLoader, LoadsBinaryPly)
{
    // Little-endian PLY: float x y z, and a uchar-counted int list of indices.
    std::string bytes = "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\n"
                        "property float y\nproperty float z\nelement face 1\n"
                        "property list uchar int vertex_indices\nend_header\n";
    const float v[9] = {0, 0, 0, 2, 0, 0, 0, 1, 0};
    bytes.append(reinterpret_cast<const char*>(v), sizeof v);
    bytes.push_back(3);
    const int32_t good[3] = {0, 1, 2};
    const std::string header_and_vertices = bytes;
    bytes.append(reinterpret_cast<const char*>(good), sizeof good);
    auto dir = temp_dir();
    Mesh m = load_mesh(test::write_file(dir / "tri.ply", bytes));
    ASSERT_EQ(m.triangle_count(), 1u);
    EXPECT_NEAR(triangle_area_sum(m), 1.0, 1e-6);

    // The same file with index 5 of 3 vertices, and cut short.
    std::string bad = header_and_vertices;
    const int32_t out_of_range[3] = {0, 1, 5};
    bad.append(reinterpret_cast<const char*>(out_of_range), sizeof out_of_range);
    std::string message = mesh_load_error(test::write_file(dir / "bad.ply", bad));
    EXPECT_NE(message.find("bad.ply: face 0: vertex_indices: vertex index 5 is out of range"), std::string::npos)
        << message;
    message = mesh_load_error(test::write_file(dir / "short.ply", bytes.substr(0, bytes.size() - 2)));
    EXPECT_NE(message.find("short.ply: face 0: vertex_indices: the file ends early"), std::string::npos)
        << message;
}

// tent.obj: triangle A (area 1, normal +Z) and triangle B (area 2, normal -X), oriented
// consistently, share the edge from vertex 1 to vertex 2. Area weighting gives the shared
// vertices normalize(1*(0,0,1) + 2*(-1,0,0)) = (-2, 0, 1)/sqrt(5); the others keep their
// face's normal.
TEST(MeshLoader, NormalsAreAreaWeighted)
{
    Mesh m = load_mesh(data("tent.obj"));
    ASSERT_EQ(m.triangle_count(), 2u);
    EXPECT_FALSE(m.has_normals);
    const double s = 1 / std::sqrt(5.0);
    for (size_t i = 0; i < m.positions.size(); ++i) {
        const glm::vec3 p = m.positions[i], n = m.normals[i];
        SCOPED_TRACE(testing::Message() << "vertex at " << p.x << " " << p.y << " " << p.z);
        glm::dvec3 expected = p.x == 1 ? glm::dvec3(0, 0, 1)      // only in A
                              : p.z == -2 ? glm::dvec3(-1, 0, 0) // only in B
                                          : glm::dvec3(-2 * s, 0, s); // shared
        EXPECT_NEAR(n.x, expected.x, 1e-6);
        EXPECT_NEAR(n.y, expected.y, 1e-6);
        EXPECT_NEAR(n.z, expected.z, 1e-6);
    }
}

// seam.obj: vertices 1 and 3 carry different texture coordinates in the two faces, so
// each is split into two output vertices (6 in all) with the same position and normal.
TEST(MeshLoader, SplitsVerticesWithDifferentTextureCoordinates)
{
    Mesh m = load_mesh(data("seam.obj"));
    ASSERT_EQ(m.triangle_count(), 2u);
    EXPECT_TRUE(m.has_uvs);
    EXPECT_EQ(m.positions.size(), 6u);
    for (size_t t = 0; t < 2; ++t)
        for (int k = 0; k < 3; ++k) {
            const uint32_t i = m.indices[3 * t + k];
            const glm::vec3 p = m.positions[i];
            const glm::vec2 uv = m.uvs[i];
            // Face 1: uv = (x, y); face 2: the texture coordinates seam.obj gives it.
            if (t == 0) {
                EXPECT_EQ(uv.x, p.x);
                EXPECT_EQ(uv.y, p.y);
            } else {
                const glm::vec2 expected = p == glm::vec3(0, 0, 0)   ? glm::vec2(0.5f, 0)
                                           : p == glm::vec3(1, 1, 0) ? glm::vec2(0.5f, 1)
                                                                     : glm::vec2(0, 1);
                EXPECT_EQ(uv, expected);
            }
            EXPECT_NEAR(m.normals[i].z, 1.0, 1e-6);
        }
}

struct BadMesh {
    const char* file;
    std::vector<std::string> parts; // substrings the message must contain
};

// Every defect: the message names the file, where, and the value at fault.
TEST(MeshLoader, RefusesEachDefectNamingFileFieldAndValue)
{
    const BadMesh cases[] = {
        {"bad/no_faces.obj", {"no_faces.obj: ", "no faces"}},
        {"bad/nan_vertex.obj", {"nan_vertex.obj: line 2: v: \"nan\" is not finite"}},
        {"bad/huge_vertex.obj", {"huge_vertex.obj: line 3: v: \"1e999\" is not finite"}},
        {"bad/index_out_of_range.obj",
         {"index_out_of_range.obj: line 5: f: vertex index 99 is out of range, expected 1 to 3"}},
        {"bad/negative_index_out_of_range.obj",
         {"negative_index_out_of_range.obj: line 4: f: vertex index -4 is out of range"}},
        {"bad/normal_index_out_of_range.obj",
         {"normal_index_out_of_range.obj: line 5: f: normal index 2 is out of range, expected 1 to 1"}},
        {"bad/zero_index.obj", {"zero_index.obj: line 4: f: ", "vertex index \"0\""}},
        {"bad/comment_in_face_line.obj",
         {"comment_in_face_line.obj: line 4: f: \"#\": vertex index \"#\"", "cannot hold a comment"}},
        {"bad/vertical_tab_line.obj", {"vertical_tab_line.obj: line 3: starts with a vertical tab"}},
        {"bad/index_out_of_range.off",
         {"index_out_of_range.off: line 6: face 0: vertex index \"3\" is out of range, expected 0 to 2"}},
        {"bad/inf_vertex.off", {"inf_vertex.off: line 4: vertex 1: \"inf\" is not finite"}},
        {"bad/truncated.off", {"truncated.off: the file ends", "declares 4 vertices and 2 faces"}},
        {"bad/index_out_of_range.ply",
         {"index_out_of_range.ply: face 0: vertex_indices: vertex index 7 is out of range, expected 0 to 2"}},
        {"bad/nan_vertex.ply", {"nan_vertex.ply: vertex 1: z: \"nan\" is not finite"}},
        {"bad/huge_vertex.stl", {"huge_vertex.stl: line 6: vertex: \"-1e999\" is not finite"}},
        {"bad/not_a_mesh.ply", {"not_a_mesh.ply: header line 1", "expected \"ply\""}},
        {"bad/missing.obj", {"missing.obj: cannot open mesh file (no such file)"}},
        {"bad", {"bad: cannot open mesh file (not a regular file)"}},
        {"README.md", {"README.md: unknown mesh format \".md\""}},
    };
    for (const BadMesh& c : cases) {
        SCOPED_TRACE(c.file);
        const std::string message = mesh_load_error(data(c.file));
        for (const std::string& part : c.parts)
            EXPECT_NE(message.find(part), std::string::npos) << "message: " << message;
        EXPECT_EQ(message.find('\n'), std::string::npos) << "one line: " << message;
    }
}

// A vertex that parses in double but not in float (OpenMesh stores floats) is non-finite
// too; a face given before its vertices (OBJ allows it) is fine.
TEST(MeshLoader, ChecksFloatRangeAndAllowsForwardReferences)
{
    auto dir = temp_dir();
    std::string message = mesh_load_error(test::write_file(dir / "big.obj", "v 1e39 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"));
    EXPECT_NE(message.find("big.obj: line 1: v: \"1e39\" is not finite (as a float)"), std::string::npos)
        << message;
    // OpenMesh reads numbers with operator>>, which stops at a hexadecimal number's 'x'.
    message = mesh_load_error(test::write_file(dir / "hex.obj", "v 0x1p0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"));
    EXPECT_NE(message.find("hex.obj: line 1: v: \"0x1p0\" is not a decimal number"), std::string::npos)
        << message;
    Mesh m = load_mesh(test::write_file(dir / "forward.obj", "f 1 2 3\nv 0 0 0\nv 1 0 0\nv 0 1 0\n"));
    EXPECT_EQ(m.triangle_count(), 1u);
    m = load_mesh(test::write_file(dir / "relative.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf -3 -2 -1\n"));
    EXPECT_EQ(m.triangle_count(), 1u);
}

// validate_mesh guards meshes built in code with the same rules.
TEST(MeshValidation, RefusesNonFinitePositionsAndBadIndices)
{
    Mesh quad = test::make_quad(0, 0, 1, 1);
    EXPECT_NO_THROW(validate_mesh(quad, "quad"));
    Mesh bad = quad;
    bad.positions[2].y = std::nanf("");
    EXPECT_THROW(validate_mesh(bad, "quad"), InputError);
    bad = quad;
    bad.indices[4] = 17;
    try {
        validate_mesh(bad, "quad");
        ADD_FAILURE() << "no error";
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("quad: face 1: vertex index 17 is out of range, expected < 4"),
                  std::string::npos)
            << e.what();
    }
    bad = quad;
    bad.indices.clear();
    EXPECT_THROW(validate_mesh(bad, "quad"), InputError);
}

} // namespace
} // namespace clshade
