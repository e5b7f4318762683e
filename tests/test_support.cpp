#include "tests/test_support.h"

#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <memory>

#include <unistd.h>

#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

namespace clshade::test {

Mesh make_quad(float x0, float y0, float x1, float y1, int n)
{
    Mesh m;
    for (int i = 0; i <= n; ++i)
        for (int j = 0; j <= n; ++j) {
            float s = static_cast<float>(j) / n, t = static_cast<float>(i) / n;
            m.positions.emplace_back(x0 + (x1 - x0) * s, y0 + (y1 - y0) * t, 0.0f);
            m.normals.emplace_back(0.0f, 0.0f, 1.0f);
            m.uvs.emplace_back(s, t);
        }
    auto at = [&](int i, int j) { return static_cast<uint32_t>(i * (n + 1) + j); };
    for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j) {
            m.indices.insert(m.indices.end(), {at(i, j), at(i, j + 1), at(i + 1, j + 1)});
            m.indices.insert(m.indices.end(), {at(i, j), at(i + 1, j + 1), at(i + 1, j)});
        }
    m.has_normals = m.has_uvs = true;
    return m;
}

std::filesystem::path temp_dir()
{
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    std::string name = info ? std::string(info->test_suite_name()) + "." + info->name() : "clshade";
    for (char& c : name)
        if (c == '/')
            c = '_';
    std::filesystem::path dir = std::filesystem::temp_directory_path() /
                                ("clshade-test-" + name + "-" + std::to_string(getpid())); // per process: suites may run side by side
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir);
    return dir;
}

OpenClRuntime& runtime()
{
    static OpenClRuntime instance;
    return instance;
}

std::filesystem::path write_file(const std::filesystem::path& file, const std::string& text)
{
    if (!file.parent_path().empty())
        std::filesystem::create_directories(file.parent_path());
    std::ofstream out(file, std::ios::binary);
    out << text;
    return file;
}

std::string read_file(const std::filesystem::path& file)
{
    std::ifstream in(file, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

nlohmann::json read_json(const std::filesystem::path& file)
{
    std::ifstream in(file);
    return nlohmann::json::parse(in);
}

void write_png(const std::filesystem::path& file, int w, int h, int channels, const std::vector<uint8_t>& data)
{
    auto out = OIIO::ImageOutput::create(file.string());
    ASSERT_TRUE(out);
    OIIO::ImageSpec spec(w, h, channels, OIIO::TypeDesc::UINT8);
    ASSERT_TRUE(out->open(file.string(), spec));
    ASSERT_TRUE(out->write_image(OIIO::TypeDesc::UINT8, data.data()));
    ASSERT_TRUE(out->close());
}

int run_command(const std::string& command, std::string* output)
{
    std::string full = command + " 2>&1";
    std::unique_ptr<FILE, int (*)(FILE*)> pipe(popen(full.c_str(), "r"), pclose);
    if (!pipe)
        return -1;
    std::string text;
    std::array<char, 4096> buffer;
    size_t n;
    while ((n = fread(buffer.data(), 1, buffer.size(), pipe.get())) > 0)
        text.append(buffer.data(), n);
    int status = pclose(pipe.release());
    if (output)
        *output = text;
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

CliRun run_clshade(const std::string& arguments)
{
    CliRun r;
    r.status = run_command(std::string(clshade_binary()) + " " + arguments, &r.output);
    return r;
}

std::string input_error_of(const std::function<void()>& f)
{
    try {
        f();
    } catch (const InputError& e) {
        return e.what();
    }
    return "(no error)";
}

std::string mesh_load_error(const std::filesystem::path& file)
{
    return input_error_of([&] { load_mesh(file); });
}

Scene parse_scene_text(const std::string& text)
{
    return parse_scene(nlohmann::json::parse(text), "scene.json", "/scenes");
}

std::string scene_error(const nlohmann::json& doc)
{
    return input_error_of([&] { parse_scene(doc, "scene.json", "/s"); });
}

nlohmann::json scene_with_materials(const std::string& materials_json)
{
    return nlohmann::json::parse(R"({"objects": [{"mesh": "m.obj"}], "materials": [)" + materials_json + "]}");
}

Rgba8Pixels read_rgba8(const std::filesystem::path& file)
{
    Rgba8Pixels p;
    OIIO::ImageSpec config;
    config.attribute("oiio:UnassociatedAlpha", 1);
    auto in = OIIO::ImageInput::open(file.string(), &config);
    if (!in) {
        ADD_FAILURE() << "cannot read " << file << ": " << OIIO::geterror();
        return p;
    }
    EXPECT_EQ(in->spec().nchannels, 4) << file;
    p.width = in->spec().width;
    p.height = in->spec().height;
    p.data.resize(static_cast<size_t>(p.width) * p.height * 4);
    EXPECT_TRUE(in->read_image(0, 0, 0, 4, OIIO::TypeDesc::UINT8, p.data.data())) << file;
    return p;
}

int clshade_in(const std::filesystem::path& work, const std::string& args, std::string* output, const std::string& env)
{
    return run_command("cd '" + work.string() + "' && " + env + " '" + clshade_binary() + "' " + args, output);
}

std::filesystem::path tiny_spot_work()
{
    const std::filesystem::path work = temp_dir() / "work";
    std::filesystem::create_directories(work);
    write_file(work / "scene.json", R"({"image": {"width": 32, "height": 24, "background": [0, 0, 0, 0]},
                                        "objects": [{"mesh": ")" + (source_dir() / "meshes/spot.obj").string() +
                                        R"("}]})");
    return work;
}

CliStreams clshade_streams(const std::filesystem::path& work, const std::string& args, const std::string& env)
{
    const std::filesystem::path err = work.parent_path() / "stderr.txt";
    CliStreams r;
    // run_command adds 2>&1 after the command: the braces keep it off clshade's stderr.
    r.code = run_command("{ cd '" + work.string() + "' && ( " + env + " '" + clshade_binary() + "' " + args +
                             " ) 2>'" + err.string() + "'; }",
                         &r.out);
    r.err = read_file(err);
    return r;
}

} // namespace clshade::test
