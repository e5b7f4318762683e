// The clshade executable's start-up and output stages: --stats names the time of every
// stage; the kernel-cache label tells a compile from PoCL's cache hit; both --compression
// settings write standard files with the same pixels; the executable does not link
// OpenImageIO (it loads its module only for what needs it, and runs without it).
#include <cmath>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "host/image/image.h"
#include "host/mesh/mesh.h"
#include "tests/test_support.h"

namespace clshade {
namespace {

namespace fs = std::filesystem;

const char* const kStagesScene = R"({
  "image": {"width": 64, "height": 48, "background": [0.1, 0.2, 0.3, 1]},
  "camera": {"eye": [0, 0, 3], "target": [0, 0, 0], "up": [0, 1, 0], "fovy_deg": 45, "near": 0.1, "far": 100},
  "lights": [{"position": [2, 2, 2, 1], "ambient": [0.1, 0.1, 0.1, 1]}],
  "materials": [{"Kd": [0.8, 0.5, 0.3, 0], "Ks": [0.5, 0.5, 0.5, 0], "shininess": 32}],
  "objects": [{"mesh": "sphere.obj"}]
})";

fs::path stages_work_folder()
{
    const fs::path work = test::temp_dir() / "work";
    fs::create_directories(work);
    write_obj(make_uv_sphere(16, 32), work / "sphere.obj");
    test::write_file(work / "scene.json", kStagesScene);
    return work;
}

// Whether clshade's device is PoCL's (the cache tests read PoCL's cache folder).
bool runs_on_pocl()
{
    std::string platforms;
    test::run_command("'" + std::string(test::clshade_binary()) + "' info", &platforms);
    return platforms.find("Portable Computing Language") != std::string::npos;
}



TEST(CliStages, StatsGiveEveryStageOfARender)
{
    const fs::path work = stages_work_folder();
    std::string out;
    ASSERT_EQ(test::clshade_in(work, "render scene.json -o out.png --stats stats.json", &out), 0) << out;
    const nlohmann::json s = test::read_json(work / "stats.json");
    ASSERT_TRUE(s.contains("stages") && s["stages"].is_object()) << s.dump();
    for (const char* stage : {"start_to_main", "scene", "opencl_setup", "textures", "meshes", "rasterization",
                              "kernel_program", "shading", "encoding", "writing"}) {
        ASSERT_TRUE(s["stages"].contains(stage)) << stage;
        ASSERT_TRUE(s["stages"][stage].is_number()) << stage;
        const double ms = s["stages"][stage].get<double>();
        EXPECT_TRUE(std::isfinite(ms)) << stage;
        EXPECT_GE(ms, 0.0) << stage;
    }
    EXPECT_EQ(s["compression"], "fast");
    const std::string cache = s["kernel_cache"].get<std::string>();
    EXPECT_TRUE(cache == "compiled" || cache == "driver_cache" || cache == "program_cache" || cache == "built") << cache;
}

TEST(CliStages, ShadeStatsGiveTheGBufferFile)
{
    const fs::path work = stages_work_folder();
    std::string out;
    ASSERT_EQ(test::clshade_in(work, "render scene.json -o a.png --gbuffer-out gb.exr", &out), 0) << out;
    ASSERT_EQ(test::clshade_in(work, "shade gb.exr scene.json -o b.png --stats stats.json", &out), 0) << out;
    const nlohmann::json s = test::read_json(work / "stats.json");
    for (const char* stage : {"start_to_main", "scene", "gbuffer_file", "opencl_setup", "kernel_program", "shading",
                              "encoding", "writing"}) {
        ASSERT_TRUE(s["stages"].contains(stage) && s["stages"][stage].is_number()) << stage;
        EXPECT_GE(s["stages"][stage].get<double>(), 0.0) << stage;
    }
}

