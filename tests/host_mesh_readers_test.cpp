// The mesh readers' behaviour beyond tests/host_mesh_test.cpp: PLY triangle strips, STL
// welding, per-corner texture coordinates, repeated vertices, binary OFF checks, and
// numbers read exactly as strtod reads them. Expected values are derived by hand in the
// comments (or, for numbers, come from strtod).
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "host/common/errors.h"
#include "host/mesh/mesh.h"
#include "tests/test_support.h"

namespace clshade {
namespace {

using test::mesh_load_error;
template <typename T>
void append_bytes(std::string& bytes, T value)
{
    bytes.append(reinterpret_cast<const char*>(&value), sizeof value);
}

// The triangles of a mesh as position triples, corners in the mesh's order.
std::vector<std::vector<glm::vec3>> triangles_of(const Mesh& m)
{
    std::vector<std::vector<glm::vec3>> out;
    for (size_t t = 0; t < m.triangle_count(); ++t)
        out.push_back(
            {m.positions[m.indices[3 * t]], m.positions[m.indices[3 * t + 1]], m.positions[m.indices[3 * t + 2]]});
    return out;
}

// Six vertices of a 1 x 2 strip of quads: v0 (0,0) v1 (1,0) v2 (0,1) v3 (1,1) v4 (0,2)
// v5 (1,2), z = 0. The strip list "0 1 2 3 -1 2 3 4 5 -1 4 4 5" holds three strips:
//   [0 1 2 3]: k = 0 (even) (0,1,2); k = 1 (odd) (v2, v1, v3) = (2,1,3)
//   [2 3 4 5]: (2,3,4); (v4, v3, v5) = (4,3,5)
//   [4 4 5]:   (4,4,5) repeats a vertex and is skipped
// Each triangle is counter-clockwise seen from +Z (e.g. (2,1,3): (1,-1) x (1,0) = +1).
const float kStripVertices[6][3] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}, {0, 2, 0}, {1, 2, 0}};
const int kStrip[13] = {0, 1, 2, 3, -1, 2, 3, 4, 5, -1, 4, 4, 5};
const int kExpected[4][3] = {{0, 1, 2}, {2, 1, 3}, {2, 3, 4}, {4, 3, 5}};

void expect_strip_triangles(const Mesh& m)
{
    const auto tris = triangles_of(m);
    ASSERT_EQ(tris.size(), 4u);
    for (size_t t = 0; t < 4; ++t)
        for (int k = 0; k < 3; ++k) {
            const float* p = kStripVertices[kExpected[t][k]];
            EXPECT_EQ(tris[t][k], glm::vec3(p[0], p[1], p[2])) << "triangle " << t << " corner " << k;
        }
    for (const glm::vec3& n : m.normals) {
        EXPECT_NEAR(n.x, 0.0, 1e-6);
        EXPECT_NEAR(n.y, 0.0, 1e-6);
        EXPECT_NEAR(n.z, 1.0, 1e-6);
    }
}

std::string strip_header(const char* format)
{
    return std::string("ply\nformat ") + format +
           " 1.0\ncomment a Cyberware-style scan stored as triangle strips\nelement vertex 6\n"
           "property float x\nproperty float y\nproperty float z\nelement tristrips 1\n"
           "property list int int vertex_indices\nend_header\n";
}

TEST(MeshReaders, ReadsAsciiPlyTriangleStripsAsTriangles)
{
    std::string text = strip_header("ascii");
    for (const auto& v : kStripVertices)
        text += std::to_string(v[0]) + " " + std::to_string(v[1]) + " " + std::to_string(v[2]) + "\n";
    text += "13";
    for (int i : kStrip)
        text += " " + std::to_string(i);
    text += "\n";
    expect_strip_triangles(load_mesh(test::write_file(test::temp_dir() / "strips.ply", text)));
}

TEST(MeshReaders, ReadsBinaryPlyTriangleStripsAsTriangles)
{
    for (const char* format : {"binary_little_endian", "binary_big_endian"}) {
        SCOPED_TRACE(format);
        const bool swap = std::string(format) == "binary_big_endian"; // this test assumes a little-endian host
        auto put = [&](std::string& bytes, auto value) {
            std::string b(reinterpret_cast<const char*>(&value), sizeof value);
            if (swap)
                b = std::string(b.rbegin(), b.rend());
            bytes += b;
        };
        std::string bytes = strip_header(format);
        for (const auto& v : kStripVertices)
            for (float c : v)
                put(bytes, c);
        put(bytes, int32_t(13));
        for (int i : kStrip)
            put(bytes, int32_t(i));
        expect_strip_triangles(load_mesh(test::write_file(test::temp_dir() / "strips_bin.ply", bytes)));
    }
}

