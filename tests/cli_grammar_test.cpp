// One command-line grammar: every usage error is one line "clshade: error: ..." with a
// pointer to --help and exit 2; --device takes a device number only; --version answers on
// every subcommand with the project's version; --set changes one scene field; --verbose
// shows the stages, and a compile says so.
#include <fstream>
#include <regex>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tests/test_support.h"

namespace clshade {
namespace {

namespace fs = std::filesystem;

// The tiny cow scene and a job file of one job rendering it.
fs::path grammar_work()
{
    const fs::path work = test::tiny_spot_work();
    test::write_file(work / "jobs.json", R"({"scene": "scene.json", "jobs": [{"output": "a.png"}]})");
    return work;
}

TEST(CliGrammar, EveryUsageErrorIsOneLineWithTheHelpHintAndExit2)
{
    const fs::path work = grammar_work();
    const std::pair<const char*, const char*> cases[] = {
        {"", "clshade --help"},
        {"paint scene.json", "unknown subcommand \"paint\", expected render, shade, info or batch"},
        {"render scene.json", "clshade render --help"}, // no -o
        {"render scene.json -o x.png --no-such-option", "clshade render --help"},
        {"render scene.json -o x.png --device -1", "--device: got \"-1\", expected a device number"},
        {"render scene.json -o x.png --device 99999999999", "--device: got \"99999999999\""},
        {"render scene.json -o x.png --device one", "--device: got \"one\""},
        {"render scene.json -o x.png --device 4096", "--device: got \"4096\", expected a device number from 0 to"},
        {"render scene.json -o x.png --set image..width=3", "--set: override key"},
        {"render scene.json -o x.tif", "-o: got \"x.tif\""},
        {"render scene.json -o x.png --size 0x4", "--size: got \"0x4\""},
        {"render scene.json -o x.png --mode flat", "--mode: got \"flat\""},
        {"render scene.json -o x.png --precision half", "--precision: got \"half\""},
        {"render scene.json -o x.png --max-memory lots", "--max-memory: got \"lots\""},
        {"render scene.json -o x.png --set image.width", "--set: got \"image.width\""},
        {"shade g.exr scene.json -o x.png --compression tiny", "--compression"},
        {"batch jobs.json -o out --progress loud", "--progress: got \"loud\""},
        {"batch jobs.json -o out --device -2", "--device: got \"-2\""},
        {"batch jobs.json -o out --status --shard 0/3", "clshade batch --help"},
    };
    for (const auto& [args, expected] : cases) {
        const test::CliStreams r = test::clshade_streams(work, args);
        EXPECT_EQ(r.code, 2) << args << "\n" << r.err;
        EXPECT_EQ(r.err.rfind("clshade: error: ", 0), 0u) << args << "\n" << r.err;
        EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << args << "\n" << r.err;
        EXPECT_NE(r.err.find(expected), std::string::npos) << args << "\n" << r.err;
        EXPECT_NE(r.err.find("--help"), std::string::npos) << args << "\n" << r.err;
        EXPECT_TRUE(r.out.empty()) << args << "\n" << r.out;
    }
    EXPECT_FALSE(fs::exists(work / "x.png"));
    EXPECT_FALSE(fs::exists(work / "out"));
}

TEST(CliGrammar, HelpExitsZero)
{
    const fs::path work = grammar_work();
    for (const char* args : {"--help", "render --help", "shade --help", "batch --help"}) {
        const test::CliStreams r = test::clshade_streams(work, args);
        EXPECT_EQ(r.code, 0) << args << r.err;
        EXPECT_NE(r.out.find("--version"), std::string::npos) << args << r.out;
    }
}

// The version comes from CMakeLists.txt's project(), the description from git itself.
TEST(CliGrammar, VersionOnEverySubcommand)
{
    const std::string cmake = test::read_file(test::source_dir() / "CMakeLists.txt");
    std::smatch m;
    ASSERT_TRUE(std::regex_search(cmake, m, std::regex(R"(project\(clshade VERSION ([0-9.]+))")));
    const fs::path work = grammar_work();
    for (const char* args : {"--version", "render --version", "shade --version", "info --version",
                             "batch --version", "render scene.json -o x.png --version"}) {
        const test::CliStreams r = test::clshade_streams(work, args);
        EXPECT_EQ(r.code, 0) << args << r.err;
        EXPECT_EQ(r.out.rfind("clshade " + m[1].str() + " (", 0), 0u) << args << "\n" << r.out;
        // The description is git's: a commit of this repository (with -dirty for local
        // changes), or the words for a tree outside git.
        std::smatch d;
        ASSERT_TRUE(std::regex_search(r.out, d, std::regex(R"(^clshade [0-9.]+ \((.*?)(-dirty)?\)\n)"))) << r.out;
        const std::string described = d[1].str();
        if (described != "not a git checkout") {
            // "abc1234", or "v1.0-3-gabc1234" under a tag: the commit is after "-g".
            const size_t g = described.rfind("-g");
            const std::string commit = g == std::string::npos ? described : described.substr(g + 2);
            EXPECT_EQ(test::run_command("git -C '" + test::source_dir().string() + "' cat-file -e '" + commit +
                                        "^{commit}'"),
                      0)
                << described << " is not a commit of " << test::source_dir();
        }
        EXPECT_NE(r.out.find("OpenCL platform: Portable Computing Language, OpenCL "), std::string::npos) << r.out;
    }
    EXPECT_FALSE(fs::exists(work / "x.png"));
}

TEST(CliGrammar, SetChangesOneSceneFieldOfRenderAndShade)
{
    const fs::path work = grammar_work();
    test::CliStreams r = test::clshade_streams(
        work, "render scene.json -o x.png --set image.width=20 -D /image/height=10 --set shading.mode=vertex "
              "--stats s.json");
    ASSERT_EQ(r.code, 0) << r.err;
    const test::Rgba8Pixels image = test::read_rgba8(work / "x.png");
    EXPECT_EQ(image.width, 20);
    EXPECT_EQ(image.height, 10);
    EXPECT_EQ(test::read_json(work / "s.json")["mode"], "vertex");
    // Applied in the order given: the last value of a key wins, and a later key sees what an
    // earlier one set (here an unknown field of the light just given).
    r = test::clshade_streams(work, "render scene.json -o x.png -D image.width=10 -D image.width=12 -D image.height=4");
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_EQ(test::read_rgba8(work / "x.png").width, 12);
    r = test::clshade_streams(work, "render scene.json -o y.png -D 'lights=[{\"position\": [0, 0, 1, 0]}]' "
                                    "-D /lights/0/glow=1");
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.err.find("lights[0].glow: unknown key"), std::string::npos) << r.err;
    // A value of the wrong kind is reported as the scene's field, naming --set.
    r = test::clshade_streams(work, "render scene.json -o y.png --set image.width=wide");
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.err.find("scene.json (with --set): image.width: got \"wide\", expected a whole number"),
              std::string::npos)
        << r.err;
    EXPECT_FALSE(fs::exists(work / "y.png"));
    // shade: a scene of materials only (no objects), with a material's colour set to red.
    ASSERT_EQ(test::clshade_streams(work, "render scene.json -o x.png --gbuffer-out g.exr").code, 0);
    test::write_file(work / "lit.json", R"({"lights": [{"position": [0, 0, 1, 0], "ambient": [1, 1, 1]}],
        "materials": [{"name": "m", "Ka": [1, 1, 1], "Kd": [0, 0, 0], "Ks": [0, 0, 0]}]})");
    r = test::clshade_streams(work, "shade g.exr lit.json -o red.png --set 'materials.0.Ka=[1,0,0]'");
    ASSERT_EQ(r.code, 0) << r.err;
    const test::Rgba8Pixels red = test::read_rgba8(work / "red.png");
    const test::Rgba8Pixels plain = test::read_rgba8(work / "x.png");
    size_t covered = 0;
    ASSERT_EQ(red.data.size(), plain.data.size());
    for (size_t i = 0; i < red.data.size(); i += 4)
        if (plain.data[i + 3] == 255) { // covered: ambient only, Ka * La = (1, 0, 0)
            ++covered;
            EXPECT_EQ(red.data[i], 255);
            EXPECT_EQ(red.data[i + 1], 0);
            EXPECT_EQ(red.data[i + 2], 0);
        }
    EXPECT_GT(covered, 50u);
}

