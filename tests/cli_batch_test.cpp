// `clshade batch` end to end: G-buffer reuse counted in the manifest, resume after
// SIGKILL, failures that leave the other jobs done, shards, SIGINT, stdin jobs, limits.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <fstream>
#include <map>
#include <set>
#include <thread>

#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include "host/image/image.h"
#include "tests/test_support.h"

namespace clshade {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

// A base scene of `mesh` (96x64 unless told), one point light, one material.
json base_scene(const std::string& mesh, int width = 96, int height = 64)
{
    return json::parse(R"({
        "image": {"width": 96, "height": 64, "background": [0, 0, 0, 1]},
        "camera": {"eye": [0, 0, 3], "target": [0, 0, 0], "up": [0, 1, 0], "fovy_deg": 45},
        "lights": [{"position": [2, 2, 2, 1], "ambient": [0.1, 0.1, 0.1, 0], "attenuation": [1, 0, 0]}],
        "materials": [{"name": "clay", "Kd": [0.8, 0.5, 0.3, 0], "shininess": 32}],
        "objects": [{"mesh": "MESH", "material": "clay"}]
    })")
        .patch(json::array({{{"op", "replace"}, {"path", "/objects/0/mesh"}, {"value", mesh}},
                            {{"op", "replace"}, {"path", "/image/width"}, {"value", width}},
                            {{"op", "replace"}, {"path", "/image/height"}, {"value", height}}}));
}

// A folder with sphere.obj, base.json and JOBS written from `jobs`.
struct BatchDir {
    fs::path dir, jobs, out;
};

BatchDir make_batch(const json& scene, const json& jobs, const json& set = json::object())
{
    BatchDir b;
    b.dir = test::temp_dir();
    write_obj(make_uv_sphere(16, 32), b.dir / "sphere.obj");
    test::write_file(b.dir / "base.json", scene.dump(2));
    json file = {{"scene", "base.json"}, {"jobs", jobs}};
    if (!set.empty())
        file["set"] = set;
    b.jobs = test::write_file(b.dir / "jobs.json", file.dump(2));
    b.out = b.dir / "out";
    return b;
}

std::string batch_command(const BatchDir& b, const std::string& extra = "")
{
    return std::string(test::clshade_binary()) + " batch " + b.jobs.string() + " -o " + b.out.string() +
           " " + extra;
}

// Every line of a manifest, parsed; a line that is not JSON fails the test.
std::vector<json> read_rows(const fs::path& manifest)
{
    std::vector<json> rows;
    std::ifstream in(manifest);
    std::string line;
    while (std::getline(in, line)) {
        json row = json::parse(line, nullptr, false);
        EXPECT_FALSE(row.is_discarded()) << manifest << ": not a JSON line: " << line;
        if (!row.is_discarded())
            rows.push_back(row);
    }
    return rows;
}

size_t count_lines(const fs::path& file)
{
    std::ifstream in(file);
    return static_cast<size_t>(std::count(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>(), '\n'));
}

// Jobs varying the light; each output named after its index.
json light_jobs(int n, const std::string& prefix = "light")
{
    json jobs = json::array();
    for (int i = 0; i < n; ++i) {
        const double a = 6.283185307179586 * i / n;
        jobs.push_back({{"output", prefix + std::to_string(i) + ".png"},
                        {"set", {{"lights.0.position", {3 * std::cos(a), 1.5, 3 * std::sin(a), 1}}}}});
    }
    return jobs;
}

// Starts clshade with `args` in the background (output to /dev/null); returns its pid.
pid_t spawn(const std::vector<std::string>& args)
{
    pid_t pid = fork();
    if (pid == 0) {
        int null = open("/dev/null", O_WRONLY);
        dup2(null, STDOUT_FILENO);
        dup2(null, STDERR_FILENO);
        std::vector<char*> argv;
        for (const auto& a : args)
            argv.push_back(const_cast<char*>(a.c_str()));
        argv.push_back(nullptr);
        execv(argv[0], argv.data());
        _exit(127);
    }
    return pid;
}

