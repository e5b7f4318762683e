// The clshade executable end to end: render writes the image and the statistics; the
// G-buffer written by `render --gbuffer-out` shades to the same image with `shade`;
// `info` lists a device; exit codes are 0 ok, 2 usage and bad input, 3 device; and every
// bad input gets one line on stderr naming the file, the field and the value, a non-zero
// exit, and leaves no output file and no temporary file behind.
#include <algorithm>
#include <fstream>
#include <set>
#include <sstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "host/gbuffer/gbuffer.h"
#include "host/image/image.h"
#include "tests/test_support.h"

namespace clshade {
namespace {

namespace fs = std::filesystem;

using Result = test::CliStreams;

Result clshade(const fs::path& work, const std::string& args, const std::string& env = "")
{
    return test::clshade_streams(work, args, env);
}

std::set<std::string> listing(const fs::path& dir)
{
    std::set<std::string> names;
    for (const auto& entry : fs::directory_iterator(dir))
        names.insert(entry.path().filename().string());
    return names;
}


// Two spheres of different materials, a world-space point light with attenuation and a
// view-space directional light, on a pure green background that no covered pixel can
// have (every lit colour has red > 0).
const char* const kScene = R"({
  "image": {"width": 96, "height": 64, "background": [0, 1, 0, 1]},
  "camera": {"eye": [0.5, 0.4, 3], "target": [0, 0, 0], "up": [0, 1, 0], "fovy_deg": 45, "near": 0.1, "far": 100},
  "lights": [{"position": [2, 2, 2, 1], "space": "world", "ambient": [0.1, 0.1, 0.1, 1],
              "diffuse": [1, 1, 1, 1], "specular": [1, 1, 1, 1], "attenuation": [1, 0.05, 0.01]},
             {"position": [-1, 0.5, 1, 0], "space": "view", "diffuse": [0.3, 0.3, 0.3, 1],
              "specular": [0.2, 0.2, 0.2, 1]}],
  "materials": [{"name": "clay", "Ke": [0, 0, 0, 0], "Ka": [0.2, 0.2, 0.2, 0], "Kd": [0.8, 0.5, 0.3, 0],
                 "Ks": [0.5, 0.5, 0.5, 0], "shininess": 32},
                {"name": "blue", "Kd": [0.2, 0.3, 0.9, 0], "shininess": 8}],
  "objects": [{"mesh": "sphere.obj", "material": "clay"},
              {"mesh": "sphere.obj", "material": "blue", "transform": {"translate": [1.1, 0, -1], "scale": 0.5}}]
})";

constexpr size_t kSphereTriangles = 2 * 16 * 32 - 2 * 32; // make_uv_sphere(16, 32)

// A work folder holding sphere.obj and scene.json (kScene, or `scene`).
fs::path work_folder(const std::string& scene = kScene)
{
    const fs::path work = test::temp_dir() / "work";
    fs::create_directories(work);
    write_obj(make_uv_sphere(16, 32), work / "sphere.obj");
    test::write_file(work / "scene.json", scene);
    return work;
}

// Channel c (0 r, 1 g, 2 b, 3 a) of a float image.
const PlaneVector<float>& channel(const Image& image, int c)
{
    return c == 0 ? image.r : c == 1 ? image.g : c == 2 ? image.b : image.a;
}

size_t pixels_unlike(const Image& image, const float colour[4])
{
    size_t n = 0;
    for (int y = 0; y < image.height; ++y)
        for (int x = 0; x < image.width; ++x) {
            const size_t i = image.index(x, y);
            n += image.r[i] != colour[0] || image.g[i] != colour[1] || image.b[i] != colour[2] ||
                 image.a[i] != colour[3];
        }
    return n;
}

// --- render, info, exit codes -----------------------------------------------------------