TEST(CliGrammar, VerboseNamesTheStagesAndACompile)
{
    const fs::path work = grammar_work();
    // A program cache of its own: the kernel is not in it, so clshade builds it from source.
    const std::string env = "CLSHADE_CACHE_DIR='" + (work.parent_path() / "cache").string() + "'";
    test::CliStreams r = test::clshade_streams(work, "render scene.json -o x.png --verbose", env);
    ASSERT_EQ(r.code, 0) << r.err;
    for (const char* line : {"clshade: textures (", "clshade: rasterization (", "clshade: shading (",
                             "clshade: encoding (", "clshade: compiling kernels/shade_pixels.cl",
                             "clshade: compiled kernels/shade_pixels.cl in "})
        EXPECT_NE(r.err.find(line), std::string::npos) << line << " in\n" << r.err;
    // Not on a terminal and not verbose: nothing on stderr; the program cache now has it.
    r = test::clshade_streams(work, "render scene.json -o x.png", env);
    ASSERT_EQ(r.code, 0);
    EXPECT_EQ(r.err, "");
    r = test::clshade_streams(work, "render scene.json -o x.png --verbose", env);
    EXPECT_EQ(r.err.find("compiling"), std::string::npos) << r.err;
}

// On a terminal (script(1) gives the process one) a render shows its stage in place once
// CLSHADE_PROGRESS_AFTER seconds have passed (0 here, so at once), and says when it compiles
// a kernel (a program cache of its own: the kernel is not in it).
TEST(CliGrammar, ATerminalSeesTheCompileAndTheProgress)
{
    const fs::path work = grammar_work();
    const std::string env = "CLSHADE_PROGRESS_AFTER=0 CLSHADE_CACHE_DIR='" + (work.parent_path() / "cache").string() + "'";
    std::string output;
    const int status = test::run_command("cd '" + work.string() + "' && " + env + " script -qec \"'" +
                                             test::clshade_binary() + "' render scene.json -o x.png\" /dev/null",
                                         &output);
    ASSERT_EQ(status, 0) << output;
    EXPECT_NE(output.find("clshade: compiling kernels/shade_pixels.cl"), std::string::npos) << output;
    EXPECT_TRUE(std::regex_search(output, std::regex("\rclshade: rasterization\\.\\.\\. [0-9]+\\.[0-9] s"))) << output;
    EXPECT_NE(output.find("clshade: 32x24,"), std::string::npos) << output;
    EXPECT_TRUE(fs::exists(work / "x.png"));
}

} // namespace
} // namespace clshade