// Waits until `file` has at least `lines` lines or the process ended; true if it did.
bool wait_for_lines(const fs::path& file, size_t lines, pid_t pid)
{
    for (int i = 0; i < 6000; ++i) {
        if (count_lines(file) >= lines)
            return true;
        int status = 0;
        if (waitpid(pid, &status, WNOHANG) == pid)
            return false;
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return false;
}

TEST(BatchCli, TwentyFourJobsOverTwoGeometriesRasterizeEachGeometryOnce)
{
    // Interleaved: even jobs look from the front, odd jobs from the side (a second
    // geometry), each with its own light; two also change the material.
    json jobs = light_jobs(24);
    for (int i = 1; i < 24; i += 2)
        jobs[i]["set"]["camera.eye"] = {3, 0, 0.5};
    jobs[4]["set"]["/materials/0/Kd"] = {0.1, 0.9, 0.2, 0};
    jobs[7]["set"]["materials.0.shininess"] = 4;
    BatchDir b = make_batch(base_scene("sphere.obj"), jobs);
    std::string output;
    ASSERT_EQ(test::run_command(batch_command(b), &output), 0) << output;

    std::vector<json> rows = read_rows(b.out / "manifest.jsonl");
    ASSERT_EQ(rows.size(), 24u);
    std::map<std::string, int> rasterized_per_geometry, jobs_per_geometry;
    std::set<size_t> seen;
    for (const json& row : rows) {
        EXPECT_EQ(row["status"], "done") << row.dump();
        EXPECT_TRUE(seen.insert(row["job"].get<size_t>()).second) << "listed twice: " << row.dump();
        jobs_per_geometry[row["geometry"]]++;
        if (row["gbuffer"] == "rasterized")
            rasterized_per_geometry[row["geometry"]]++;
        else
            EXPECT_EQ(row["gbuffer"], "reused");
        Image image = read_image_float(b.out / row["output"].get<std::string>());
        EXPECT_EQ(image.width, 96);
        EXPECT_EQ(image.height, 64);
    }
    ASSERT_EQ(jobs_per_geometry.size(), 2u);
    for (const auto& [geometry, count] : jobs_per_geometry) {
        EXPECT_EQ(count, 12) << geometry;
        EXPECT_EQ(rasterized_per_geometry[geometry], 1) << geometry << " was rasterized more than once";
    }

    // A reused G-buffer gives exactly the image `clshade render` gives for that job.
    json scene = base_scene(b.dir / "sphere.obj");
    scene["camera"]["eye"] = {3, 0, 0.5};
    scene["lights"][0]["position"] = jobs[7]["set"]["lights.0.position"];
    scene["materials"][0]["shininess"] = 4;
    test::write_file(b.dir / "job7.json", scene.dump());
    ASSERT_EQ(test::run_command(std::string(test::clshade_binary()) + " render " + (b.dir / "job7.json").string() +
                                    " -o " + (b.dir / "job7.png").string(),
                                &output),
              0)
        << output;
    Image single = read_image_float(b.dir / "job7.png");
    Image batched = read_image_float(b.out / "light7.png");
    ASSERT_EQ(single.width, batched.width);
    size_t differing = 0;
    for (int y = 0; y < single.height; ++y)
        for (int x = 0; x < single.width; ++x) {
            size_t i = single.index(x, y), j = batched.index(x, y);
            differing += single.r[i] != batched.r[j] || single.g[i] != batched.g[j] || single.b[i] != batched.b[j];
        }
    EXPECT_EQ(differing, 0u) << "the batch's reused G-buffer shades differently from a single render";
}

TEST(BatchCli, FailingJobsInTheMiddleLeaveTheOthersDone)
{
    json jobs = light_jobs(6);
    jobs[2]["set"]["lights.0.attenuation"] = {0, 0, 0};    // invalid scene value
    jobs[3]["set"]["objects.0.mesh"] = "missing.obj";       // mesh that does not exist
    jobs[4]["set"]["lights.7.position"] = {0, 0, 0, 1};     // index out of range
    BatchDir b = make_batch(base_scene("sphere.obj"), jobs);
    std::string output;
    EXPECT_EQ(test::run_command(batch_command(b), &output), 2) << output;

    std::vector<json> rows = read_rows(b.out / "manifest.jsonl");
    ASSERT_EQ(rows.size(), 6u);
    std::map<size_t, json> by_job;
    for (const json& row : rows)
        by_job[row["job"].get<size_t>()] = row;
    for (size_t i : {0u, 1u, 5u}) {
        EXPECT_EQ(by_job[i]["status"], "done") << by_job[i].dump();
        EXPECT_TRUE(fs::exists(b.out / by_job[i]["output"].get<std::string>()));
    }
    for (size_t i : {2u, 3u, 4u}) {
        EXPECT_EQ(by_job[i]["status"], "failed");
        EXPECT_FALSE(fs::exists(b.out / by_job[i]["output"].get<std::string>()));
    }
    EXPECT_NE(by_job[2]["error"].get<std::string>().find("jobs[2]: lights[0].attenuation: got [0,0,0]"),
              std::string::npos)
        << by_job[2]["error"];
    EXPECT_NE(by_job[3]["error"].get<std::string>().find("missing.obj"), std::string::npos) << by_job[3]["error"];
    EXPECT_NE(by_job[4]["error"].get<std::string>().find("\"lights.7.position\": lights has 1 element"),
              std::string::npos)
        << by_job[4]["error"];
    EXPECT_NE(output.find("3 done, 0 already done, 3 failed"), std::string::npos) << output;
}

TEST(BatchCli, KilledMidwayThenRerunFinishesWithEveryOutputWholeAndEveryJobListedOnce)
{
    const int n = 120;
    BatchDir b = make_batch(base_scene("sphere.obj", 256, 192), light_jobs(n));
    const fs::path manifest = b.out / "manifest.jsonl";
    pid_t pid = spawn({test::clshade_binary(), "batch", b.jobs.string(), "-o", b.out.string()});
    ASSERT_GT(pid, 0);
    const bool midway = wait_for_lines(manifest, 10, pid);
    kill(pid, SIGKILL);
    int status = 0;
    waitpid(pid, &status, 0);
    const size_t rows_at_kill = count_lines(manifest);
    ASSERT_TRUE(midway) << "the batch ended before it had written 10 rows";
    EXPECT_LT(rows_at_kill, static_cast<size_t>(n)) << "the batch finished before it was killed";
    std::map<size_t, std::string> done_before; // the whole rows the killed run left
    for (const json& row : read_rows(manifest))
        done_before[row["job"].get<size_t>()] = row.dump();

    std::string output;
    ASSERT_EQ(test::run_command(batch_command(b), &output), 0) << output;
    std::vector<json> rows = read_rows(manifest);
    ASSERT_EQ(rows.size(), static_cast<size_t>(n));
    std::set<size_t> seen;
    size_t kept = 0;
    for (const json& row : rows) {
        const size_t job = row["job"].get<size_t>();
        EXPECT_TRUE(seen.insert(job).second) << "job " << job << " listed twice";
        EXPECT_EQ(row["status"], "done");
        // The jobs done before the kill were not rendered again: their rows are unchanged.
        if (done_before.count(job) && done_before[job] == row.dump())
            ++kept;
        Image image = read_image_float(b.out / row["output"].get<std::string>());
        EXPECT_EQ(image.width, 256);
        EXPECT_EQ(image.height, 192);
    }
    EXPECT_EQ(kept, done_before.size());
    for (const auto& entry : fs::recursive_directory_iterator(b.out)) {
        EXPECT_EQ(entry.path().filename().string().find(".tmp-"), std::string::npos)
            << "left behind: " << entry.path();
    }
}

TEST(BatchCli, ShardsTogetherCoverEveryJobExactlyOnce)
{
    const int n = 10;
    BatchDir b = make_batch(base_scene("sphere.obj"), light_jobs(n));
    std::map<size_t, int> times_run;
    for (int shard = 0; shard < 3; ++shard) {
        std::string output;
        ASSERT_EQ(test::run_command(batch_command(b, "--shard " + std::to_string(shard) + "/3"), &output), 0)
            << output;
        const fs::path manifest = b.out / ("manifest-" + std::to_string(shard) + "-of-3.jsonl");
        for (const json& row : read_rows(manifest)) {
            const size_t job = row["job"].get<size_t>();
            EXPECT_EQ(job % 3, static_cast<size_t>(shard)) << "shard " << shard << " ran job " << job;
            EXPECT_EQ(row["status"], "done");
            times_run[job]++;
        }
    }
    ASSERT_EQ(times_run.size(), static_cast<size_t>(n));
    for (const auto& [job, times] : times_run)
        EXPECT_EQ(times, 1) << "job " << job;
    std::string output;
    EXPECT_EQ(test::run_command(batch_command(b, "--shard 3/3"), &output), 2) << output;
    EXPECT_NE(output.find("--shard: got \"3/3\", expected I/N with 0 <= I < N"), std::string::npos) << output;
}

TEST(BatchCli, RerunSkipsJobsWhoseParametersAndOutputMatchAndRedoesTheOthers)
{
    BatchDir b = make_batch(base_scene("sphere.obj"), light_jobs(4));
    std::string output;
    ASSERT_EQ(test::run_command(batch_command(b), &output), 0) << output;
    ASSERT_EQ(test::run_command(batch_command(b), &output), 0) << output;
    EXPECT_NE(output.find("0 done, 4 already done"), std::string::npos) << output;

    // Changed parameters of job 1, a deleted output of job 2, a truncated output of job 3.
    json file = json::parse(std::ifstream(b.jobs));
    file["jobs"][1]["set"]["materials.0.Kd"] = {0, 0, 1, 0};
    test::write_file(b.jobs, file.dump());
    fs::remove(b.out / "light2.png");
    fs::resize_file(b.out / "light3.png", 100);
    ASSERT_EQ(test::run_command(batch_command(b), &output), 0) << output;
    EXPECT_NE(output.find("3 done, 1 already done"), std::string::npos) << output;
    EXPECT_EQ(read_rows(b.out / "manifest.jsonl").size(), 4u);
    // --reference adds figures: the jobs without them rerun, keeping their hash; with the
    // figures there, a rerun with or without --reference skips every job.
    std::map<int, std::string> hash_before; // rows are in the order the jobs finished
    for (const json& row : read_rows(b.out / "manifest.jsonl"))
        hash_before[row["job"].get<int>()] = row["hash"];
    ASSERT_EQ(test::run_command(batch_command(b, "--reference"), &output), 0) << output;
    EXPECT_NE(output.find("4 done, 0 already done"), std::string::npos) << output;
    const std::vector<json> after = read_rows(b.out / "manifest.jsonl");
    ASSERT_EQ(after.size(), hash_before.size());
    for (const json& row : after) {
        ASSERT_TRUE(row.contains("reference")) << row.dump();
        EXPECT_LT(row["reference"]["max_abs"].get<double>(), 1e-4) << row.dump();
        EXPECT_EQ(row["hash"], hash_before[row["job"].get<int>()]) << "--reference changed the identity of " << row.dump();
    }
    ASSERT_EQ(test::run_command(batch_command(b, "--reference"), &output), 0) << output;
    EXPECT_NE(output.find("0 done, 4 already done"), std::string::npos) << output;
    ASSERT_EQ(test::run_command(batch_command(b), &output), 0) << output;
    EXPECT_NE(output.find("0 done, 4 already done"), std::string::npos) << output;
}

// A job's identity covers the files its image is made of beyond the scene and the meshes:
// a texture that was missing (a warning) and appears, or an edited MTL file, reruns it.
TEST(BatchCli, ATextureThatAppearsOrAnEditedMtlRerunsTheJob)
{
    BatchDir b;
    b.dir = test::temp_dir();
    test::write_file(b.dir / "quad.obj", "mtllib quad.mtl\nusemtl brick\n" + test::read_file(test::source_dir() / "tests/data/quad.obj"));
    test::write_file(b.dir / "quad.mtl", "newmtl brick\nKd 1 1 1\nmap_Kd tex.png\n");
    const json scene = {{"image", {{"width", 16}, {"height", 12}}},
                        {"camera", {{"eye", {0.5, 0.5, 2}}, {"target", {0.5, 0.5, 0}}, {"up", {0, 1, 0}}}},
                        {"objects", {{{"mesh", "quad.obj"}}}}};
    test::write_file(b.dir / "base.json", scene.dump());
    b.jobs = test::write_file(b.dir / "jobs.json", json({{"scene", "base.json"}, {"jobs", {{{"output", "q.png"}}}}}).dump());
    b.out = b.dir / "out";
    std::string output;
    ASSERT_EQ(test::run_command(batch_command(b), &output), 0) << output;
    EXPECT_NE(output.find("tex.png"), std::string::npos) << "the missing texture is warned: " << output;
    ASSERT_EQ(test::run_command(batch_command(b), &output), 0) << output;
    EXPECT_NE(output.find("0 done, 1 already done"), std::string::npos) << output;
    test::write_png(b.dir / "tex.png", 1, 1, 3, {255, 0, 0});
    ASSERT_EQ(test::run_command(batch_command(b), &output), 0) << output;
    EXPECT_NE(output.find("1 done, 0 already done"), std::string::npos) << "the texture appeared: " << output;
    EXPECT_GT(read_image_float(b.out / "q.png").r[16 * 6 + 8], 0.5f);
    EXPECT_LT(read_image_float(b.out / "q.png").g[16 * 6 + 8], 0.5f) << "the red texture is used";
    test::write_file(b.dir / "quad.mtl", "newmtl brick\nKd 0.5 0.5 0.5\nmap_Kd tex.png\n# edited\n");
    ASSERT_EQ(test::run_command(batch_command(b), &output), 0) << output;
    EXPECT_NE(output.find("1 done, 0 already done"), std::string::npos) << "the MTL was edited: " << output;
}

TEST(BatchCli, ACompareJobsExtraImageNamedByAnotherJobIsRefused)
{
    const json jobs = json::array({{{"output", "c.png"}, {"set", {{"shading.mode", "compare"}}}},
                                   {{"output", "c.vertex.png"}}});
    BatchDir b = make_batch(base_scene("sphere.obj", 16, 12), jobs);
    std::string output;
    EXPECT_EQ(test::run_command(batch_command(b), &output), 2) << output;
    EXPECT_NE(output.find("jobs[0]: compare mode writes \"c.vertex.png\" beside \"c.png\", which is the output of "
                          "jobs[1]"),
              std::string::npos)
        << output;
    EXPECT_FALSE(fs::exists(b.out / "c.png"));
}

// A compare-mode job writes its three images, as render does, and its row names them; a
// light appended with "lights.-" to a scene of default lights adds to them.
TEST(BatchCli, CompareJobsWriteTheirThreeImagesAndLightsAppendToTheDefault)
{
    json scene = base_scene("sphere.obj", 40, 30);
    scene.erase("lights");
    const json jobs = json::array({{{"output", "cmp.png"}, {"set", {{"shading.mode", "compare"}}}},
                                   {{"output", "one.png"}},
                                   {{"output", "two.png"},
                                    {"set", {{"lights.-", {{"position", {0, 0, 5, 1}}, {"diffuse", {1, 0, 0}},
                                                          {"specular", {0, 0, 0}}, {"ambient", {0, 0, 0, 0}}}}}}}});
    BatchDir b = make_batch(scene, jobs);
    std::string output;
    ASSERT_EQ(test::run_command(batch_command(b), &output), 0) << output;
    for (const char* file : {"cmp.png", "cmp.vertex.png", "cmp.diff.png"})
        EXPECT_EQ(read_image_float(b.out / file).width, 40) << file;
    bool listed = false;
    for (const json& row : read_rows(b.out / "manifest.jsonl"))
        if (row["output"] == "cmp.png") {
            EXPECT_EQ(row["vertex_output"], "cmp.vertex.png") << row.dump();
            EXPECT_EQ(row["diff_output"], "cmp.diff.png") << row.dump();
            listed = true;
        }
    EXPECT_TRUE(listed);
    // A missing extra image reruns its job.
    fs::remove(b.out / "cmp.diff.png");
    ASSERT_EQ(test::run_command(batch_command(b), &output), 0) << output;
    EXPECT_NE(output.find("1 done, 2 already done"), std::string::npos) << output;
    EXPECT_TRUE(fs::exists(b.out / "cmp.diff.png"));
    // The second light only adds red: green and blue as with the default light alone
    // (within a step of 8 bits: the two-light kernel variant may round otherwise).
    const Image one = read_image_float(b.out / "one.png"), two = read_image_float(b.out / "two.png");
    size_t redder = 0;
    for (size_t i = 0; i < one.r.size(); ++i) {
        EXPECT_NEAR(two.g[i], one.g[i], 1.001 / 255);
        EXPECT_NEAR(two.b[i], one.b[i], 1.001 / 255);
        redder += two.r[i] > one.r[i] + 1.5 / 255;
    }
    EXPECT_GT(redder, 100u);
}

TEST(BatchCli, SigintStopsAfterTheCurrentJobWithAConsistentManifest)
{
    const int n = 120;
    BatchDir b = make_batch(base_scene("sphere.obj", 256, 192), light_jobs(n));
    const fs::path manifest = b.out / "manifest.jsonl";
    pid_t pid = spawn({test::clshade_binary(), "batch", b.jobs.string(), "-o", b.out.string()});
    ASSERT_GT(pid, 0);
    ASSERT_TRUE(wait_for_lines(manifest, 5, pid));
    kill(pid, SIGINT);
    int status = 0;
    waitpid(pid, &status, 0);
    ASSERT_TRUE(WIFEXITED(status));
    const std::vector<json> rows = read_rows(manifest); // every line whole
    EXPECT_LT(rows.size(), static_cast<size_t>(n)) << "the batch finished before the signal";
    EXPECT_EQ(WEXITSTATUS(status), 130);
    for (const json& row : rows) {
        EXPECT_TRUE(fs::exists(b.out / row["output"].get<std::string>()));
    }
    std::string output;
    ASSERT_EQ(test::run_command(batch_command(b), &output), 0) << output;
    EXPECT_EQ(read_rows(manifest).size(), static_cast<size_t>(n));
}

TEST(BatchCli, JobsFromStdinAndInlineScene)
{
    BatchDir b;
    b.dir = test::temp_dir();
    write_obj(make_uv_sphere(8, 16), b.dir / "sphere.obj");
    json file = {{"scene", base_scene("sphere.obj")}, {"set", {{"image.width", 48}, {"image.height", 32}}}};
    b.jobs = test::write_file(b.dir / "jobs.json", file.dump());
    b.out = b.dir / "out";
    test::write_file(b.dir / "stdin.jsonl", "{\"output\": \"a.png\"}\n\n"
                                            "{\"output\": \"deep/b.exr\", \"set\": {\"shading.precision\": \"fast\"}}\n");
    std::string output;
    ASSERT_EQ(test::run_command(batch_command(b, "--jobs-from-stdin < " + (b.dir / "stdin.jsonl").string()), &output), 0)
        << output;
    Image a = read_image_float(b.out / "a.png");
    EXPECT_EQ(a.width, 48);
    EXPECT_EQ(read_image_float(b.out / "deep" / "b.exr").height, 32);
    EXPECT_EQ(read_rows(b.out / "manifest.jsonl").size(), 2u);
}

TEST(BatchCli, BadJobFilesAreRefusedWithTheFieldNamed)
{
    const fs::path dir = test::temp_dir();
    auto error_of = [&](const std::string& text) {
        test::write_file(dir / "jobs.json", text);
        std::string output;
        int rc = test::run_command(std::string(test::clshade_binary()) + " batch " + (dir / "jobs.json").string() +
                                       " -o " + (dir / "out").string(),
                                   &output);
        EXPECT_EQ(rc, 2) << output;
        return output;
    };
    EXPECT_NE(error_of(R"({"jobs": [{"output": "a.png"}]})").find("scene: missing"), std::string::npos);
    EXPECT_NE(error_of(R"({"scene": {}, "jobs": [{"output": "../a.png"}]})").find("jobs[0].output"),
              std::string::npos);
    EXPECT_NE(error_of(R"({"scene": {}, "jobs": [{"output": "a.png"}, {"output": "./a.png"}]})")
                  .find("jobs[1].output: \"a.png\" is already the output of jobs[0]"),
              std::string::npos);
    EXPECT_NE(error_of(R"({"scene": {}, "jobs": [{"output": "a.png", "colour": 1}]})").find("jobs[0].colour: unknown key"),
              std::string::npos);
    EXPECT_NE(error_of(R"({"scene": {}, "jobs": []})").find("jobs: empty"), std::string::npos);
    EXPECT_NE(error_of(R"({"scene": {}, "jobs": [{"output": "a.png", "set": {"a..b": 1}}]})").find("empty field name"),
              std::string::npos);
    EXPECT_NE(error_of("{\"scene\": ").find("malformed JSON"), std::string::npos);
}

TEST(BatchCli, MaxMemoryRefusesLargeJobsAndMeshesBeforeAllocating)
{
    json jobs = light_jobs(2);
    jobs[1]["set"]["image"] = {{"width", 8000}, {"height", 8000}};
    BatchDir b = make_batch(base_scene("sphere.obj"), jobs);
    std::string output;
    EXPECT_EQ(test::run_command(batch_command(b, "--max-memory 64M"), &output), 2) << output;
    std::map<size_t, json> by_job;
    for (const json& row : read_rows(b.out / "manifest.jsonl"))
        by_job[row["job"].get<size_t>()] = row;
    EXPECT_EQ(by_job[0]["status"], "done");
    EXPECT_NE(by_job[1]["error"].get<std::string>().find("--max-memory"), std::string::npos) << by_job[1].dump();

    // A mesh estimated above the limit is refused before it is read (a fresh folder: the
    // limit is not a parameter of the images, so done jobs would be skipped).
    b.out = b.dir / "out-small";
    EXPECT_EQ(test::run_command(batch_command(b, "--max-memory 1M"), &output), 2) << output;
    for (const json& row : read_rows(b.out / "manifest.jsonl")) {
        EXPECT_EQ(row["status"], "failed");
        EXPECT_NE(row["error"].get<std::string>().find("--max-memory"), std::string::npos) << row.dump();
        if (row["job"] == 0) { // its G-buffer fits: the mesh is what is refused
            EXPECT_NE(row["error"].get<std::string>().find("sphere.obj: loading"), std::string::npos) << row.dump();
        }
    }
}

// --status over the shards of a batch: missing shards, then complete, then a second
// sharding of the same folder (every job of it duplicated), a failed job and a lost output.
TEST(BatchCli, StatusListsMissingFailedAndDuplicatedJobsAndExitsZeroOnlyWhenEachRanOnce)
{
    const int n = 10;
    json jobs = light_jobs(n);
    BatchDir b = make_batch(base_scene("sphere.obj"), jobs);
    std::string output;
    for (int shard : {0, 1})
        ASSERT_EQ(test::run_command(batch_command(b, "--shard " + std::to_string(shard) + "/3"), &output), 0)
            << output;
    // Shard 2/3 (jobs 2, 5, 8) never ran.
    EXPECT_EQ(test::run_command(batch_command(b, "--status"), &output), 4) << output;
    EXPECT_NE(output.find("10 jobs: 7 done once, 3 missing, 0 not done, 0 duplicated (2 manifests): INCOMPLETE"),
              std::string::npos)
        << output;
    for (int job : {2, 5, 8})
        EXPECT_NE(output.find("missing jobs[" + std::to_string(job) + "] light" + std::to_string(job) +
                              ".png (shard 2/3)"),
                  std::string::npos)
            << output;
    EXPECT_EQ(output.find("missing jobs[0]"), std::string::npos) << output;

    ASSERT_EQ(test::run_command(batch_command(b, "--shard 2/3"), &output), 0) << output;
    EXPECT_EQ(test::run_command(batch_command(b, "--status"), &output), 0) << output;
    EXPECT_NE(output.find("10 jobs: 10 done once, 0 missing, 0 not done, 0 duplicated (3 manifests): complete"),
              std::string::npos)
        << output;

    // Shard 0/2 of a second sharding reruns jobs 0, 2, 4, 6, 8 into manifest-0-of-2.jsonl.
    ASSERT_EQ(test::run_command(batch_command(b, "--shard 0/2"), &output), 0) << output;
    EXPECT_EQ(test::run_command(batch_command(b, "--status"), &output), 4) << output;
    EXPECT_NE(output.find("10 jobs: 5 done once, 0 missing, 0 not done, 5 duplicated (4 manifests)"),
              std::string::npos)
        << output;
    EXPECT_NE(output.find("duplicated jobs[4] light4.png: 2 rows: manifest-0-of-2.jsonl (done), "
                          "manifest-1-of-3.jsonl (done)"),
              std::string::npos)
        << output;
    fs::remove(b.out / "manifest-0-of-2.jsonl");

    // A lost output, and a job that fails (its mesh is missing) in shard 1/3's rerun.
    fs::remove(b.out / "light3.png");
    jobs[7]["set"]["objects.0.mesh"] = "missing.obj";
    test::write_file(b.jobs, json({{"scene", "base.json"}, {"jobs", jobs}}).dump(2));
    EXPECT_EQ(test::run_command(batch_command(b, "--status"), &output), 4) << output;
    EXPECT_NE(output.find("not done jobs[3] light3.png: manifest-0-of-3.jsonl: its output is not there"),
              std::string::npos)
        << output;
    EXPECT_EQ(test::run_command(batch_command(b, "--shard 1/3"), &output), 2) << output;
    EXPECT_EQ(test::run_command(batch_command(b, "--status"), &output), 4) << output;
    EXPECT_NE(output.find("10 jobs: 8 done once, 0 missing, 2 not done, 0 duplicated"), std::string::npos) << output;
    EXPECT_NE(output.find("not done jobs[7] light7.png: manifest-1-of-3.jsonl: status \"failed\": "),
              std::string::npos)
        << output;
    EXPECT_NE(output.find("missing.obj"), std::string::npos) << output;

    // --shard has no meaning with --status; no output folder: nothing ran; a file: refused.
    EXPECT_EQ(test::run_command(batch_command(b, "--status --shard 0/3"), &output), 2) << output;
    fs::remove_all(b.out);
    EXPECT_EQ(test::run_command(batch_command(b, "--status"), &output), 4) << output;
    EXPECT_NE(output.find("10 jobs: 0 done once, 10 missing, 0 not done, 0 duplicated (no output folder: nothing "
                          "ran): INCOMPLETE"),
              std::string::npos)
        << output;
    test::write_file(b.out, "not a folder");
    EXPECT_EQ(test::run_command(batch_command(b, "--status"), &output), 2) << output;
    EXPECT_NE(output.find("not a folder, expected the output folder of a batch"), std::string::npos) << output;
}

// The environment of a task of `sbatch --array=SPEC` as Slurm 22.05 sets it.
std::string slurm_task(long id, long min, long max, long step, long count)
{
    return "env SLURM_ARRAY_TASK_ID=" + std::to_string(id) + " SLURM_ARRAY_TASK_MIN=" + std::to_string(min) +
           " SLURM_ARRAY_TASK_MAX=" + std::to_string(max) + " SLURM_ARRAY_TASK_STEP=" + std::to_string(step) +
           " SLURM_ARRAY_TASK_COUNT=" + std::to_string(count) + " ";
}

// --array=0-6:2: tasks 0, 2, 4 and 6 are shards 0/4 to 3/4 and together run every job once.
TEST(BatchCli, SlurmShardsOfASteppedArrayRunEveryJobOnce)
{
    const int n = 9;
    BatchDir b = make_batch(base_scene("sphere.obj"), light_jobs(n));
    std::string output;
    for (long id : {0, 2, 4, 6}) {
        ASSERT_EQ(test::run_command(slurm_task(id, 0, 6, 2, 4) + batch_command(b, "--shard slurm"), &output), 0)
            << output;
        const int shard = static_cast<int>(id / 2);
        EXPECT_NE(output.find("in shard " + std::to_string(shard) + "/4 (of 9)"), std::string::npos) << output;
        for (const json& row : read_rows(b.out / ("manifest-" + std::to_string(shard) + "-of-4.jsonl")))
            EXPECT_EQ(row["job"].get<int>() % 4, shard) << row.dump();
    }
    EXPECT_EQ(test::run_command(batch_command(b, "--status"), &output), 0) << output;
    EXPECT_NE(output.find("9 jobs: 9 done once"), std::string::npos) << output;

    // --array=1,5,9: Slurm reports STEP 1, which does not reach MAX 9 in 3 tasks.
    EXPECT_EQ(test::run_command(slurm_task(5, 1, 9, 1, 3) + batch_command(b, "--shard slurm"), &output), 2)
        << output;
    EXPECT_NE(output.find("--shard slurm: the array's task ids are not evenly spaced"), std::string::npos) << output;
    EXPECT_EQ(test::run_command(batch_command(b, "--shard slurm"), &output), 2) << output;
    EXPECT_NE(output.find("SLURM_ARRAY_TASK_ID is not set"), std::string::npos) << output;
}

} // namespace
} // namespace clshade