TEST(CliRender, WritesThePngAndTheStatistics)
{
    const fs::path work = work_folder();
    const Result r = clshade(work, "render scene.json -o out.png --stats stats.json --reference");
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_EQ(r.err, "");
    EXPECT_NE(r.out.find("error against the double reference"), std::string::npos) << r.out;
    EXPECT_EQ(listing(work), (std::set<std::string>{"scene.json", "sphere.obj", "out.png", "stats.json"}));

    const Image png = read_image_float(work / "out.png");
    EXPECT_EQ(png.width, 96);
    EXPECT_EQ(png.height, 64);
    const float green[4] = {0, 1, 0, 1};
    const size_t covered = pixels_unlike(png, green);

    const nlohmann::json s = test::read_json(work / "stats.json");
    for (const char* key : {"width", "height", "triangles", "pixels_covered", "raster_ms", "shade_ms", "total_ms",
                            "kernel_build_ms", "device", "reference"})
        EXPECT_TRUE(s.contains(key)) << key;
    EXPECT_EQ(s["width"], 96);
    EXPECT_EQ(s["height"], 64);
    EXPECT_EQ(s["triangles"], 2 * kSphereTriangles);
    EXPECT_EQ(s["pixels_covered"], covered) << "covered pixels are the pixels unlike the background";
    EXPECT_GT(covered, 1000u);
    for (const char* key : {"raster_ms", "shade_ms", "total_ms", "kernel_build_ms"}) {
        ASSERT_TRUE(s[key].is_number()) << key;
        EXPECT_GE(s[key].get<double>(), 0.0) << key;
    }
    ASSERT_TRUE(s["device"].is_string());
    EXPECT_FALSE(s["device"].get<std::string>().empty());
    const nlohmann::json& ref = s["reference"];
    for (const char* key : {"max_abs", "rmse", "psnr_db"})
        ASSERT_TRUE(ref.contains(key) && ref[key].is_number()) << key;
    EXPECT_LT(ref["max_abs"].get<double>(), 1e-5);
    EXPECT_LE(ref["rmse"].get<double>(), ref["max_abs"].get<double>());
    EXPECT_GT(ref["psnr_db"].get<double>(), 100.0);
    std::cout << "[ cli ] reference: max_abs " << ref["max_abs"] << ", rmse " << ref["rmse"] << ", psnr_db "
              << ref["psnr_db"] << "\n";
}

// --size overrides the scene's size; without --reference there is no reference object;
// the EXR holds the float colours that the PNG quantises (round(clamp(c) * 255)) channel
// by channel, alpha included: with alpha between 0 and 1 the PNG's colour is not divided
// by alpha (OpenImageIO's default for PNG), e.g. the background (0.2, 0.4, 0.6, 0.5) is
// stored as (51, 102, 153, 128).
TEST(CliRender, SizeOptionAndExrOutput)
{
    const fs::path work = work_folder(R"({
      "image": {"width": 96, "height": 64, "background": [0.2, 0.4, 0.6, 0.5]},
      "camera": {"eye": [0, 0, 3], "target": [0, 0, 0]},
      "lights": [{"position": [1, 1, 1, 0], "ambient": [0.1, 0.1, 0.1, 0.1]}],
      "materials": [{"Ke": [0, 0, 0, 0.25], "Kd": [0.6, 0.3, 0.1, 0.25], "Ks": [0.4, 0.4, 0.4, 0.1]}],
      "objects": [{"mesh": "sphere.obj"}]})");
    ASSERT_EQ(clshade(work, "render scene.json -o out.exr --size 40x30 --stats stats.json").code, 0);
    ASSERT_EQ(clshade(work, "render scene.json -o out.png --size 40x30").code, 0);
    const nlohmann::json s = test::read_json(work / "stats.json");
    EXPECT_EQ(s["width"], 40);
    EXPECT_EQ(s["height"], 30);
    EXPECT_FALSE(s.contains("reference"));
    const Image exr = read_image_float(work / "out.exr"), png = read_image_float(work / "out.png");
    ASSERT_EQ(exr.width, 40);
    ASSERT_EQ(png.height, 30);
    int differ = 0, over_one = 0;
    for (size_t i = 0; i < exr.r.size(); ++i)
        for (int c = 0; c < 4; ++c) {
            const float f = channel(exr, c)[i];
            const long expected = std::lround(std::min(std::max(f, 0.0f), 1.0f) * 255.0f);
            const long got = std::lround(channel(png, c)[i] * 255.0f);
            differ += got != expected;
            over_one += std::abs(got - expected) > 1;
        }
    EXPECT_EQ(over_one, 0);
    EXPECT_LE(differ, 2) << "only colours within float rounding of a rounding boundary";
    const size_t corner = png.index(0, 0);
    EXPECT_EQ(std::lround(png.r[corner] * 255), 51);
    EXPECT_EQ(std::lround(png.g[corner] * 255), 102);
    EXPECT_EQ(std::lround(png.b[corner] * 255), 153);
    EXPECT_EQ(std::lround(png.a[corner] * 255), 128);
}

