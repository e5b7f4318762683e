// clshade-bench-vertex: per-vertex (Gouraud) against per-pixel shading.
//
//   clshade-bench-vertex OUTDIR [--size WxH] [--runs N] [--max-rings R] [--scene SCENE.json]...
//
// 1. The tessellation sweep: a UV sphere lit by a point light close to it, at rising
//    tessellation; per row the triangle count, the difference of the two images (rmse,
//    max_abs, fraction of covered pixels over 1/255 and 8/255, colours as displayed) and
//    the warm times of both paths (raster + shading, median of N runs; the vertex path's
//    raster also writes the triangle and barycentric planes).
// 2. The same row for each --scene (for instance the meshes in /work/shared/meshes), plus
//    the vertex path with the interpolation done by the OpenCL kernel instead of the host.
//
// Prints the tables and writes OUTDIR/vertex_sweep.csv and OUTDIR/vertex_scenes.csv.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "host/errors.h"
#include "host/renderer.h"
#include "host/scene.h"

namespace clshade {
namespace {

// A UV sphere of unit radius with exact normals (as tests/test_support.h make_sphere).
std::filesystem::path write_sphere(int rings, int segments, const std::filesystem::path& file)
{
    const double pi = 3.14159265358979323846;
    std::ofstream out(file);
    out.precision(9);
    for (int i = 0; i <= rings; ++i)
        for (int j = 0; j <= segments; ++j) {
            const double theta = pi * i / rings, phi = 2 * pi * j / segments;
            const double x = std::sin(theta) * std::cos(phi), y = std::cos(theta),
                         z = -std::sin(theta) * std::sin(phi);
            out << "v " << x << ' ' << y << ' ' << z << "\nvn " << x << ' ' << y << ' ' << z << '\n';
        }
    auto at = [&](int i, int j) { return i * (segments + 1) + j + 1; };
    for (int i = 0; i < rings; ++i)
        for (int j = 0; j < segments; ++j) {
            if (i != 0)
                out << "f " << at(i, j) << "//" << at(i, j) << ' ' << at(i + 1, j) << "//" << at(i + 1, j)
                    << ' ' << at(i, j + 1) << "//" << at(i, j + 1) << '\n';
            if (i != rings - 1)
                out << "f " << at(i, j + 1) << "//" << at(i, j + 1) << ' ' << at(i + 1, j) << "//"
                    << at(i + 1, j) << ' ' << at(i + 1, j + 1) << "//" << at(i + 1, j + 1) << '\n';
        }
    if (!out)
        throw input_error(file.string(), ": cannot write the sphere mesh");
    return file;
}

// The sweep's scene: the sphere seen from z = 3, a white point light close to its front.
Scene sphere_scene(const std::filesystem::path& mesh, int width, int height)
{
    Scene s;
    s.file = "vertex_sweep";
    s.image.width = width;
    s.image.height = height;
    s.camera = Camera{};
    Light l;
    l.position = {0.6, 0.8, 1.6, 1};
    l.ambient = {0.1, 0.1, 0.1, 1};
    s.lights = {l};
    Material m;
    m.kd = {0.7, 0.45, 0.3, 0};
    m.ks = {0.6, 0.6, 0.6, 0};
    m.shininess = 40;
    s.materials = {m};
    Object o;
    o.mesh = mesh;
    s.objects = {o};
    return s;
}

double median(std::vector<double> v)
{
    std::sort(v.begin(), v.end());
    return v.empty() ? 0 : v[v.size() / 2];
}

struct Row {
    std::string name;
    size_t triangles = 0, vertices = 0, pixels = 0;
    double rmse = 0, max_abs = 0, over1 = 0, over8 = 0;
    double pixel_ms = 0, vertex_ms = 0;             // raster + shading, median
    double pixel_min_ms = 0, vertex_min_ms = 0;     // raster + shading, fastest run
    double pixel_shade_ms = 0, vertex_shade_ms = 0; // shading alone, median
    double vertex_kernel_ms = 0, interpolate_ms = 0;
    double vertex_kernel_interp_ms = 0;             // vertex path, kernel interpolation
    double interpolate_kernel_ms = 0;
};

// Times the scene in pixel and vertex mode (runs warm renders after one warm-up each) and
// measures the difference in compare mode.
Row measure(Renderer& renderer, Scene scene, const std::string& name, int runs, bool kernel_interpolation)
{
    Row row;
    row.name = name;
    RenderRequest request;
    // The paths take turns run by run, so that a change in the machine's load (it is
    // shared) hits both alike. Run 0 of each is a warm-up: kernel builds and PoCL's first
    // launch of a local size.
    struct Samples {
        std::vector<double> total, shade, vertex_kernel, interpolate;
    };
    struct Path {
        ShadingMode mode;
        Interpolator where;
    };
    std::vector<Path> paths = {{ShadingMode::Pixel, Interpolator::Host}, {ShadingMode::Vertex, Interpolator::Host}};
    if (kernel_interpolation)
        paths.push_back({ShadingMode::Vertex, Interpolator::Kernel});
    std::vector<Samples> samples(paths.size());
    for (int k = 0; k <= runs; ++k)
        for (size_t p = 0; p < paths.size(); ++p) {
            scene.shading.mode = paths[p].mode;
            request.interpolator = paths[p].where;
            RenderReport r;
            renderer.render(scene, request, r);
            row.triangles = r.triangles;
            if (k == 0)
                continue;
            samples[p].total.push_back(r.raster_ms + r.shade_ms);
            samples[p].shade.push_back(r.shade_ms);
            if (r.vertex) {
                samples[p].vertex_kernel.push_back((*r.vertex)["vertex_kernel_ms"].get<double>());
                samples[p].interpolate.push_back((*r.vertex)["interpolate_ms"].get<double>());
            }
        }
    auto fastest = [](const std::vector<double>& v) { return *std::min_element(v.begin(), v.end()); };
    row.pixel_ms = median(samples[0].total);
    row.pixel_min_ms = fastest(samples[0].total);
    row.pixel_shade_ms = median(samples[0].shade);
    row.vertex_ms = median(samples[1].total);
    row.vertex_min_ms = fastest(samples[1].total);
    row.vertex_shade_ms = median(samples[1].shade);
    row.vertex_kernel_ms = median(samples[1].vertex_kernel);
    row.interpolate_ms = median(samples[1].interpolate);
    if (kernel_interpolation) {
        row.vertex_kernel_interp_ms = median(samples[2].total);
        row.interpolate_kernel_ms = median(samples[2].interpolate);
    }

    scene.shading.mode = ShadingMode::Compare;
    request.interpolator = Interpolator::Host;
    RenderReport r;
    CompareImages images;
    renderer.render(scene, request, r, &images);
    const nlohmann::json& c = *r.compare;
    row.pixels = c["pixels"].get<size_t>();
    row.rmse = c["rmse"].get<double>();
    row.max_abs = c["max_abs"].get<double>();
    row.over1 = c["frac_over_1_255"].get<double>();
    row.over8 = c["frac_over_8_255"].get<double>();
    row.vertices = (*r.vertex)["vertices"].get<size_t>();
    return row;
}

void print_rows(const std::vector<Row>& rows, bool kernel_interpolation)
{
    std::printf("%-16s %9s %8s %9s %8s %8s %8s %15s %15s %6s %9s %9s", "case", "triangles", "vertices", "rmse",
                "max_abs", ">1/255", ">8/255", "pixel ms med/min", "vertex med/min", "ratio", "px shade", "vx shade");
    if (kernel_interpolation)
        std::printf(" %9s %9s", "interp h", "interp k");
    std::printf("\n");
    for (const Row& r : rows) {
        std::printf("%-16s %9zu %8zu %9.6f %8.5f %8.5f %8.5f %7.2f/%7.2f %7.2f/%7.2f %6.2f %9.2f %9.2f",
                    r.name.c_str(), r.triangles, r.vertices, r.rmse, r.max_abs, r.over1, r.over8, r.pixel_ms,
                    r.pixel_min_ms, r.vertex_ms, r.vertex_min_ms, r.vertex_ms / r.pixel_ms, r.pixel_shade_ms,
                    r.vertex_shade_ms);
        if (kernel_interpolation)
            std::printf(" %9.2f %9.2f", r.interpolate_ms, r.interpolate_kernel_ms);
        std::printf("\n");
    }
}

void write_csv(const std::vector<Row>& rows, const std::filesystem::path& file)
{
    std::ofstream out(file);
    out << "case,triangles,vertices,pixels,rmse,max_abs,frac_over_1_255,frac_over_8_255,pixel_ms,vertex_ms,"
           "pixel_min_ms,vertex_min_ms,vertex_over_pixel,pixel_shade_ms,vertex_shade_ms,vertex_kernel_ms,interpolate_host_ms,"
           "interpolate_kernel_ms,vertex_ms_kernel_interpolation\n";
    for (const Row& r : rows)
        out << r.name << ',' << r.triangles << ',' << r.vertices << ',' << r.pixels << ',' << r.rmse << ','
            << r.max_abs << ',' << r.over1 << ',' << r.over8 << ',' << r.pixel_ms << ',' << r.vertex_ms << ','
            << r.pixel_min_ms << ',' << r.vertex_min_ms << ',' << r.vertex_ms / r.pixel_ms << ',' << r.pixel_shade_ms << ',' << r.vertex_shade_ms << ','
            << r.vertex_kernel_ms << ',' << r.interpolate_ms << ',' << r.interpolate_kernel_ms << ','
            << r.vertex_kernel_interp_ms << '\n';
    if (!out)
        throw input_error(file.string(), ": cannot write the CSV file");
}

int run(int argc, char** argv)
{
    CLI::App app{"clshade-bench-vertex: per-vertex against per-pixel shading"};
    std::string out_dir, size = "1024x1024", scene_size = "1920x1080";
    int runs = 7, max_rings = 256;
    std::vector<std::string> scenes;
    app.add_option("outdir", out_dir, "Output folder for the CSV files and meshes")->required();
    app.add_option("--size", size, "Image size of the tessellation sweep (default 1024x1024)");
    app.add_option("--scene-size", scene_size, "Image size of the --scene rows (default 1920x1080)");
    app.add_option("--runs", runs, "Warm runs per case; the median is reported (default 7)");
    app.add_option("--max-rings", max_rings, "Largest sphere tessellation, rings (default 256)");
    app.add_option("--scene", scenes, "Also measure this scene (repeatable)");
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        return app.exit(e) == 0 ? 0 : 1;
    }
    std::filesystem::create_directories(out_dir);
    int width, height;
    parse_size(size, width, height);
    Renderer renderer;
    std::printf("device: %s; %d warm runs per case (median and fastest)\n\n", renderer.runtime().device().name.c_str(), runs);

