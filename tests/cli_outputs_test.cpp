// A run's outputs cannot destroy each other or what they name: two outputs naming one file,
// a path that is a folder, a device or /dev/stdout are refused before any work; a symbolic
// link is written through (its target replaced, the link kept); `--stats -` puts the JSON
// alone on standard output; a refused run leaves nothing behind, not even a temporary.
#include <chrono>
#include <csignal>
#include <set>
#include <thread>

#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tests/test_support.h"

namespace clshade {
namespace {

namespace fs = std::filesystem;

fs::path outputs_work() { return test::tiny_spot_work(); }

std::set<std::string> files_in(const fs::path& dir)
{
    std::set<std::string> names;
    for (const auto& entry : fs::directory_iterator(dir))
        names.insert(entry.path().filename().string());
    return names;
}

// A refused run: exit 2, one line naming `expected`, and the folder as it was.
void expect_refused(const fs::path& work, const std::string& args, const std::string& expected)
{
    const std::set<std::string> before = files_in(work);
    const test::CliStreams r = test::clshade_streams(work, args);
    EXPECT_EQ(r.code, 2) << args << "\n" << r.err;
    EXPECT_NE(r.err.find(expected), std::string::npos) << args << "\n" << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << args << "\n" << r.err;
    EXPECT_EQ(files_in(work), before) << args << ": wrote or left a file";
}

TEST(CliOutputs, TwoOutputsNamingOneFileAreRefusedBeforeAnyWork)
{
    const fs::path work = outputs_work();
    expect_refused(work, "render scene.json -o x.png --stats x.png",
                   "--stats: \"x.png\": -o writes \"x.png\", the same file");
    expect_refused(work, "render scene.json -o x.exr --gbuffer-out x.exr",
                   "--gbuffer-out: \"x.exr\": -o writes \"x.exr\", the same file");
    expect_refused(work, "render scene.json -o x.exr --gbuffer-out ./x.exr", "the same file");
    // Through a link, and into compare mode's own extra outputs.
    fs::create_symlink("x.exr", work / "alias.exr");
    expect_refused(work, "render scene.json -o x.exr --gbuffer-out alias.exr", "the same file");
    // A hard link to an existing file is the same file too.
    test::write_file(work / "old.exr", "old");
    fs::create_hard_link(work / "old.exr", work / "hard.exr");
    expect_refused(work, "render scene.json -o old.exr --gbuffer-out hard.exr", "the same file");
    expect_refused(work, "render scene.json -o c.png --mode compare --stats c.diff.png",
                   "--stats: \"c.diff.png\": -o (compare mode's difference image) writes \"c.diff.png\"");
}

TEST(CliOutputs, PathsThatAreNotRegularFilesAreRefused)
{
    const fs::path work = outputs_work();
    fs::create_directory(work / "folder.png");
    expect_refused(work, "render scene.json -o folder.png", "-o: \"folder.png\": is a folder, expected a regular file");
    expect_refused(work, "render scene.json -o x.png --stats .", "is a folder");
    expect_refused(work, "render scene.json -o x.png --stats /dev/null", "is a character device");
    // /dev/stdout and /dev/fd/1: links into /proc, descriptors rather than files to replace.
    expect_refused(work, "render scene.json -o x.png --stats /dev/stdout", "`--stats -` writes to the standard output");
    EXPECT_TRUE(fs::is_symlink("/dev/stdout"));
    expect_refused(work, "render scene.json -o x.png --stats /dev/fd/1", "is under /proc");
    // A folder that no process may create files in, whoever runs the test.
    expect_refused(work, "render scene.json -o x.png --stats /proc/clshade-stats.json", "is under /proc");
    expect_refused(work, "render scene.json -o x.png --stats missing/s.json", "the folder \"missing\" does not exist");
}

TEST(CliOutputs, ALinkIsWrittenThroughAndKept)
{
    const fs::path work = outputs_work();
    fs::create_directory(work / "real");
    fs::create_symlink("real/image.png", work / "link.png");       // dangling until written
    test::write_file(work / "real/stats.json", "old");
    fs::create_symlink("real/stats.json", work / "stats-link.json"); // to an existing file
    const test::CliStreams r =
        test::clshade_streams(work, "render scene.json -o link.png --stats stats-link.json");
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_TRUE(fs::is_symlink(work / "link.png"));
    EXPECT_TRUE(fs::is_symlink(work / "stats-link.json"));
    EXPECT_EQ(fs::read_symlink(work / "link.png"), "real/image.png");
    const test::Rgba8Pixels image = test::read_rgba8(work / "real/image.png");
    EXPECT_EQ(image.width, 32);
    EXPECT_EQ(image.height, 24);
    EXPECT_EQ(test::read_json(work / "real/stats.json")["width"], 32);
    EXPECT_EQ(files_in(work / "real"), (std::set<std::string>{"image.png", "stats.json"})) << "no temporary left";
}

// A relative link's ".." counts from the folder the link is really in, also when that
// folder is reached through a link of its own.
TEST(CliOutputs, ALinkInALinkedFolderIsWrittenWhereItPoints)
{
    const fs::path work = outputs_work();
    fs::create_directories(work / "d/e");
    fs::create_directory_symlink("d/e", work / "de");
    fs::create_symlink("../o.png", work / "d/e/l.png"); // names d/o.png
    const test::CliStreams r = test::clshade_streams(work, "render scene.json -o de/l.png");
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_EQ(test::read_rgba8(work / "d/o.png").width, 32);
    EXPECT_FALSE(fs::exists(work / "o.png"));
    EXPECT_TRUE(fs::is_symlink(work / "d/e/l.png"));
}

// Ctrl-C during a render: exit 130, and the temporaries claimed for its outputs are gone.
TEST(CliOutputs, AnInterruptedRenderLeavesNothing)
{
    const fs::path work = outputs_work();
    const std::string command = "cd '" + work.string() + "' && exec '" + test::clshade_binary() +
                                "' render scene.json --size 4096x4096 --reference -o big.png --gbuffer-out g.exr "
                                "--stats s.json >/dev/null 2>&1";
    const pid_t pid = fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
        execl("/bin/sh", "sh", "-c", command.c_str(), static_cast<char*>(nullptr));
        _exit(127);
    }
    // The outputs are claimed (three temporaries) before the render starts.
    for (int i = 0; i < 2000 && files_in(work).size() < 4; ++i)
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
    EXPECT_EQ(files_in(work).size(), 4u);
    kill(pid, SIGINT);
    int status = 0;
    ASSERT_EQ(waitpid(pid, &status, 0), pid);
    ASSERT_TRUE(WIFEXITED(status)) << "killed by signal " << WTERMSIG(status);
    EXPECT_EQ(WEXITSTATUS(status), 130);
    EXPECT_EQ(files_in(work), (std::set<std::string>{"scene.json"}));
}

TEST(CliOutputs, StatsDashIsTheJsonAloneOnStandardOutput)
{
    const fs::path work = outputs_work();
    const auto start = std::chrono::steady_clock::now();
    const test::CliStreams r = test::clshade_streams(work, "render scene.json -o x.png --stats -");
    const double wall_ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    ASSERT_EQ(r.code, 0) << r.err;
    const nlohmann::json j = nlohmann::json::parse(r.out); // throws unless stdout is only JSON
    EXPECT_EQ(j["width"], 32);
    EXPECT_NE(r.err.find("clshade: 32x24,"), std::string::npos) << "the summary goes to stderr: " << r.err;
    EXPECT_EQ(files_in(work), (std::set<std::string>{"scene.json", "x.png"})) << "no file named -";
    // total_ms: the process's wall time until its image was written, so no stage outlasts it
    // and the test's own clock around the process bounds it.
    const double total = j["total_ms"];
    EXPECT_GE(total, j["render_ms"].get<double>());
    EXPECT_GE(total, j["kernel_build_ms"].get<double>());
    for (const auto& [stage, ms] : j["stages"].items())
        EXPECT_GE(total, ms.get<double>()) << stage;
    EXPECT_LE(total, wall_ms);
}

TEST(CliOutputs, ShadeWritesThroughTheSameRules)
{
    const fs::path work = outputs_work();
    ASSERT_EQ(test::clshade_streams(work, "render scene.json -o x.png --gbuffer-out g.exr").code, 0);
    expect_refused(work, "shade g.exr scene.json -o y.png --stats y.png", "the same file");
    expect_refused(work, "shade g.exr scene.json -o y.png --stats /dev/stdout", "--stats -");
    const test::CliStreams r = test::clshade_streams(work, "shade g.exr scene.json -o y.png --stats -");
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_EQ(nlohmann::json::parse(r.out)["width"], 32);
}

} // namespace
} // namespace clshade