TEST(MeshReaders, RefusesAStripIndexOutOfRange)
{
    std::string text = strip_header("ascii") + "0 0 0\n1 0 0\n0 1 0\n1 1 0\n0 2 0\n1 2 0\n5 0 1 2 -1 9\n";
    const std::string message = mesh_load_error(test::write_file(test::temp_dir() / "bad_strip.ply", text));
    EXPECT_NE(message.find("bad_strip.ply: tristrips 0: vertex_indices: vertex index 9 is out of range, "
                           "expected -1 (a restart) or 0 to 5"),
              std::string::npos)
        << message;
}

// Two facets sharing the edge (1,0,0)-(0,1,0): welded, 4 vertices; STL's facet normals are
// not vertex normals, so the normals are area-weighted: both facets face +Z.
TEST(MeshReaders, WeldsStlVerticesWithEqualCoordinates)
{
    const std::string text = "solid two\n"
                             " facet normal 0 0 1\n  outer loop\n   vertex 0 0 0\n   vertex 1 0 0\n"
                             "   vertex 0 1 0\n  endloop\n endfacet\n"
                             " facet normal 0 0 1\n  outer loop\n   vertex 1 0 0\n   vertex 1 1 0\n"
                             "   vertex -0 1 0\n  endloop\n endfacet\nendsolid two\n";
    const Mesh m = load_mesh(test::write_file(test::temp_dir() / "two.stl", text));
    ASSERT_EQ(m.triangle_count(), 2u);
    EXPECT_EQ(m.positions.size(), 4u); // -0 and 0 are one coordinate
    EXPECT_FALSE(m.has_normals);
    EXPECT_FALSE(m.has_uvs);
    for (size_t i = 0; i < m.positions.size(); ++i) {
        EXPECT_NEAR(m.normals[i].z, 1.0, 1e-6);
        EXPECT_EQ(m.uvs[i], glm::vec2(0));
    }
}

// The three lines after "outer loop" are a facet's vertices; anything else there is
// refused, naming the line (a reader that takes those lines as vertices misreads it).
TEST(MeshReaders, RefusesAStlLoopWithoutThreeVertexLines)
{
    const std::string text = "solid bad\n facet normal 0 0 1\n  outer loop\n   vertex 0 0 0\n   vertx 1 0 0\n"
                             "   vertex 0 1 0\n  endloop\n endfacet\nendsolid bad\n";
    const std::string message = mesh_load_error(test::write_file(test::temp_dir() / "loop.stl", text));
    EXPECT_NE(message.find("loop.stl: line 5: \"vertx\" as vertex 1 of a facet's loop, expected \"vertex x y z\""),
              std::string::npos)
        << message;
}

// A face without texture coordinates in a file that has some gets UV (0, 0) at its
// corners; vertices 2 and 3 are then split (their UVs in the first face, (0, 0) in the
// second).
TEST(MeshReaders, ObjCornersWithoutTextureCoordinatesGetZero)
{
    const std::string text = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nvt 0.5 0.5\nvt 1 0\nvt 0 1\n"
                             "f 1/1 2/2 3/3\nf 2 4 3\n";
    const Mesh m = load_mesh(test::write_file(test::temp_dir() / "partial_uv.obj", text));
    ASSERT_EQ(m.triangle_count(), 2u);
    EXPECT_TRUE(m.has_uvs);
    EXPECT_EQ(m.positions.size(), 6u); // 1, 2, 3 with their UVs; 2, 4, 3 with (0, 0)
    for (int k = 0; k < 3; ++k)
        EXPECT_EQ(m.uvs[m.indices[3 + k]], glm::vec2(0));
    EXPECT_EQ(m.uvs[m.indices[0]], glm::vec2(0.5f, 0.5f));
}