// Images are written top row first: a sphere above the image centre covers top rows only.
TEST(CliRender, ImagesAreWrittenTopRowFirst)
{
    std::string scene = R"({"image": {"width": 48, "height": 48, "background": [0, 1, 0, 1]},
      "camera": {"eye": [0, 0, 3], "target": [0, 0, 0]},
      "objects": [{"mesh": "sphere.obj", "transform": {"translate": [0, 0.9, 0], "scale": 0.5}}]})";
    const fs::path work = work_folder(scene);
    ASSERT_EQ(clshade(work, "render scene.json -o out.png").code, 0);
    const Image png = read_image_float(work / "out.png");
    size_t top = 0, bottom = 0;
    for (int y = 0; y < png.height; ++y)
        for (int x = 0; x < png.width; ++x) {
            const size_t i = png.index(x, y);
            const bool covered = !(png.r[i] == 0 && png.g[i] == 1 && png.b[i] == 0);
            (y < png.height / 2 ? top : bottom) += covered;
        }
    EXPECT_GT(top, 100u);
    EXPECT_EQ(bottom, 0u);
}

TEST(CliInfo, ListsADeviceAndTheChoice)
{
    const fs::path work = work_folder();
    const Result r = clshade(work, "info");
    EXPECT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.out.find("[0]"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("clshade uses device"), std::string::npos) << r.out;
}

// Exit code 2: usage errors, as bad input (tests/cli_grammar_test.cpp has their messages).
TEST(CliExitCodes, UsageErrorsExitWith2)
{
    const fs::path work = work_folder();
    EXPECT_EQ(clshade(work, "").code, 2);
    EXPECT_EQ(clshade(work, "render scene.json").code, 2) << "missing -o";
    EXPECT_EQ(clshade(work, "render scene.json -o out.png --no-such-option").code, 2);
    EXPECT_EQ(clshade(work, "paint scene.json").code, 2);
    EXPECT_EQ(listing(work), (std::set<std::string>{"scene.json", "sphere.obj"}));
}

// Exit code 3: no OpenCL platform (an empty ICD vendor folder), naming the package.
TEST(CliExitCodes, NoOpenClPlatformExitsWith3)
{
    const fs::path work = work_folder();
    fs::create_directories(work.parent_path() / "no-vendors");
    const std::string no_platform = "OCL_ICD_VENDORS='" + (work.parent_path() / "no-vendors").string() + "'";
    Result r = clshade(work, "render scene.json -o out.png", no_platform);
    EXPECT_EQ(r.code, 3) << r.err;
    EXPECT_NE(r.err.find("pocl-opencl-icd"), std::string::npos) << r.err;
    r = clshade(work, "info", no_platform);
    EXPECT_EQ(r.code, 3);
    EXPECT_NE(r.out.find("pocl-opencl-icd"), std::string::npos) << r.out;
    EXPECT_EQ(listing(work), (std::set<std::string>{"scene.json", "sphere.obj"}));
}

// --- The G-buffer round trip ------------------------------------------------------------

// render --gbuffer-out then shade: the same image, byte for byte (PNG) and bit for bit
// (EXR); the file holds view-space positions (z < 0 where covered) and both materials.
TEST(CliGBuffer, RenderThenShadeGivesTheSameImage)
{
    const fs::path work = work_folder();
    ASSERT_EQ(clshade(work, "render scene.json -o a.png --gbuffer-out gb.exr --stats a.json").code, 0);
    ASSERT_EQ(clshade(work, "shade gb.exr scene.json -o b.png --stats b.json").code, 0);
    ASSERT_EQ(clshade(work, "render scene.json -o a.exr").code, 0);
    ASSERT_EQ(clshade(work, "shade gb.exr scene.json -o b.exr").code, 0);
    for (const char* ext : {".png", ".exr"}) {
        SCOPED_TRACE(ext);
        const Image a = read_image_float(work / (std::string("a") + ext));
        const Image b = read_image_float(work / (std::string("b") + ext));
        ASSERT_EQ(a.width, b.width);
        ASSERT_EQ(a.height, b.height);
        EXPECT_EQ(a.r, b.r);
        EXPECT_EQ(a.g, b.g);
        EXPECT_EQ(a.b, b.b);
        EXPECT_EQ(a.a, b.a);
    }
    EXPECT_EQ(test::read_json(work / "a.json")["pixels_covered"], test::read_json(work / "b.json")["pixels_covered"]);

    const GBuffer g = read_gbuffer_exr(work / "gb.exr", size_t(1) << 30);
    size_t covered = 0, positive_z = 0;
    std::set<uint32_t> materials;
    for (int y = 0; y < g.height; ++y)
        for (int x = 0; x < g.width; ++x) {
            const size_t i = g.index(x, y);
            if (!g.covered(i))
                continue;
            ++covered;
            positive_z += g.pz[i] >= 0;
            materials.insert(g.material[i]);
        }
    EXPECT_EQ(test::read_json(work / "a.json")["pixels_covered"], covered);
    EXPECT_EQ(positive_z, 0u);
    EXPECT_EQ(materials, (std::set<uint32_t>{0, 1}));
}

