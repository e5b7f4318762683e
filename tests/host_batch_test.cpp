// The batch job layer without a device: override keys, applying overrides, job files,
// shards, and the progress line's durations.
#include <gtest/gtest.h>

#include <sstream>

#include <nlohmann/json.hpp>

#include "host/batch/batch.h"
#include "host/common/errors.h"
#include "host/batch/progress.h"
#include "tests/test_support.h"

namespace clshade {
namespace {

using nlohmann::json;
using test::input_error_of;

TEST(BatchOverrides, PointersAndDottedPathsNameTheSameFields)
{
    using Path = std::vector<std::string>;
    EXPECT_EQ(override_path("/lights/0/position"), (Path{"lights", "0", "position"}));
    EXPECT_EQ(override_path("lights.0.position"), (Path{"lights", "0", "position"}));
    EXPECT_EQ(override_path("/a~1b/c~0d"), (Path{"a/b", "c~d"})); // RFC 6901 escapes
    EXPECT_EQ(override_path("/"), (Path{""}));
    EXPECT_NE(input_error_of([] { override_path(""); }).find("expected a JSON pointer"), std::string::npos);
    EXPECT_NE(input_error_of([] { override_path("a..b"); }).find("empty field name"), std::string::npos);
    EXPECT_NE(input_error_of([] { override_path("/a~2"); }).find("\"~\" must be followed by 0 or 1"),
              std::string::npos);
}

TEST(BatchOverrides, SetReplaceAppendCreateAndRemove)
{
    const json scene = json::parse(R"({"lights": [{"position": [1, 2, 3, 1]}], "camera": {"eye": [0, 0, 3]},
                                       "objects": [{"mesh": "a.obj"}]})");
    json out = apply_overrides(scene,
                               {{"lights.0.position", {4, 5, 6, 1}},
                                {"/lights/-", {{"position", {0, 1, 0, 0}}}},
                                {"shading.precision", "fast"}, // creates "shading"
                                {"camera", nullptr},           // removes the camera
                                {"objects.0.material", "clay"}},
                               "test");
    EXPECT_EQ(out["lights"][0]["position"], json({4, 5, 6, 1}));
    ASSERT_EQ(out["lights"].size(), 2u);
    EXPECT_EQ(out["lights"][1]["position"], json({0, 1, 0, 0}));
    EXPECT_EQ(out["shading"]["precision"], "fast");
    EXPECT_FALSE(out.contains("camera"));
    EXPECT_EQ(out["objects"][0]["material"], "clay");
    EXPECT_EQ(scene["lights"].size(), 1u) << "the base document must not change";
    // Appending by index (= length) and removing an element.
    out = apply_overrides(scene, {{"lights.1", {{"position", {0, 0, 1, 0}}}}}, "test");
    EXPECT_EQ(out["lights"].size(), 2u);
    out = apply_overrides(out, {{"lights.0", nullptr}}, "test");
    ASSERT_EQ(out["lights"].size(), 1u);
    EXPECT_EQ(out["lights"][0]["position"], json({0, 0, 1, 0}));
}

TEST(BatchOverrides, ErrorsNameTheKeyAndWhatIsThere)
{
    const json scene = json::parse(R"({"lights": [{"position": [1, 2, 3, 1]}], "objects": [{"mesh": "a.obj"}]})");
    auto error = [&](const json& set) {
        return input_error_of([&] { apply_overrides(scene, set, "jobs.json: jobs[2].set"); });
    };
    EXPECT_EQ(error({{"lights.3.position", {1, 1, 1, 1}}}),
              "jobs.json: jobs[2].set: \"lights.3.position\": lights has 1 element, expected an index "
              "from 0 to 0, got 3");
    EXPECT_NE(error({{"lights.first.position", 1}}).find("lights is an array, expected an index"), std::string::npos);
    EXPECT_NE(error({{"lights.01", 1}}).find("expected an index"), std::string::npos);
    EXPECT_NE(error({{"lights.0.position.x", 1}}).find("lights.0.position is an array, expected an index from 0 to 4"),
              std::string::npos);
    EXPECT_NE(error({{"objects.0.mesh.x", 1}})
                  .find("objects.0.mesh is \"a.obj\", expected an object or an array to set \"x\" in"),
              std::string::npos);
}

TEST(BatchJobFile, ReadsJobsFromTheFileAndFromAStream)
{
    const auto dir = test::temp_dir();
    test::write_file(dir / "scenes" / "base.json", R"({"objects": [{"mesh": "m.obj"}]})");
    test::write_file(dir / "jobs.json", R"({"scene": "scenes/base.json", "set": {"image.width": 8},
                                           "jobs": [{"output": "./x/a.png"}]})");
    std::istringstream more("\n{\"output\": \"b.exr\", \"set\": {\"image.height\": 4}}\n");
    JobFile jf = load_job_file(dir / "jobs.json", &more);
    EXPECT_EQ(jf.base_dir, dir / "scenes");
    ASSERT_EQ(jf.jobs.size(), 2u);
    EXPECT_EQ(jf.jobs[0].output, "x/a.png");
    EXPECT_EQ(jf.jobs[1].where, "stdin line 2");
    EXPECT_EQ(jf.jobs[1].index, 1u);
    EXPECT_EQ(jf.set["image.width"], 8);

