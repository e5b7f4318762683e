// clshade-imgdiff A.png B.png [--background R,G,B,A] [--tolerance T]
// Prints how two RGBA8 renderings of one scene agree (host/testing/image_compare.h): the share of
// pixels both cover whose every channel is within T/255 (default 2), and the share of
// covered pixels whose coverage differs. Exit 0 always unless a file cannot be read.
#include <cstdio>
#include <sstream>

#include <CLI/CLI.hpp>

#include "host/common/errors.h"
#include "host/testing/image_compare.h"

int main(int argc, char** argv)
{
    CLI::App app{"Compare two RGBA8 renderings of one scene"};
    std::string a, b, background = "0,0,0,255";
    int tolerance = 2;
    app.add_option("a", a)->required();
    app.add_option("b", b)->required();
    app.add_option("--background", background, "Background RGBA8 as R,G,B,A (0..255)");
    app.add_option("--tolerance", tolerance, "Per-channel tolerance in 1/255 steps");
    CLI11_PARSE(app, argc, argv);
    uint32_t bg = 0;
    std::istringstream in(background);
    for (int c = 0; c < 4; ++c) {
        int v = 0;
        char comma = 0;
        in >> v;
        if (c < 3)
            in >> comma;
        bg |= static_cast<uint32_t>(v & 0xFF) << (8 * c);
    }
    try {
        std::printf("%s\n", clshade::compare_rgba8_files(a, b, bg, tolerance).summary().c_str());
    } catch (const clshade::InputError& e) {
        std::fprintf(stderr, "clshade-imgdiff: error: %s\n", e.what());
        return 2;
    }
    return 0;
}
