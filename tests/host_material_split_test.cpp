// Vertices split where per-face materials meet (host/mesh/material_split.h), on two quads
// of different materials sharing an edge; the expected indices are counted by hand.
#include <gtest/gtest.h>

#include "host/mesh/material_split.h"
#include "tests/test_support.h"

namespace clshade {
namespace {

TEST(MaterialSplit, SharedVerticesGetOneCopyPerMaterialGroupedByName)
{
    const std::filesystem::path dir = test::temp_dir();
    // Vertices 2 and 3 (1-based) are on both quads' shared edge x = 0.
    test::write_file(dir / "m.obj", "v -1 -1 0\nv 0 -1 0\nv 0 1 0\nv -1 1 0\nv 1 -1 0\nv 1 1 0\nvt 0.5 0.25\n"
                                    "usemtl red\nf 1 2 3 4\nusemtl green\nf 2/1 5/1 6/1 3/1\n");
    const Mesh m = load_mesh(dir / "m.obj");
    ASSERT_EQ(m.material_names, (std::vector<std::string>{"", "red", "green"}));
    std::vector<uint32_t> group_first;
    const Mesh s = split_vertices_by_material(m, group_first);
    // No face before the first usemtl; red's four vertices, then green's four.
    EXPECT_EQ(group_first, (std::vector<uint32_t>{0, 0, 4, 8}));
    ASSERT_EQ(s.positions.size(), 8u);
    // The triangles keep their order and material; green's corners 2, 5, 6, 3 are its 4 to 7.
    EXPECT_EQ(s.triangle_material, m.triangle_material);
    EXPECT_EQ(s.indices, (std::vector<uint32_t>{0, 1, 2, 0, 2, 3, 4, 5, 6, 4, 6, 7}));
    // The copies keep their vertex's attributes: the shared (0, -1) and (0, 1) in both groups.
    EXPECT_EQ(s.positions[1], glm::vec3(0, -1, 0));
    EXPECT_EQ(s.positions[4], glm::vec3(0, -1, 0));
    EXPECT_EQ(s.positions[7], glm::vec3(0, 1, 0));
    EXPECT_EQ(s.normals[4], m.normals[1]);
    // A mesh without usemtl is one group, unchanged.
    test::write_file(dir / "plain.obj", "v 0 0 0\nv 1 0 0\nv 1 1 0\nf 1 2 3\n");
    const Mesh plain = split_vertices_by_material(load_mesh(dir / "plain.obj"), group_first);
    EXPECT_EQ(group_first, (std::vector<uint32_t>{0, 3}));
    EXPECT_EQ(plain.indices, (std::vector<uint32_t>{0, 1, 2}));
}

} // namespace
} // namespace clshade