    std::istringstream bad("{\"output\": \"c.png\", \"set\": 3}\n");
    EXPECT_NE(input_error_of([&] { load_job_file(dir / "jobs.json", &bad); }).find("stdin line 1.set: got 3"),
              std::string::npos);
}

TEST(BatchShards, ParseAndNameTheManifest)
{
    int i = -1, n = -1;
    parse_shard("2/5", i, n);
    EXPECT_EQ(i, 2);
    EXPECT_EQ(n, 5);
    for (const char* bad : {"5/5", "-1/3", "1/0", "1", "1/2/3", "a/b", "1/2x"})
        EXPECT_NE(input_error_of([&] { parse_shard(bad, i, n); }).find("--shard"), std::string::npos) << bad;
    EXPECT_EQ(manifest_name(0, 1), "manifest.jsonl");
    EXPECT_EQ(manifest_name(3, 8), "manifest-3-of-8.jsonl");
}

// `batch status` reads a folder's manifests by their names: only manifest_name's forms count.
TEST(BatchShards, ManifestNamesGiveTheirShardCount)
{
    EXPECT_EQ(manifest_shard_count("manifest.jsonl"), 1);
    EXPECT_EQ(manifest_shard_count("manifest-0-of-4.jsonl"), 4);
    EXPECT_EQ(manifest_shard_count("manifest-11-of-12.jsonl"), 12);
    EXPECT_EQ(manifest_shard_count("manifest-007-of-0012.jsonl"), 12);
    for (const auto& [i, n] : {std::pair{0, 1}, {0, 2}, {5, 6}, {99, 100}})
        EXPECT_EQ(manifest_shard_count(manifest_name(i, n)), n) << i << "/" << n;
    for (const char* other : {"manifest.jsonl.tmp", "manifest-1-of-4.jsonl.tmp", "manifest-1-of-4.json", "manifest-1-of-0.jsonl",
                              "manifest--1-of-4.jsonl", "manifest-+1-of-4.jsonl", "manifest-1-of--4.jsonl", "manifest-x-of-4.jsonl",
                              "manifest-1-of-.jsonl", "manifest--of-4.jsonl", "manifest-1-4.jsonl", "copy of manifest.jsonl",
                              "manifest-1-of-99999999999999999999.jsonl", "", "manifest-1-of-4"})
        EXPECT_EQ(manifest_shard_count(other), 0) << other;
}

TEST(BatchProgress, DurationsAndLogLines)
{
    EXPECT_EQ(format_duration(0), "0:00");
    EXPECT_EQ(format_duration(75.4), "1:15");
    EXPECT_EQ(format_duration(3725), "1:02:05");
    EXPECT_EQ(format_duration(-1), "-");
    std::FILE* out = std::tmpfile();
    ASSERT_NE(out, nullptr);
    {
        Progress p(4, 1, false, out);
        p.job_finished(true, "done a.png");
        p.job_finished(false, "FAILED b.png: bad");
        EXPECT_EQ(p.done(), 3u);
        EXPECT_EQ(p.failed(), 1u);
        p.finish();
    }
    std::rewind(out);
    char text[1024] = {};
    const size_t n = std::fread(text, 1, sizeof text - 1, out);
    std::fclose(out);
    const std::string log(text, n);
    EXPECT_NE(log.find("clshade batch: [2/4] done a.png"), std::string::npos) << log;
    EXPECT_NE(log.find("clshade batch: [3/4] FAILED b.png: bad"), std::string::npos) << log;
    EXPECT_EQ(log.find('\r'), std::string::npos) << "log lines must not draw a bar";
}

} // namespace
} // namespace clshade
