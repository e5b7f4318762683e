// Inputs the fuzzers (fuzz/) found to crash, hang or allocate without bound, kept as
// regression tests, and the size claims they taught us to check: every file under
// tests/data/fuzz/<target>/ goes through what <target> calls and must end in a result or
// an InputError, in a child process, within a time limit.
#include <gtest/gtest.h>

#include <csignal>
#include <cstring>
#include <fstream>
#include <functional>

#include <sys/wait.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include "host/batch/batch.h"
#include "host/common/errors.h"
#include "host/gbuffer/exr_header.h"
#include "host/gbuffer/gbuffer.h"
#include "host/mesh/mesh.h"
#include "host/testing/shapes.h"
#include "host/mesh/mesh_header.h"
#include "host/scene/scene.h"
#include "tests/test_support.h"

namespace clshade {
namespace {

namespace fs = std::filesystem;

constexpr size_t kMaxBytes = size_t(256) << 20; // as the fuzz targets pass (fuzz/fuzz_support.h)

// What each fuzz target does with a file (the fuzz targets write their input to a file
// with the right extension; here the file is copied to one).
void run_target(const std::string& target, const fs::path& input)
{
    const fs::path dir = fs::temp_directory_path() / ("clshade-fuzz-regression-" + std::to_string(getpid()));
    fs::create_directories(dir);
    auto as = [&](const char* ext) {
        const fs::path file = dir / (std::string("input") + ext);
        fs::copy_file(input, file, fs::copy_options::overwrite_existing);
        return file;
    };
    if (target == "fuzz_scene") {
        std::ifstream in(input, std::ios::binary);
        const auto doc = nlohmann::json::parse(in, nullptr, false);
        if (!doc.is_discarded())
            parse_scene(doc, "fuzz.json", "/nonexistent");
    } else if (target == "fuzz_job_file") {
        JobFile jobs = load_job_file(as(".json"));
        for (const BatchJob& job : jobs.jobs)
            parse_scene(apply_overrides(apply_overrides(jobs.scene, jobs.set, "set"), job.set, job.where),
                        "fuzz.json", jobs.base_dir);
    } else if (target.rfind("fuzz_mesh_", 0) == 0) {
        validate_mesh(load_mesh(as(("." + target.substr(10)).c_str()), kMaxBytes), "mesh");
    } else if (target == "fuzz_gbuffer_exr") {
        read_gbuffer_exr(as(".exr"), kMaxBytes);
    } else {
        FAIL() << "no fuzz target " << target;
    }
}

// Runs f in a child process: "ok", "InputError: ...", or what went wrong (a signal, an
// other exception, a hang past `seconds`).
std::string in_child(const std::function<void()>& f, int seconds = 60)
{
    int pipe_fds[2];
    if (pipe(pipe_fds) != 0)
        return "pipe failed";
    const pid_t pid = fork();
    if (pid == 0) {
        close(pipe_fds[0]);
        std::string result = "ok";
        try {
            f();
        } catch (const InputError& e) {
            result = std::string("InputError: ") + e.what();
        } catch (const std::exception& e) {
            result = std::string("other exception: ") + e.what();
        }
        if (write(pipe_fds[1], result.data(), result.size()) < 0)
            _exit(2);
        _exit(0);
    }
    close(pipe_fds[1]);
    int status = 0;
    for (int waited = 0; waitpid(pid, &status, WNOHANG) == 0; ++waited) {
        if (waited >= seconds * 100) {
            kill(pid, SIGKILL);
            waitpid(pid, &status, 0);
            close(pipe_fds[0]);
            return "hung for more than " + std::to_string(seconds) + " s";
        }
        usleep(10000);
    }
    std::string text;
    char buffer[4096];
    ssize_t n;
    while ((n = read(pipe_fds[0], buffer, sizeof buffer)) > 0)
        text.append(buffer, static_cast<size_t>(n));
    close(pipe_fds[0]);
    if (WIFSIGNALED(status))
        return std::string("killed by signal ") + strsignal(WTERMSIG(status));
    return text;
}

bool ended_well(const std::string& result)
{
    return result == "ok" || result.rfind("InputError: ", 0) == 0;
}

TEST(FuzzRegression, EveryKeptInputEndsInAResultOrAnInputError)
{
    const fs::path root = test::source_dir() / "tests" / "data" / "fuzz";
    ASSERT_TRUE(fs::is_directory(root)) << root;
    int files = 0;
    for (const auto& target_dir : fs::directory_iterator(root)) {
        if (!target_dir.is_directory())
            continue;
        const std::string target = target_dir.path().filename().string();
        for (const auto& entry : fs::directory_iterator(target_dir.path())) {
            const std::string result = in_child([&] { run_target(target, entry.path()); });
            EXPECT_TRUE(ended_well(result)) << target << " " << entry.path().filename() << ": " << result;
            ++files;
        }
    }
    EXPECT_GE(files, 3);
}

// The checks before the loaders must not refuse valid files: the seed corpora are valid
// meshes and G-buffers of every flavour the fuzzers start from (ASCII, binary, big-endian,
// normals, colours, texture coordinates, tiled and half-float EXR).
TEST(FuzzRegression, ValidSeedFilesStillLoad)
{
    const fs::path root = test::source_dir() / "fuzz" / "corpus";
    int files = 0;
    for (const char* target : {"fuzz_mesh_obj", "fuzz_mesh_ply", "fuzz_mesh_off", "fuzz_mesh_stl", "fuzz_gbuffer_exr"})
        for (const auto& entry : fs::directory_iterator(root / target)) {
            EXPECT_EQ(in_child([&] { run_target(target, entry.path()); }), "ok") << target << " " << entry.path();
            ++files;
        }
    EXPECT_GE(files, 15);
}

// A PLY header that claims a billion faces in a file of a few bytes.
TEST(FuzzRegression, PlyHeaderClaimingMoreThanTheFileHoldsIsRefusedBeforeReading)
{
    const fs::path file = test::write_file(test::temp_dir() / "big.ply",
                                           "ply\nformat ascii 1.0\nelement vertex 1000000000\nproperty float x\n"
                                           "property float y\nproperty float z\nelement face 1000000000\n"
                                           "property list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n"
                                           "0 1 0\n3 0 1 2\n");
    const std::string result = in_child([&] { load_mesh(file); });
    EXPECT_NE(result.find("PLY header claims 1000000000 vertices and 1000000000 faces"), std::string::npos) << result;
    const std::string binary = in_child([&] {
        std::string text = "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\n"
                           "property float y\nproperty float z\nelement face 4000000000\n"
                           "property list uchar int vertex_indices\nend_header\n";
        text.append(36 + 13, '\0');
        load_mesh(test::write_file(test::temp_dir() / "big_binary.ply", text));
    });
    EXPECT_NE(binary.find("faces, which need at least"), std::string::npos) << binary;
}

TEST(FuzzRegression, PlyHeadersThatOpenMeshWouldLoopOnAreRefused)
{
    const fs::path dir = test::temp_dir();
    for (const char* header : {"ply\nformat ascii x.0\nelement vertex 3\nend_header\n",          // version
                               "ply\nformat ascii 1.0\nelement vertex 99999999999\nend_header\n", // count > 2^32
                               "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n",     // no end_header
                               "ply\nformat ascii 1.0\nproperty float x\nend_header\n"}) {        // no element
        const std::string result = in_child([&] { load_mesh(test::write_file(dir / "h.ply", header)); }, 30);
        EXPECT_NE(result.find("InputError: "), std::string::npos) << header << ": " << result;
    }
}

TEST(FuzzRegression, OffCountsAndBinaryFacesBeyondTheFileAreRefused)
{
    const fs::path dir = test::temp_dir();
    std::string result = in_child([&] {
        load_mesh(test::write_file(dir / "a.off", "OFF\n1000000000 1000000000 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n"));
    });
    EXPECT_NE(result.find("OFF header claims 1000000000 vertices"), std::string::npos) << result;
    // Binary OFF: 3 vertices, 1 face that claims 2^32 - 1 vertices.
    std::string text = "OFF BINARY\n";
    auto u32 = [&](uint32_t v) { text.append(reinterpret_cast<const char*>(&v), 4); };
    u32(3), u32(1), u32(0);
    for (int i = 0; i < 9; ++i)
        u32(0);
    u32(0xFFFFFFFFu);
    result = in_child([&] { load_mesh(test::write_file(dir / "b.off", text)); });
    EXPECT_NE(result.find("face 0 claims 4294967295 vertices"), std::string::npos) << result;
}

TEST(FuzzRegression, MeshesEstimatedAboveTheMemoryLimitAreRefused)
{
    const fs::path file = write_obj(make_uv_sphere(16, 32), test::temp_dir() / "sphere.obj");
    const MeshFileClaim claim = inspect_mesh_header(file);
    EXPECT_FALSE(claim.counted);
    EXPECT_EQ(claim.estimated_bytes, claim.file_bytes * kMeshBytesPerFileByte);
    const std::string result = in_child([&] { load_mesh(file, claim.estimated_bytes - 1); });
    EXPECT_NE(result.find("more than the memory limit"), std::string::npos) << result;
    EXPECT_NE(result.find("--max-memory"), std::string::npos) << result;
    EXPECT_EQ(in_child([&] { load_mesh(file, claim.estimated_bytes); }), "ok");
}

// The smallest OpenEXR header: magic, version 2, the given attributes, the end null.
std::string exr_file(const std::vector<std::tuple<std::string, std::string, std::string>>& attributes,
                     size_t trailing = 0)
{
    std::string s("\x76\x2f\x31\x01\x02\0\0\0", 8);
    for (const auto& [name, type, value] : attributes) {
        s += name + '\0' + type + '\0';
        const int32_t size = static_cast<int32_t>(value.size());
        s.append(reinterpret_cast<const char*>(&size), 4);
        s += value;
    }
    s += '\0';
    s.append(trailing, '\0');
    return s;
}

std::string box(int32_t x0, int32_t y0, int32_t x1, int32_t y1)
{
    int32_t v[4] = {x0, y0, x1, y1};
    return std::string(reinterpret_cast<const char*>(v), 16);
}

TEST(FuzzRegression, ExrHeadersClaimingMoreThanTheFileAreRefusedBeforeOpenExrAllocates)
{
    const fs::path dir = test::temp_dir();
    // An attribute that states 1.7 GB (what the fuzzer found: OpenEXR allocated it).
    std::string big = exr_file({{"dataWindow", "box2i", box(0, 0, 3, 3)}});
    big.insert(big.size() - 1, std::string("junk\0opaque\0", 12) + std::string("\x45\x3f\x69\x66", 4));
    test::write_file(dir / "attribute.exr", big);
    std::string result = in_child([&] { read_gbuffer_exr(dir / "attribute.exr", kMaxBytes); });
    EXPECT_NE(result.find("attribute \"junk\" (opaque) claims 1718173509 bytes"), std::string::npos) << result;

    // A data window of 2^31 rows: the offset table alone would be 16 GiB.
    test::write_file(dir / "window.exr", exr_file({{"dataWindow", "box2i", box(0, 0, 3, 2147483000)}}));
    result = in_child([&] { read_gbuffer_exr(dir / "window.exr", kMaxBytes); });
    EXPECT_NE(result.find("expected 1 to 32768 pixels a side"), std::string::npos) << result;

    // 4096 rows of 1-line chunks need 32 KiB of offsets; the file has 64 bytes after the header.
    test::write_file(dir / "offsets.exr", exr_file({{"dataWindow", "box2i", box(0, 0, 3, 4095)}}, 64));
    result = in_child([&] { read_gbuffer_exr(dir / "offsets.exr", kMaxBytes); });
    EXPECT_NE(result.find("implies 4096 chunks"), std::string::npos) << result;
}

TEST(FuzzRegression, ExrHeaderOfARealGBufferIsReadAsWritten)
{
    GBuffer g;
    g.allocate(37, 5, false, kMaxBytes);
    const fs::path file = test::temp_dir() / "g.exr";
    write_gbuffer_exr(g, file);
    const ExrClaim claim = inspect_exr_header(file, 32768);
    EXPECT_EQ(claim.parts, 1);
    EXPECT_EQ(claim.width, 37);
    EXPECT_EQ(claim.height, 5);
    EXPECT_EQ(claim.channels, 10);
    EXPECT_FALSE(claim.tiled);
}

} // namespace
} // namespace clshade
