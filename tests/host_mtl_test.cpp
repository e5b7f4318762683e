// MTL material libraries (host/scene/mtl.h), the OBJ reader's mtllib and usemtl, and the
// scene parser's per-face materials and from_mtl overrides. Files are written into a
// temporary folder; expected values are the numbers the test writes into them.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "host/common/errors.h"
#include "host/mesh/mesh.h"
#include "host/scene/mtl.h"
#include "host/scene/scene.h"
#include "tests/test_support.h"

namespace clshade {
namespace {

namespace fs = std::filesystem;

std::string mtl_error(const std::string& text, const fs::path& file = "lib.mtl")
{
    try {
        parse_mtl(text, file);
    } catch (const InputError& e) {
        return e.what();
    }
    return "(no error)";
}

TEST(Mtl, ColoursShininessAndDissolveBecomeMaterialFields)
{
    const fs::path dir = test::temp_dir();
    test::write_file(dir / "a.png", "not read here");
    test::write_file(dir / "n.png", "not read here");
    const MtlLibrary lib = parse_mtl("# comment\n"
                                     "newmtl red\n"
                                     "Ka 0.1 0.2 0.3\nKd 0.8 0.2 0.1\nKs 0.5\nKe 0 0 0.25\nNs 17\n"
                                     "d 0.75\nillum 2\nNi 1.5\nTf 1 1 1\n"
                                     "map_Kd -clamp on -o 0 0 -s 1 1 1 a.png\n"
                                     "map_d a.png\n"
                                     "map_bump -bm 0.3 n.png\nnorm n.png\nmap_Disp n.png\n"
                                     "newmtl green\nKd 0 1 0\nTr 0.25\n",
                                     dir / "lib.mtl");
    ASSERT_EQ(lib.materials.size(), 2u);
    const Material& r = lib.materials[0];
    EXPECT_EQ(r.name, "red");
    EXPECT_EQ(r.ka, glm::dvec4(0.1, 0.2, 0.3, 0));  // alpha: the scene default (0)
    EXPECT_EQ(r.kd, glm::dvec4(0.8, 0.2, 0.1, 0));
    EXPECT_EQ(r.ks, glm::dvec4(0.5, 0.5, 0.5, 0));  // one number: grey
    EXPECT_EQ(r.ke, glm::dvec4(0, 0, 0.25, 0.75)); // d is Ke's alpha
    EXPECT_EQ(r.shininess, 17);
    EXPECT_EQ(r.base_map, dir / "a.png");
    EXPECT_EQ(r.wrap, WrapMode::Clamp);
    EXPECT_EQ(r.mask_map, dir / "a.png");
    EXPECT_TRUE(r.mask_invert);
    EXPECT_EQ(r.mask_threshold, 0.5);
    EXPECT_EQ(r.height_map, dir / "n.png");
    EXPECT_EQ(r.bump_multiplier, 0.3);
    EXPECT_EQ(r.normal_map, dir / "n.png");
    EXPECT_EQ(r.displacement_map, dir / "n.png");
    const Material& g = lib.materials[1];
    EXPECT_EQ(g.kd, glm::dvec4(0, 1, 0, 0));
    EXPECT_EQ(g.ke.w, 0.75); // Tr = 1 - d
    EXPECT_FALSE(g.has_texture());
    EXPECT_FALSE(g.has_mask());
}

TEST(Mtl, MalformedStatementsNameTheFileLineValueAndExpectation)
{
    EXPECT_NE(mtl_error("newmtl a\nKd 0.5 x 0.5\n").find("lib.mtl: line 2: Kd: got \"x\", expected 1 or 3 finite numbers"),
              std::string::npos);
    EXPECT_NE(mtl_error("newmtl a\nKd 0.5 0.5\n").find("lib.mtl: line 2: Kd: 2 values, expected 1 or 3"),
              std::string::npos);
    EXPECT_NE(mtl_error("newmtl a\nNs -1\n").find("line 2: Ns: got \"-1\", expected one finite number from 0 to 1000000"),
              std::string::npos);
    EXPECT_NE(mtl_error("newmtl a\nd 1.5\n").find("line 2: d: got \"1.5\", expected one finite number from 0 to 1"),
              std::string::npos);
    EXPECT_NE(mtl_error("Kd 1 1 1\n").find("line 1: Kd: before any newmtl"), std::string::npos);
    EXPECT_NE(mtl_error("newmtl a\nnewmtl a\n").find("line 2: newmtl: \"a\" is already defined"), std::string::npos);
    EXPECT_NE(mtl_error("newmtl a\nmap_Kd\n").find("line 2: map_Kd: no file name"), std::string::npos);
    EXPECT_NE(mtl_error("newmtl a\nmap_Kd -clamp maybe t.png\n").find("line 2: map_Kd: -clamp \"maybe\", expected on or off"),
              std::string::npos);
    EXPECT_NE(mtl_error("newmtl a\nmap_Kd -o 0.5 0 t.png\n")
                  .find("line 2: map_Kd: -o 0.5: texture offsets are not supported, expected -o 0 0 0 (the identity)"),
              std::string::npos);
    EXPECT_NE(mtl_error("newmtl a\nmap_Kd -s 2 2 t.png\n").find("-s 2: texture scales are not supported"),
              std::string::npos);
    EXPECT_NE(mtl_error("newmtl a\nmap_Kd -bm 2 t.png\n").find("map_Kd: option \"-bm\""), std::string::npos);
    // A malformed option stays an error when its file is missing too.
    EXPECT_NE(mtl_error("newmtl a\nmap_d -clamp maybe nothing.png\n").find("line 2: map_d: -clamp \"maybe\""),
              std::string::npos);
}

TEST(Mtl, ObjReaderGivesEachTriangleItsUsemtlName)
{
    const fs::path dir = test::temp_dir();
    test::write_file(dir / "m.obj", "mtllib a.mtl b.mtl\n"
                                    "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n"
                                    "f 1 2 3\n"
                                    "usemtl red # comment\nf 1 2 3 4\n"
                                    "usemtl green\nf 1 3 4\n"
                                    "usemtl red\nf 1 2 4\n");
    const Mesh m = load_mesh(dir / "m.obj");
    EXPECT_EQ(m.material_libraries, (std::vector<std::string>{"a.mtl", "b.mtl"}));
    EXPECT_EQ(m.material_names, (std::vector<std::string>{"", "red", "green"}));
    // The quad is two triangles of the fan.
    EXPECT_EQ(m.triangle_material, (std::vector<uint32_t>{0, 1, 1, 2, 1}));
    const ObjMaterialRefs refs = scan_obj_materials(
        "mtllib a.mtl b.mtl\nusemtl red # c\nusemtl green\nusemtl red\n");
    ASSERT_EQ(refs.libraries.size(), 2u);
    EXPECT_EQ(refs.libraries[1].name, "b.mtl");
    ASSERT_EQ(refs.names.size(), 2u);
    EXPECT_EQ(refs.names[0].name, "red");
    EXPECT_EQ(refs.names[1].name, "green");
    EXPECT_EQ(refs.names[1].line, 3u);
}

// A folder with an OBJ using two MTL materials and the scene parser's view of it.
struct MtlScene {
    fs::path dir = test::temp_dir();
    MtlScene()
    {
        test::write_file(dir / "m.obj", "mtllib lib.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\n"
                                        "usemtl red\nf 1 2 3\nusemtl green\nf 1 3 2\n");
        test::write_file(dir / "lib.mtl", "newmtl red\nKd 1 0 0\nnewmtl green\nKd 0 1 0\n");
    }
    Scene parse(const std::string& text) const
    {
        return parse_scene(nlohmann::json::parse(text), dir / "s.json", dir);
    }
    std::string error(const std::string& text) const
    {
        try {
            parse(text);
        } catch (const InputError& e) {
            return e.what();
        }
        return "(no error)";
    }
};

TEST(MtlScene, ObjectWithoutMaterialTakesTheMtlMaterials)
{
    const MtlScene t;
    const Scene s = t.parse(R"({"objects": [{"mesh": "m.obj"}, {"mesh": "m.obj", "material": "mtl"}]})");
    // The default material, then red and green once, shared by both objects.
    ASSERT_EQ(s.materials.size(), 3u);
    EXPECT_EQ(s.materials[1].name, "lib.mtl:red");
    EXPECT_EQ(s.materials[1].kd, glm::dvec4(1, 0, 0, 0));
    EXPECT_EQ(s.materials[2].kd, glm::dvec4(0, 1, 0, 0));
    for (const Object& o : s.objects) {
        EXPECT_EQ(o.face_materials.at("red"), 1);
        EXPECT_EQ(o.face_materials.at("green"), 2);
    }
}

TEST(MtlScene, FromMtlOverridesSomeFieldsOfTheMtlMaterial)
{
    const MtlScene t;
    const Scene s = t.parse(R"({"materials": [{"name": "green", "from_mtl": "lib.mtl", "Ks": [0, 0, 0, 0]}],
                                "objects": [{"mesh": "m.obj"}]})");
    ASSERT_EQ(s.materials.size(), 2u); // the override, then red
    EXPECT_EQ(s.materials[0].kd, glm::dvec4(0, 1, 0, 0)); // from the MTL
    EXPECT_EQ(s.materials[0].ks, glm::dvec4(0, 0, 0, 0)); // from the scene
    EXPECT_EQ(s.objects[0].face_materials.at("green"), 0);
    EXPECT_EQ(s.objects[0].face_materials.at("red"), 1);
    // A named material keeps one material for every face.
    const Scene named = t.parse(R"({"materials": [{"name": "x"}], "objects": [{"mesh": "m.obj", "material": "x"}]})");
    EXPECT_TRUE(named.objects[0].face_materials.empty());
    EXPECT_EQ(named.materials.size(), 1u);
}

TEST(MtlScene, ErrorsNameTheFileAndLine)
{
    const MtlScene t;
    test::write_file(t.dir / "unknown.obj", "mtllib lib.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\n\nusemtl blue\nf 1 2 3\n");
    EXPECT_NE(t.error(R"({"objects": [{"mesh": "unknown.obj"}]})")
                  .find("unknown.obj: line 6: usemtl \"blue\": no such material in its mtllib, expected one of "
                        "(lib.mtl: \"red\", \"green\")"),
              std::string::npos);
    test::write_file(t.dir / "plain.obj", "v 0 0 0\nv 1 0 0\nv 1 1 0\nf 1 2 3\n");
    EXPECT_NE(t.error(R"({"objects": [{"mesh": "plain.obj", "material": "mtl"}]})")
                  .find("objects[0].material: got \"mtl\", but"),
              std::string::npos);
    EXPECT_EQ(t.parse(R"({"objects": [{"mesh": "plain.obj"}]})").materials.size(), 1u);
    EXPECT_NE(t.error(R"({"materials": [{"name": "blue", "from_mtl": "lib.mtl"}], "objects": [{"mesh": "m.obj"}]})")
                  .find("materials[0].name: got \"blue\", but"),
              std::string::npos);
    EXPECT_NE(t.error(R"({"materials": [{"name": "red", "from_mtl": "lib.mtl", "uv": "planar"}],
                          "objects": [{"mesh": "m.obj"}]})")
                  .find("materials[0].uv: got \"planar\", expected no uv in a from_mtl material"),
              std::string::npos);
    test::write_file(t.dir / "bad.mtl", "newmtl red\nKd 1 nan 0\n");
    test::write_file(t.dir / "bad.obj", "mtllib bad.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nusemtl red\nf 1 2 3\n");
    EXPECT_NE(t.error(R"({"objects": [{"mesh": "bad.obj"}]})").find("bad.mtl: line 2: Kd: got \"nan\""),
              std::string::npos);
}

} // namespace
} // namespace clshade