// Fresh PoCL and clshade cache folders: the first render compiles (PoCL's folder gains
// an entry), the second makes the program from clshade's program cache, a third with that
// cache off finds the program in PoCL's, one whose program-cache entry was damaged
// builds from source (PoCL's cache) and writes the entry again, which the next one uses;
// the summary line says which, and all five write the same bytes.
TEST(CliStages, KernelCacheLabelTellsACompileFromACacheHit)
{
    const fs::path work = stages_work_folder();
    if (!runs_on_pocl())
        GTEST_SKIP() << "the cache probe knows PoCL only";
    const fs::path pocl = work / "pocl-cache", programs = work / "clshade-cache";
    for (const fs::path& folder : {pocl, programs}) {
        fs::remove_all(folder);
        fs::create_directories(folder);
    }
    const std::string pocl_env = "POCL_CACHE_DIR='" + pocl.string() + "' POCL_KERNEL_CACHE=1";
    const std::string env = pocl_env + " CLSHADE_CACHE_DIR='" + programs.string() + "'";
    std::string first, second, third, fourth;
    ASSERT_EQ(test::clshade_in(work, "render scene.json -o a.png --stats a.json", &first, env), 0) << first;
    ASSERT_EQ(test::clshade_in(work, "render scene.json -o b.png --stats b.json", &second, env), 0) << second;
    ASSERT_EQ(test::clshade_in(work, "render scene.json -o c.png --stats c.json", &third, pocl_env + " CLSHADE_CACHE_DIR=off"), 0)
        << third;
    EXPECT_EQ(test::read_json(work / "a.json")["kernel_cache"], "compiled");
    EXPECT_EQ(test::read_json(work / "b.json")["kernel_cache"], "program_cache");
    EXPECT_EQ(test::read_json(work / "c.json")["kernel_cache"], "driver_cache");
    EXPECT_NE(first.find("cold: compiled in this run"), std::string::npos) << first;
    EXPECT_NE(second.find("clshade's program cache"), std::string::npos) << second;
    EXPECT_NE(third.find("PoCL's kernel cache"), std::string::npos) << third;

    // One entry, named by its key; its binary's bytes replaced by garbage of the same length.
    std::vector<fs::path> entries;
    for (const auto& e : fs::directory_iterator(programs / "programs"))
        entries.push_back(e.path());
    ASSERT_EQ(entries.size(), 1u);
    std::string bytes = test::read_file(entries[0]);
    ASSERT_GT(bytes.size(), 4096u);
    std::fill(bytes.end() - 4096, bytes.end(), '\x5a');
    test::write_file(entries[0], bytes);
    ASSERT_EQ(test::clshade_in(work, "render scene.json -o d.png --stats d.json", &fourth, env), 0) << fourth;
    EXPECT_EQ(test::read_json(work / "d.json")["kernel_cache"], "driver_cache") << fourth;
    // That build wrote the entry again, whole: the next one is a program-cache hit.
    std::string fifth;
    ASSERT_EQ(test::clshade_in(work, "render scene.json -o e.png --stats e.json", &fifth, env), 0) << fifth;
    EXPECT_EQ(test::read_json(work / "e.json")["kernel_cache"], "program_cache") << fifth;

    const std::string image = test::read_file(work / "a.png");
    for (const char* other : {"b.png", "c.png", "d.png", "e.png"})
        EXPECT_EQ(test::read_file(work / other), image) << other;
}

// The compiled work-group functions in a PoCL cache folder (one shared object each).
size_t compiled_functions(const fs::path& pocl_cache)
{
    size_t n = 0;
    for (const auto& e : fs::recursive_directory_iterator(pocl_cache))
        n += e.path().extension() == ".so";
    return n;
}

// PoCL builds each kernel for any work-group size when clshade keeps its binary and, unless
// POCL_WORK_GROUP_SPECIALIZATION=0, again at the first launch for the launch's size. clshade
// sets it (host/opencl/opencl_runtime.h): a cold render compiles its one kernel once, and a
// user's own setting wins (two compilations).
TEST(CliStages, ColdRenderCompilesItsKernelOnceUnlessTheUserAsksForSpecialization)
{
    const fs::path work = stages_work_folder();
    if (!runs_on_pocl())
        GTEST_SKIP() << "the count is of PoCL's cache folder";
    for (const auto& [setting, expected] : {std::pair<std::string, size_t>{"env -u POCL_WORK_GROUP_SPECIALIZATION", 1}, {"POCL_WORK_GROUP_SPECIALIZATION=1", 2}}) {
        const fs::path pocl = work / "pocl-once", programs = work / "clshade-once";
        for (const fs::path& folder : {pocl, programs}) {
            fs::remove_all(folder);
            fs::create_directories(folder);
        }
        const std::string env = setting + " POCL_CACHE_DIR='" + pocl.string() + "' POCL_KERNEL_CACHE=1 CLSHADE_CACHE_DIR='" +
                                programs.string() + "'";
        std::string out;
        ASSERT_EQ(test::clshade_in(work, "render scene.json -o once.png", &out, env), 0) << out;
        EXPECT_EQ(compiled_functions(pocl), expected) << "with \"" << setting << "\"";
    }
}

