// Exporters' assets through the clshade executable (tests/data/exporters/): the Sponza
// of 3ds Max, with backslash paths, 26 materials and three absent textures, renders with
// one warning per absent texture and is refused with --strict naming them (render and
// shade); batch lists a job's warnings in its manifest row and fails it with --strict.
//
// Pixels, derived by hand: the image is 64x48 and the camera at (0, 0, 11) looks down -Z
// with fovy 50, so world (x, y, 0) is at pixel (32 + x / 6.839 * 32, 24 - y / 5.129 * 24).
// Quad i spans x in [-6.5 + i % 13, -5.5 + i % 13], y in [0, 1] for i < 13, [-1, 0] after.
#include <gtest/gtest.h>

#include <cmath>

#include "tests/test_support.h"

namespace clshade {
namespace {

namespace fs = std::filesystem;

const fs::path kSponza = test::source_dir() / "tests/data/exporters/sponza_max";

// The centre pixel of quad i of sponza.obj.
const uint8_t* sponza_quad_pixel(const test::Rgba8Pixels& image, int i)
{
    const double x = -6 + i % 13, y = i < 13 ? 0.5 : -0.5;
    const double half_h = 11 * std::tan(25.0 * M_PI / 180), half_w = half_h * 64 / 48;
    return image.at(static_cast<int>(std::floor(32 + x / half_w * 32)),
                    static_cast<int>(std::floor(24 - y / half_h * 24)));
}

size_t count_of(const std::string& text, const std::string& part)
{
    size_t n = 0;
    for (size_t at = text.find(part); at != std::string::npos; at = text.find(part, at + 1))
        ++n;
    return n;
}

TEST(ExportersCli, SponzaRendersWithOneWarningPerAbsentTextureAndStrictRefusesIt)
{
    const fs::path work = test::temp_dir();
    const std::string args = "render " + (kSponza / "sponza.json").string();
    const test::CliStreams r = test::clshade_streams(work, args + " -o out.png --stats stats.json --gbuffer-out gb.exr");
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_EQ(count_of(r.err, "clshade: warning: "), 3u) << r.err;
    for (const char* texture : {"textures\\vase_round.png", "textures\\chain_texture_mask.png",
                                "textures\\lion_bump.png"})
        EXPECT_EQ(count_of(r.err, texture), 1u) << texture << "\n" << r.err;
    EXPECT_NE(r.err.find("clshade: warning: " + (kSponza / "sponza.mtl").string() + ":31: map_Kd"), std::string::npos)
        << r.err;
    const nlohmann::json stats = test::read_json(work / "stats.json");
    ASSERT_EQ(stats["warnings"].size(), 3u);
    EXPECT_NE(stats["warnings"][2].get<std::string>().find("sponza.mtl:347: map_bump \"textures\\lion_bump.png\""),
              std::string::npos);
    const test::Rgba8Pixels image = test::read_rgba8(work / "out.png");
    ASSERT_EQ(image.width, 64);
    // leaf (quad 0): its map_d is all 0, every fragment discarded: the blue background.
    const uint8_t* leaf = sponza_quad_pixel(image, 0);
    EXPECT_EQ(leaf[0], 0);
    EXPECT_EQ(leaf[2], 255);
    // chain (quad 20): its absent map_d is left out, so it is drawn (lit grey, red > 0).
    EXPECT_GT(sponza_quad_pixel(image, 20)[0], 20);
    // vase_round (quad 1): its absent map_Kd is left out, the quad drawn in its Kd.
    EXPECT_GT(sponza_quad_pixel(image, 1)[0], 20);

    const test::CliStreams strict = test::clshade_streams(work, args + " --strict -o strict.png --stats strict.json");
    EXPECT_EQ(strict.code, 2) << strict.err;
    EXPECT_NE(strict.err.find("clshade: error: "), std::string::npos) << strict.err;
    EXPECT_NE(strict.err.find("textures\\vase_round.png"), std::string::npos) << strict.err;
    EXPECT_NE(strict.err.find("(--strict: warnings are errors)"), std::string::npos) << strict.err;
    EXPECT_FALSE(fs::exists(work / "strict.png"));
    EXPECT_FALSE(fs::exists(work / "strict.json"));

    // shade reads the same scene: the same three warnings, and --strict refuses it.
    const std::string shade = "shade gb.exr " + (kSponza / "sponza.json").string();
    const test::CliStreams shaded = test::clshade_streams(work, shade + " -o shaded.png");
    EXPECT_EQ(shaded.code, 0) << shaded.err;
    EXPECT_EQ(count_of(shaded.err, "clshade: warning: "), 3u) << shaded.err;
    const test::CliStreams refused = test::clshade_streams(work, shade + " -o refused.png --strict");
    EXPECT_EQ(refused.code, 2) << refused.err;
    EXPECT_NE(refused.err.find("textures\\lion_bump.png"), std::string::npos) << refused.err;
    EXPECT_FALSE(fs::exists(work / "refused.png"));
}

TEST(ExportersCli, BatchRowsListWarningsAndStrictFailsTheJob)
{
    const fs::path work = test::temp_dir();
    const fs::path obj = test::source_dir() / "tests/data/exporters/max_refl/max_refl.obj";
    test::write_file(work / "jobs.json", R"({"scene": {"image": {"width": 32, "height": 24},
                                                      "objects": [{"mesh": ")" + obj.string() + R"("}]},
                                            "jobs": [{"output": "a.png"}]})");
    std::string output;
    ASSERT_EQ(test::clshade_in(work, "batch jobs.json -o out", &output), 0) << output;
    EXPECT_EQ(count_of(output, "clshade: warning: "), 1u) << output;
    const nlohmann::json row = test::read_json(work / "out/manifest.jsonl");
    EXPECT_EQ(row["status"], "done");
    ASSERT_EQ(row["warnings"].size(), 1u) << row.dump();
    EXPECT_NE(row["warnings"][0].get<std::string>().find("max_refl.mtl:16: map_refl: unknown statement"),
              std::string::npos);
    // --strict: the job is not done (its row reruns it) and fails naming the statement.
    EXPECT_EQ(test::clshade_in(work, "batch jobs.json -o out --strict", &output), 2) << output;
    const nlohmann::json failed = test::read_json(work / "out/manifest.jsonl");
    EXPECT_EQ(failed["status"], "failed");
    EXPECT_NE(failed["error"].get<std::string>().find("map_refl: unknown statement"), std::string::npos)
        << failed.dump();
}

} // namespace
} // namespace clshade
