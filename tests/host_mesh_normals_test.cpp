// Normals given by the file are normalised by the readers (host/mesh/mesh.h: "Normals are
// unit length"): the rasterizer interpolates them across the triangle, so a normal of
// length 2 beside one of length 1 would pull the interpolated direction towards itself.
// Expected values by hand: (0, 0, 2) -> (0, 0, 1), (3, 4, 0) -> (0.6, 0.8, 0),
// (0, -0.5, 0) -> (0, -1, 0).
#include <string>

#include <gtest/gtest.h>

#include "host/mesh/mesh.h"
#include "tests/test_support.h"

namespace clshade {
namespace {

void expect_unit_normals(const Mesh& m)
{
    ASSERT_EQ(m.normals.size(), 3u);
    const glm::vec3 expected[3] = {{0, 0, 1}, {0.6f, 0.8f, 0}, {0, -1, 0}};
    // The vertices keep the file's order (one triangle, no welding or splitting).
    for (int i = 0; i < 3; ++i)
        for (int c = 0; c < 3; ++c)
            EXPECT_NEAR(m.normals[i][c], expected[i][c], 1e-6) << "vertex " << i << " component " << c;
}

TEST(MeshNormals, ObjNormalsOfAnyLengthAreNormalised)
{
    const auto dir = test::temp_dir();
    const Mesh m = load_mesh(test::write_file(dir / "long_normals.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n"
                                                                        "vn 0 0 2\nvn 3 4 0\nvn 0 -0.5 0\n"
                                                                        "f 1//1 2//2 3//3\n"));
    ASSERT_EQ(m.triangle_count(), 1u);
    expect_unit_normals(m);
}

TEST(MeshNormals, OffNormalsOfAnyLengthAreNormalised)
{
    const auto dir = test::temp_dir();
    const Mesh m = load_mesh(test::write_file(dir / "long_normals.off", "NOFF\n3 1 0\n0 0 0 0 0 2\n1 0 0 3 4 0\n"
                                                                        "0 1 0 0 -0.5 0\n3 0 1 2\n"));
    ASSERT_EQ(m.triangle_count(), 1u);
    expect_unit_normals(m);
}

} // namespace
} // namespace clshade