// fast and small write the same pixels (read back through OpenImageIO, an independent
// decoder); small's PNG is not larger.
TEST(CliStages, BothCompressionsWriteTheSamePixels)
{
    const fs::path work = stages_work_folder();
    std::string out;
    for (const char* c : {"fast", "small"})
        for (const char* ext : {"png", "exr"})
            ASSERT_EQ(test::clshade_in(work, std::string("render scene.json --compression ") + c + " -o " + c + "." + ext, &out),
                      0)
                << out;
    for (const char* ext : {".png", ".exr"}) {
        const Image a = read_image_float(work / (std::string("fast") + ext));
        const Image b = read_image_float(work / (std::string("small") + ext));
        ASSERT_EQ(a.width, 64);
        ASSERT_EQ(a.height, 48);
        ASSERT_EQ(b.width, 64);
        ASSERT_EQ(b.height, 48);
        EXPECT_EQ(a.r, b.r) << ext;
        EXPECT_EQ(a.g, b.g) << ext;
        EXPECT_EQ(a.b, b.b) << ext;
        EXPECT_EQ(a.a, b.a) << ext;
    }
    EXPECT_LE(fs::file_size(work / "small.png"), fs::file_size(work / "fast.png"));
    EXPECT_LE(fs::file_size(work / "small.exr"), fs::file_size(work / "fast.exr"));
    // Both EXR files are ZIP-compressed: below the 16 bytes a pixel of the raw floats.
    EXPECT_LT(fs::file_size(work / "fast.exr"), 64u * 48 * 16);
}

TEST(CliStages, UnknownCompressionIsABadInput)
{
    const fs::path work = stages_work_folder();
    std::string out;
    EXPECT_EQ(test::clshade_in(work, "render scene.json --compression tiny -o out.png", &out), 2);
    EXPECT_NE(out.find("--compression: got \"tiny\", expected fast or small"), std::string::npos) << out;
    EXPECT_FALSE(fs::exists(work / "out.png"));
}

// Without its OpenImageIO module clshade still renders what needs no image file, and a
// texture gives one line naming the texture and the module.
TEST(CliStages, WithoutTheModuleOnlyTexturesFail)
{
    const fs::path work = stages_work_folder();
    // The texture cache off: a cached texture would need no module.
    const std::string missing = "CLSHADE_CACHE_DIR=off CLSHADE_OIIO_MODULE='" + (work / "absent.so").string() + "'";
    std::string out;
    EXPECT_EQ(test::clshade_in(work, "render scene.json -o plain.png", &out, missing), 0) << out;
    EXPECT_TRUE(fs::exists(work / "plain.png"));
    const fs::path textured = test::source_dir() / "meshes" / "spot_textured.json";
    EXPECT_EQ(test::clshade_in(work, "render '" + textured.string() + "' --size 32x24 -o tex.png", &out, missing), 2);
    EXPECT_NE(out.find("cannot load libclshade_oiio.so"), std::string::npos) << out;
    EXPECT_NE(out.find("spot_texture.png"), std::string::npos) << out;
    EXPECT_FALSE(fs::exists(work / "tex.png"));
    // With the texture in the cache (put there by a render that has the module), the
    // module is not needed.
    const std::string cache = "CLSHADE_CACHE_DIR='" + (work / "cache").string() + "'";
    ASSERT_EQ(test::clshade_in(work, "render '" + textured.string() + "' --size 32x24 -o a.png", &out, cache), 0) << out;
    EXPECT_EQ(test::clshade_in(work, "render '" + textured.string() + "' --size 32x24 -o b.png", &out,
                               cache + " CLSHADE_OIIO_MODULE='" + (work / "absent.so").string() + "'"),
              0)
        << out;
    EXPECT_EQ(test::read_file(work / "a.png"), test::read_file(work / "b.png"));
}

TEST(CliStages, TheExecutableDoesNotLinkOpenImageIO)
{
    std::string libraries;
    ASSERT_EQ(test::run_command("ldd '" + std::string(test::clshade_binary()) + "'", &libraries), 0);
    EXPECT_EQ(libraries.find("libOpenImageIO"), std::string::npos) << libraries;
    EXPECT_NE(libraries.find("libOpenCL"), std::string::npos) << libraries;
}

} // namespace
} // namespace clshade
