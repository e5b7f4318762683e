// Writes the stress suite's edge cases (host/testing/stress.h) as G-buffer EXR files and scenes
// that `clshade shade` reads, to check from the command line that no edge case turns a
// pixel into NaN or Inf:
//
//   make_edge_gbuffer OUT_DIR [--seed S] [--samples N]
//   clshade shade OUT_DIR/all.exr OUT_DIR/all.json -o out.exr --reference --stats stats.json
//
// OUT_DIR/CASE.exr + CASE.json for each case (its own lights and materials), and
// OUT_DIR/all.exr + all.json: every case's pixels in one G-buffer lit by every case's
// lights. Prints each file's pixel count, how many pixels have non-finite inputs (shade
// must count them as invalid and write the background) and the bound (README, "Accuracy").
#include <cstdio>
#include <cstdlib>
#include <string>

#include "host/common/errors.h"
#include "host/testing/stress.h"

using namespace clshade;

int main(int argc, char** argv)
{
    std::string out;
    uint64_t seed = 20240605;
    size_t samples = 4096;
    for (int i = 1; i < argc; ++i) {
        std::string a = argv[i];
        if (a == "--seed" && i + 1 < argc)
            seed = std::strtoull(argv[++i], nullptr, 10);
        else if (a == "--samples" && i + 1 < argc)
            samples = std::strtoull(argv[++i], nullptr, 10);
        else if (out.empty() && !a.empty() && a[0] != '-')
            out = a;
        else {
            std::fprintf(stderr, "usage: make_edge_gbuffer OUT_DIR [--seed S] [--samples N]\n");
            return 1;
        }
    }
    if (out.empty() || samples == 0) {
        std::fprintf(stderr, "usage: make_edge_gbuffer OUT_DIR [--seed S] [--samples N]\n");
        return 1;
    }
    try {
        std::vector<stress::StressCase> cases = stress::make_stress_cases(seed, samples, samples);
        cases.push_back(stress::combine_cases(cases));
        std::printf("%-17s %8s %11s %s\n", "file", "pixels", "non-finite", "bound");
        for (const stress::StressCase& c : cases) {
            auto files = stress::write_case_files(c, out, c.name);
            std::printf("%-17s %8zu %11zu %s %.0e (floor %g)  %s\n", (c.name + ".exr").c_str(), c.samples,
                        c.non_finite_inputs, c.bound.kind == stress::BoundKind::Absolute ? "abs" : "rel",
                        c.bound.value, c.bound.floor, c.description.c_str());
            (void)files;
        }
        return 0;
    } catch (const InputError& e) {
        std::fprintf(stderr, "make_edge_gbuffer: error: %s\n", e.what());
        return 2;
    }
}