// With shading.space world the rasterized G-buffer is in world space; the file must still
// hold view-space values, so that `shade` (which shades in view space) gives the same
// image: within float rounding of the conversion (float: 1e-5; quantised as the PNG
// stores it: at most 0.1 % of the channels by 1 level).
TEST(CliGBuffer, WorldSpaceRenderWritesAViewSpaceGBuffer)
{
    std::string scene = kScene;
    scene.insert(scene.rfind('}'), R"(, "shading": {"space": "world"})");
    const fs::path work = work_folder(scene);
    ASSERT_EQ(clshade(work, "render scene.json -o a.exr --gbuffer-out gb.exr").code, 0);
    ASSERT_EQ(clshade(work, "shade gb.exr scene.json -o b.exr").code, 0);
    const Image a = read_image_float(work / "a.exr"), b = read_image_float(work / "b.exr");
    auto level = [](float v) { return std::lround(std::min(std::max(v, 0.0f), 1.0f) * 255.0f); };
    double max_diff = 0;
    int levels = 0, over_one = 0;
    for (size_t i = 0; i < a.r.size(); ++i)
        for (int c = 0; c < 4; ++c) {
            max_diff = std::max(max_diff, double(std::fabs(channel(a, c)[i] - channel(b, c)[i])));
            const long la = level(channel(a, c)[i]), lb = level(channel(b, c)[i]);
            levels += la != lb;
            over_one += std::abs(la - lb) > 1;
        }
    std::cout << "[ cli ] world-space round trip: max float difference " << max_diff << ", " << levels
              << " RGBA8 channels differ\n";
    EXPECT_LT(max_diff, 1e-5);
    EXPECT_EQ(over_one, 0);
    EXPECT_LE(levels, static_cast<int>(a.r.size() * 4 / 1000));
}

// --- Bad inputs -------------------------------------------------------------------------
//
// One test per bad input (each runs clshade once), in three tables: scene and options,
// meshes, G-buffers. Each checks the exit code, nothing on stdout, exactly one line on
// stderr starting "clshade: " and containing every expected part (the file, the field or
// place, the value), and the work folder unchanged: no output and no temporary file.

struct BadInput {
    std::string name; // the test's name
    std::vector<std::pair<std::string, std::string>> files; // written into the work folder first
    std::string args;
    std::vector<std::string> message; // substrings of the one-line error
    int code = 2;
};

std::ostream& operator<<(std::ostream& out, const BadInput& c) { return out << c.name; }

std::string data_file(const std::string& name)
{
    return (test::source_dir() / "tests" / "data" / name).string();
}

std::string scene_text_with(const std::string& extra, const std::string& object = R"({"mesh": "sphere.obj"})")
{
    return R"({"image": {"width": 32, "height": 24}, "objects": [)" + object + "]" + extra + "}";
}

std::string scene_with_mesh(const std::string& mesh_file)
{
    return scene_text_with("", R"({"mesh": ")" + mesh_file + R"("})");
}

// The G-buffer inputs, written with clshade's own writers (no device needed): gb.exr, a
// 16x12 G-buffer whose covered pixels use material 1, and plain.exr, a colour image.
void write_gbuffer_inputs(const fs::path& work)
{
    GBuffer g;
    g.allocate(16, 12, false, size_t(1) << 20);
    for (int y = 4; y < 8; ++y)
        for (int x = 4; x < 12; ++x) {
            const size_t i = g.index(x, y);
            g.pz[i] = -2;
            g.nz[i] = 1;
            g.material[i] = 1;
        }
    write_gbuffer_exr(g, work / "gb.exr");
    Image plain;
    plain.allocate(16, 12, 16, PixelFormat::Float);
    write_image(plain, work / "plain.exr");
}