    std::vector<Row> sweep;
    for (int rings = 8; rings <= max_rings; rings *= 2) {
        const auto mesh = write_sphere(rings, 2 * rings,
                                       std::filesystem::path(out_dir) / ("sphere_" + std::to_string(rings) + ".obj"));
        const std::string name = "sphere " + std::to_string(rings) + "x" + std::to_string(2 * rings);
        sweep.push_back(measure(renderer, sphere_scene(mesh, width, height), name, runs, false));
        std::printf("%s done\n", name.c_str());
        std::fflush(stdout);
    }
    std::printf("\nTessellation sweep at %dx%d (times: raster + shading, ms):\n", width, height);
    print_rows(sweep, false);
    bool monotonic = true;
    for (size_t i = 1; i < sweep.size(); ++i)
        monotonic = monotonic && sweep[i].rmse < sweep[i - 1].rmse;
    std::printf("RMSE decreases monotonically with tessellation: %s\n", monotonic ? "yes" : "NO");
    write_csv(sweep, std::filesystem::path(out_dir) / "vertex_sweep.csv");

    if (!scenes.empty()) {
        std::vector<Row> rows;
        for (const std::string& file : scenes) {
            Scene scene = load_scene(file);
            parse_size(scene_size, scene.image.width, scene.image.height);
            rows.push_back(measure(renderer, scene, std::filesystem::path(file).stem().string(), runs, true));
        }
        std::printf("\nScenes at %s (times: raster + shading, ms; interp h / k: host / kernel interpolation):\n",
                    scene_size.c_str());
        print_rows(rows, true);
        write_csv(rows, std::filesystem::path(out_dir) / "vertex_scenes.csv");
    }
    std::printf("\nCSV: %s/vertex_sweep.csv%s\n", out_dir.c_str(), scenes.empty() ? "" : ", vertex_scenes.csv");
    return monotonic ? 0 : 4;
}

} // namespace
} // namespace clshade

int main(int argc, char** argv)
{
    try {
        return clshade::run(argc, argv);
    } catch (const std::exception& e) {
        std::fprintf(stderr, "clshade-bench-vertex: error: %s\n", e.what());
        return 2;
    }
}