// A PLY face "texcoord" list of 2 x corners gives each corner its UV.
TEST(MeshReaders, ReadsPlyPerCornerTextureCoordinates)
{
    const std::string text = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                             "property float z\nelement face 1\nproperty list uchar int vertex_indices\n"
                             "property list uchar float texcoord\nend_header\n0 0 0\n2 0 0\n0 1 0\n"
                             "3 0 1 2 6 0.25 0 1 0 0 0.75\n";
    const Mesh m = load_mesh(test::write_file(test::temp_dir() / "texcoord.ply", text));
    ASSERT_EQ(m.triangle_count(), 1u);
    EXPECT_TRUE(m.has_uvs);
    EXPECT_EQ(m.uvs[m.indices[0]], glm::vec2(0.25f, 0));
    EXPECT_EQ(m.uvs[m.indices[1]], glm::vec2(1, 0));
    EXPECT_EQ(m.uvs[m.indices[2]], glm::vec2(0, 0.75f));
}

// OBJ drops a repeated vertex from a face ("1 2 2 3" is the triangle 1 2 3); PLY and OFF
// drop a face that repeats a vertex.
TEST(MeshReaders, RepeatedVerticesInAFace)
{
    const auto dir = test::temp_dir();
    Mesh m = load_mesh(test::write_file(dir / "repeat.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 2 3\n"));
    EXPECT_EQ(m.triangle_count(), 1u);
    m = load_mesh(test::write_file(dir / "repeat.off", "OFF\n4 2 0\n0 0 0\n1 0 0\n0 1 0\n1 1 0\n3 0 1 2\n"
                                                       "4 1 3 2 2\n"));
    EXPECT_EQ(m.triangle_count(), 1u);
    EXPECT_EQ(m.positions.size(), 3u); // vertex 3 only in the dropped face
    const std::string message = mesh_load_error(
        test::write_file(dir / "repeat.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n"
                                             "property float y\nproperty float z\nelement face 1\n"
                                             "property list uchar int vertex_indices\nend_header\n"
                                             "0 0 0\n1 0 0\n0 1 0\n3 0 1 1\n"));
    EXPECT_NE(message.find("repeat.ply: the mesh has no faces"), std::string::npos) << message;
}

// Binary OFF: a non-finite coordinate and an index past the vertices are refused.
TEST(MeshReaders, RefusesBinaryOffDefects)
{
    auto off = [](float x, uint32_t index) {
        std::string bytes = "OFF BINARY\n";
        for (uint32_t v : {3u, 1u, 0u})
            append_bytes(bytes, v);
        for (float c : {x, 0.f, 0.f, 1.f, 0.f, 0.f, 0.f, 1.f, 0.f})
            append_bytes(bytes, c);
        for (uint32_t v : {3u, 0u, 1u, index})
            append_bytes(bytes, v);
        return bytes;
    };
    const auto dir = test::temp_dir();
    EXPECT_EQ(load_mesh(test::write_file(dir / "ok.off", off(0, 2))).triangle_count(), 1u);
    std::string message = mesh_load_error(test::write_file(dir / "nan.off", off(std::nanf(""), 2)));
    EXPECT_NE(message.find("nan.off: vertex 0: coordinate nan is not finite"), std::string::npos) << message;
    message = mesh_load_error(test::write_file(dir / "index.off", off(0, 3)));
    EXPECT_NE(message.find("index.off: binary OFF: face 0: vertex index 3 is out of range, expected 0 to 2"),
              std::string::npos)
        << message;
}

// Coordinates are the floats of strtod's doubles, for the short decimals most files have
// and for the long ones read the slow way.
TEST(MeshReaders, ReadsNumbersAsStrtodDoes)
{
    const char* numbers[] = {"0.1",
                             "-0.037830",
                             "1e-3",
                             "+.5",
                             "5.",
                             "123456789.123456789",
                             "1.5E+7",
                             "0.000000000000000000000000000001",
                             "-0",
                             "3.4028234e38",
                             "1e-400",
                             "98765432109876543210",
                             "0.30000000000000004"};
    std::string text;
    for (const char* x : numbers)
        text += std::string("v ") + x + " 0 0\n";
    const size_t n = sizeof numbers / sizeof numbers[0];
    text += "f";
    for (size_t i = 1; i <= n; ++i)
        text += " " + std::to_string(i);
    text += "\n";
    const Mesh m = load_mesh(test::write_file(test::temp_dir() / "numbers.obj", text));
    ASSERT_EQ(m.positions.size(), n); // first used in file order by the one face
    for (size_t i = 0; i < n; ++i) {
        const float expected = static_cast<float>(std::strtod(numbers[i], nullptr));
        EXPECT_EQ(std::memcmp(&m.positions[i].x, &expected, 4), 0) << numbers[i] << ": " << m.positions[i].x;
    }
}

} // namespace
} // namespace clshade