class CliBadInput : public testing::TestWithParam<BadInput> {};

TEST_P(CliBadInput, OneLineErrorNoOutputNoTemporaryFile)
{
    const BadInput& c = GetParam();
    const fs::path work = work_folder();
    fs::create_directories(work / "folder.json");
    fs::create_directories(work / "taken.png"); // a folder where the output would go
    write_gbuffer_inputs(work);
    test::write_file(work / "one.json", scene_text_with("")); // one material
    for (const auto& [name, text] : c.files)
        test::write_file(work / name, text);
    const std::set<std::string> before = listing(work);
    const Result r = clshade(work, c.args);
    RecordProperty("stderr", r.err);
    EXPECT_EQ(r.code, c.code) << r.err;
    EXPECT_EQ(r.out, "");
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << "one line: " << r.err;
    EXPECT_EQ(r.err.rfind("clshade: ", 0), 0u) << r.err;
    for (const std::string& part : c.message)
        EXPECT_NE(r.err.find(part), std::string::npos) << "\"" << part << "\" not in: " << r.err;
    EXPECT_EQ(listing(work), before) << "an output or temporary file was left";
}

std::string case_name(const testing::TestParamInfo<BadInput>& info) { return info.param.name; }

const BadInput kSceneAndOptionCases[] = {
    {"MissingScene", {}, "render nope.json -o out.png", {"nope.json", "no such file"}},
    {"SceneIsAFolder", {}, "render folder.json -o out.png", {"folder.json", "not a regular file"}},
    {"MalformedJson", {{"s.json", R"({"objects": [)"}}, "render s.json -o out.png", {"s.json", "malformed JSON"}},
    {"WrongType",
     {{"s.json", scene_text_with(R"(, "materials": [{"shininess": "inf"}])")}},
     "render s.json -o out.png",
     {"s.json", "materials[0].shininess", "\"inf\"", "expected a number"}},
    {"UnknownKey",
     {{"s.json", scene_text_with(R"(, "colour": 1)")}},
     "render s.json -o out.png",
     {"s.json", "colour", "unknown key"}},
    {"NumberBeyondDouble",
     {{"s.json", scene_text_with(R"(, "materials": [{"shininess": 1e999}])")}},
     "render s.json -o out.png",
     {"s.json", "materials[0].shininess", "1e999"}},
    {"WidthZero",
     {{"s.json", R"({"image": {"width": 0}, "objects": [{"mesh": "sphere.obj"}]})"}},
     "render s.json -o out.png",
     {"s.json", "image.width", "got 0"}},
    {"HeightZero",
     {{"s.json", R"({"image": {"height": 0}, "objects": [{"mesh": "sphere.obj"}]})"}},
     "render s.json -o out.png",
     {"s.json", "image.height", "got 0"}},
    {"HeightZeroOption", {}, "render scene.json -o out.png --size 10x0", {"--size", "10x0"}},
    {"AttenuationAllZero",
     {{"s.json", scene_text_with(R"(, "lights": [{"position": [1, 1, 1, 1], "attenuation": [0, 0, 0]}])")}},
     "render s.json -o out.png",
     {"s.json", "lights[0].attenuation", "[0,0,0]"}},
    {"AttenuationNegative",
     {{"s.json", scene_text_with(R"(, "lights": [{"position": [1, 1, 1, 1], "attenuation": [1, 0, -0.5]}])")}},
     "render s.json -o out.png",
     {"s.json", "lights[0].attenuation[2]", "-0.5"}},
    {"NegativeShininess",
     {{"s.json", scene_text_with(R"(, "materials": [{"shininess": -1}])")}},
     "render s.json -o out.png",
     {"s.json", "materials[0].shininess", "-1"}},
    {"NoSuchMaterial",
     {{"s.json", scene_text_with("", R"({"mesh": "sphere.obj", "material": "gold"})")}},
     "render s.json -o out.png",
     {"s.json", "objects[0].material", "\"gold\""}},
    {"SizeZero", {}, "render scene.json -o out.png --size 0x10", {"--size", "0x10"}},
    {"SizeTooLarge", {}, "render scene.json -o out.png --size 30000x30000", {"--size", "30000x30000"}},
    {"BeyondMaxMemory",
     {},
     "render scene.json -o out.png --size 4000x3000 --max-memory 64M",
     {"4000x3000", "64 MiB", "--max-memory"}},
    {"BadMaxMemory", {}, "render scene.json -o out.png --max-memory lots", {"--max-memory", "lots"}},
    {"BadPrecision", {}, "render scene.json -o out.png --precision sloppy", {"--precision", "sloppy"}},
    {"OutputFolderMissing", {}, "render scene.json -o nodir/out.png", {"nodir/out.png", "does not exist"}},
    {"UnknownOutputExtension", {}, "render scene.json -o out.bmp", {"out.bmp", ".png or .exr"}},
    {"GBufferOutputNotExr",
     {},
     "render scene.json -o out.png --gbuffer-out gb.png",
     {"--gbuffer-out", "gb.png", ".exr"}},
    {"StatsFolderMissing", {}, "render scene.json -o out.png --stats nodir/s.json", {"--stats", "nodir"}},
    // A folder where the image would go: refused before rendering (host/common/output_files.h).
    {"OutputBlockedByAFolder", {}, "render scene.json -o taken.png", {"-o: \"taken.png\"", "is a folder"}},
};
INSTANTIATE_TEST_SUITE_P(Scene, CliBadInput, testing::ValuesIn(kSceneAndOptionCases), case_name);

