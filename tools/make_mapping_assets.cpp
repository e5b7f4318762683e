// Writes the surface-mapping assets made in code (host/testing/mapping_assets.h) as files:
//
//   make_mapping_assets picture OUT_DIR   the brick maps, a grid and one scene per panel of
//                                         README's mapping picture (tools/mapping_picture.sh)
//   make_mapping_assets mtl OUT_DIR       the OBJ + MTL example meshes/bricks_mtl.* and its maps
//
// picture: bricks_colour.png, bricks_normal.png (8 bits), bricks_height.png (16 bits),
// grid.obj, and textured.json, normal.json, parallax.json, relief.json: one brick wall at a
// grazing angle, 480 x 360, the same light, with the named technique (parallax and relief
// with the normal map too, at the shifted uv).
// mtl: bricks_mtl.obj (an 8 x 8 grid over [-1, 1]^2, 2 x 2 brick tiles, whose left half uses
// material "bricks_norm", the right half "bricks_bump"), bricks_mtl.mtl (map_Kd and norm; map_Kd and map_bump -bm 0.02) and
// the three maps bricks_mtl_{colour,normal,height}.png, 256 x 256.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "host/common/errors.h"
#include "host/testing/image_files.h"

using namespace clshade;
namespace fs = std::filesystem;

namespace {

constexpr double kNormalStrength = 0.02; // of the normal map, and bump's multiplier

void write_text(const fs::path& file, const std::string& text)
{
    std::ofstream out(file);
    out << text;
    if (!out)
        throw input_error(file.string(), ": cannot write");
}

// The three maps of one brick wall, named PREFIX_{colour,normal,height}.png in `dir`.
void write_maps(const fs::path& dir, const std::string& prefix)
{
    const FloatImage height = brick_height_image(256);
    write_image(brick_colour_image(256), dir / (prefix + "_colour.png"), 8);
    write_image(normal_map_from_height(height, kNormalStrength), dir / (prefix + "_normal.png"), 8);
    write_image(height, dir / (prefix + "_height.png"), 16);
}

// One panel of the picture: the grid scaled to 6 x 6 (6 x 6 brick tiles, 24 rows of bricks)
// seen from low above its near edge; `fields` are the technique's material fields.
std::string panel_scene(const std::string& fields)
{
    return R"({
  "image": {"width": 480, "height": 360, "background": [0.05, 0.05, 0.08, 1]},
  "camera": {"eye": [0, -2.4, 0.8], "target": [0, -0.6, 0], "up": [0, 0, 1], "fovy_deg": 50},
  "lights": [{"position": [1.0, -1.6, 1.0, 1], "space": "world", "ambient": [0.15, 0.15, 0.15, 0],
              "diffuse": [1, 0.95, 0.9, 0], "specular": [0.7, 0.7, 0.7, 0], "attenuation": [1, 0, 0]}],
  "materials": [{"name": "wall", "Ke": [0, 0, 0, 1], "Ka": [1, 1, 1, 0], "Kd": [0.8, 0.8, 0.8, 0],
                 "Ks": [0.4, 0.4, 0.4, 0], "shininess": 24, "base_map": "bricks_colour.png")" +
           fields + R"(}],
  "objects": [{"mesh": "grid.obj", "material": "wall", "transform": {"scale": [3, 3, 1]}}]
}
)";
}

void write_picture(const fs::path& dir)
{
    write_maps(dir, "bricks");
    write_text(dir / "grid.obj", grid_obj_text(32, 6, false));
    const std::string normal = R"(, "normal_map": "bricks_normal.png")";
    const std::string height = R"(, "height_map": "bricks_height.png", "height_scale": 0.06)";
    write_text(dir / "textured.json", panel_scene(""));
    write_text(dir / "normal.json", panel_scene(normal + R"(, "mapping": "normal")"));
    write_text(dir / "parallax.json", panel_scene(normal + height + R"(, "mapping": "parallax")"));
    write_text(dir / "relief.json",
               panel_scene(normal + height + R"(, "mapping": "relief", "layers": 32, "refinement": 5)"));
}

void write_mtl(const fs::path& dir)
{
    write_maps(dir, "bricks_mtl");
    write_text(dir / "bricks_mtl.mtl", "# The materials of bricks_mtl.obj (README, \"OBJ and MTL materials\"),\n"
                                       "# written by tools/make_mapping_assets mtl.\n"
                                       "newmtl bricks_norm\nKa 0.3 0.3 0.3\nKd 0.9 0.9 0.9\nKs 0.35 0.35 0.35\nNs 24\n"
                                       "map_Kd bricks_mtl_colour.png\nnorm bricks_mtl_normal.png\n\n"
                                       "newmtl bricks_bump\nKa 0.3 0.3 0.3\nKd 0.9 0.9 0.9\nKs 0.35 0.35 0.35\nNs 24\n"
                                       "map_Kd bricks_mtl_colour.png\nmap_bump -bm 0.02 bricks_mtl_height.png\n");
    write_text(dir / "bricks_mtl.obj", grid_obj_text(8, 2, false, "mtllib bricks_mtl.mtl\n", "usemtl bricks_norm\n",
                                                     "usemtl bricks_bump\n"));
}

} // namespace

int main(int argc, char** argv)
{
    const std::string what = argc == 3 ? argv[1] : "";
    if (what != "picture" && what != "mtl") {
        std::fprintf(stderr, "usage: make_mapping_assets picture|mtl OUT_DIR\n");
        return 1;
    }
    try {
        fs::create_directories(argv[2]);
        if (what == "picture")
            write_picture(argv[2]);
        else
            write_mtl(argv[2]);
    } catch (const std::exception& e) {
        std::fprintf(stderr, "make_mapping_assets: %s\n", e.what());
        return 2;
    }
    return 0;
}
