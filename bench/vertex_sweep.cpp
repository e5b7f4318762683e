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

#include "bench/bench_support.h"
#include "host/common/errors.h"
#include "host/render/renderer.h"
#include "host/scene/scene.h"

namespace clshade {
namespace {

void print_rows(const std::vector<bench::PathComparison>& rows, bool kernel_interpolation)
{
    std::printf("%-16s %9s %8s %9s %8s %8s %8s %15s %15s %6s %9s %9s", "case", "triangles", "vertices", "rmse",
                "max_abs", ">1/255", ">8/255", "pixel ms med/min", "vertex med/min", "ratio", "px shade", "vx shade");
    if (kernel_interpolation)
        std::printf(" %9s %9s", "interp h", "interp k");
    std::printf("\n");
    for (const bench::PathComparison& r : rows) {
        std::printf("%-16s %9zu %8zu %9.6f %8.5f %8.5f %8.5f %7.2f/%7.2f %7.2f/%7.2f %6.2f %9.2f %9.2f",
                    r.name.c_str(), r.triangles, r.vertices, r.rmse, r.max_abs, r.over1, r.over8, r.pixel_ms,
                    r.pixel_min_ms, r.vertex_ms, r.vertex_min_ms, r.vertex_ms / r.pixel_ms, r.pixel_shade_ms,
                    r.vertex_shade_ms);
        if (kernel_interpolation)
            std::printf(" %9.2f %9.2f", r.interpolate_ms, r.interpolate_kernel_ms);
        std::printf("\n");
    }
}

void write_csv(const std::vector<bench::PathComparison>& rows, const std::filesystem::path& file)
{
    std::ofstream out(file);
    out << "case,triangles,vertices,pixels,rmse,max_abs,frac_over_1_255,frac_over_8_255,pixel_ms,vertex_ms,"
           "pixel_min_ms,vertex_min_ms,vertex_over_pixel,pixel_shade_ms,vertex_shade_ms,vertex_kernel_ms,interpolate_host_ms,"
           "interpolate_kernel_ms,vertex_ms_kernel_interpolation\n";
    for (const bench::PathComparison& r : rows)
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

    std::vector<bench::PathComparison> sweep;
    for (int rings = 8; rings <= max_rings; rings *= 2) {
        const auto mesh = write_obj(make_uv_sphere(rings, 2 * rings),
                                    std::filesystem::path(out_dir) / ("sphere_" + std::to_string(rings) + ".obj"));
        const std::string name = "sphere " + std::to_string(rings) + "x" + std::to_string(2 * rings);
        sweep.push_back(bench::compare_pixel_and_vertex(renderer, bench::vertex_sweep_scene(mesh, width, height), name,
                                                        runs, false));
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
        std::vector<bench::PathComparison> rows;
        for (const std::string& file : scenes) {
            Scene scene = load_scene(file);
            parse_size(scene_size, scene.image.width, scene.image.height);
            rows.push_back(bench::compare_pixel_and_vertex(renderer, scene, std::filesystem::path(file).stem().string(),
                                                           runs, true));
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