const BadInput kMeshCases[] = {
    {"MissingMesh", {{"s.json", scene_with_mesh("nope.obj")}}, "render s.json -o out.png", {"nope.obj", "no such file"}},
    {"NoFaces", {{"s.json", scene_with_mesh(data_file("bad/no_faces.obj"))}}, "render s.json -o out.png",
     {"no_faces.obj", "no faces"}},
    {"NanVertex", {{"s.json", scene_with_mesh(data_file("bad/nan_vertex.obj"))}}, "render s.json -o out.png",
     {"nan_vertex.obj", "line 2", "\"nan\"", "not finite"}},
    {"HugeVertex", {{"s.json", scene_with_mesh(data_file("bad/huge_vertex.obj"))}}, "render s.json -o out.png",
     {"huge_vertex.obj", "line 3", "\"1e999\"", "not finite"}},
    {"ObjIndexOutOfRange", {{"s.json", scene_with_mesh(data_file("bad/index_out_of_range.obj"))}},
     "render s.json -o out.png", {"index_out_of_range.obj", "line 5", "vertex index 99", "out of range"}},
    {"OffIndexOutOfRange", {{"s.json", scene_with_mesh(data_file("bad/index_out_of_range.off"))}},
     "render s.json -o out.png", {"index_out_of_range.off", "face 0", "\"3\"", "out of range"}},
    {"PlyIndexOutOfRange", {{"s.json", scene_with_mesh(data_file("bad/index_out_of_range.ply"))}},
     "render s.json -o out.png", {"index_out_of_range.ply", "face 0", "vertex index 7", "out of range"}},
    {"StlInfiniteVertex", {{"s.json", scene_with_mesh(data_file("bad/huge_vertex.stl"))}}, "render s.json -o out.png",
     {"huge_vertex.stl", "line 6", "\"-1e999\""}},
    {"UnknownMeshFormat", {{"s.json", scene_with_mesh("scene.json")}}, "render s.json -o out.png",
     {"scene.json", "unknown mesh format", ".json"}},
};
INSTANTIATE_TEST_SUITE_P(Mesh, CliBadInput, testing::ValuesIn(kMeshCases), case_name);

const BadInput kGBufferCases[] = {
    {"MissingGBuffer", {}, "shade nope.exr scene.json -o out.png", {"nope.exr", "no such file"}},
    {"GBufferNotAnImage", {{"text.exr", "not an EXR file\n"}}, "shade text.exr scene.json -o out.png", {"text.exr"}},
    {"GBufferWithoutPositions", {}, "shade plain.exr scene.json -o out.png", {"plain.exr", "no channel \"P.X\""}},
    {"MaterialBeyondTheScene", {}, "shade gb.exr one.json -o out.png", {"gb.exr", "material 1", "one.json"}},
    {"MissingSceneForShade", {}, "shade gb.exr nope.json -o out.png", {"nope.json", "no such file"}},
    {"ShadeUnknownOutputExtension", {}, "shade gb.exr scene.json -o out.jpg", {"out.jpg", ".png or .exr"}},
};
INSTANTIATE_TEST_SUITE_P(GBuffer, CliBadInput, testing::ValuesIn(kGBufferCases), case_name);

} // namespace
} // namespace clshade
