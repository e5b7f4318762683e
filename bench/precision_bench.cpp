// Precision modes and power formulas: run time against error at 1080p.
//
//   precision_bench OUT_DIR [--runs N] [--size WxH] [--shininess S] [--experiments] [--option OPTS]...
//
// The scene: an analytic sphere covering every pixel (host/testing/stress.h make_sphere_gbuffer)
// lit by one point light placed so that the highlight's centre is in the frame, at
// shininess 8, 128, 2048 and 10000. For each precision mode (precise, fast, double) and
// each power formula (stable, naive): the shading kernel's device time (median and min of
// N warm runs, RGBA8 output, as `clshade render` runs it) and the error against the
// double-precision host reference (max abs, rmse; float colours for precise and fast,
// the double kernel's double colours for double), plus the largest 8-bit difference from
// precise/stable. --experiments adds rows of build options the modes do not use, to show
// which ones pay on this device. Writes OUT_DIR/precision.csv and OUT_DIR/precision.md.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "host/common/errors.h"
#include "host/testing/stress.h"

using namespace clshade;

namespace {

struct Variant {
    std::string name;
    Precision precision;
    PowerFormula power;
    std::string extra; // extra build options (experiments only)
};

struct Row {
    std::string variant;
    double shininess = 0;
    double median_ms = 0, min_ms = 0, cpu_ms = 0;
    double max_abs = 0, rmse = 0;
    int max_levels = 0; // largest 8-bit difference from precise/stable, any channel
    std::string options;
};

struct Error {
    double max_abs = 0, rmse = 0;
};

Error error_of(const ReferenceImage& k, const ReferenceImage& ref)
{
    Error e;
    double sum2 = 0;
    size_t count = 0;
    const std::vector<double>* kp[4] = {&k.r, &k.g, &k.b, &k.a};
    const std::vector<double>* rp[4] = {&ref.r, &ref.g, &ref.b, &ref.a};
    for (size_t i = 0; i < ref.valid.size(); ++i) {
        if (!ref.valid[i])
            continue;
        for (int c = 0; c < 4; ++c) {
            double d = std::fabs((*kp[c])[i] - (*rp[c])[i]);
            if (!std::isfinite(d))
                d = INFINITY;
            e.max_abs = std::max(e.max_abs, d);
            sum2 += d * d;
            ++count;
        }
    }
    e.rmse = count ? std::sqrt(sum2 / count) : 0;
    return e;
}

double median(std::vector<double> v)
{
    std::sort(v.begin(), v.end());
    return v.empty() ? 0 : v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

[[noreturn]] void usage(const char* why)
{
    std::fprintf(stderr, "precision_bench: %s\nusage: precision_bench OUT_DIR [--runs N] [--size WxH] [--shininess S] [--experiments] [--option OPTS]...\n",
                 why);
    std::exit(1);
}

} // namespace

int main(int argc, char** argv)
{
    std::filesystem::path out_dir;
    int runs = 15, width = 1920, height = 1080;
    bool experiments = false;
    std::vector<double> shininesses = {8, 128, 2048, 10000};
    std::vector<std::string> custom; // --option "...": extra rows of precise with these build options
    for (int i = 1; i < argc; ++i) {
        std::string a = argv[i];
        if (a == "--runs" && i + 1 < argc)
            runs = std::atoi(argv[++i]);
        else if (a == "--size" && i + 1 < argc) {
            if (std::sscanf(argv[++i], "%dx%d", &width, &height) != 2 || width <= 0 || height <= 0)
                usage("--size: expected WxH");
        } else if (a == "--shininess" && i + 1 < argc) {
            shininesses = {std::atof(argv[++i])};
        } else if (a == "--option" && i + 1 < argc) {
            custom.push_back(argv[++i]);
        } else if (a == "--experiments")
            experiments = true;
        else if (!a.empty() && a[0] != '-' && out_dir.empty())
            out_dir = a;
        else
            usage(("unexpected argument " + a).c_str());
    }
    if (out_dir.empty())
        usage("missing OUT_DIR");
    if (runs < 1)
        usage("--runs must be at least 1");
    try {
        std::filesystem::create_directories(out_dir);
        OpenClRuntime runtime;
        const GBuffer gbuffer = stress::make_sphere_gbuffer(width, height);
        const int hx = width * 6 / 10, hy = height * 4 / 10;

        std::vector<Variant> variants = {{"precise/stable", Precision::Precise, PowerFormula::Stable, ""},
                                         {"precise/naive", Precision::Precise, PowerFormula::Naive, ""},
                                         {"fast/stable", Precision::Fast, PowerFormula::Stable, ""},
                                         {"fast/naive", Precision::Fast, PowerFormula::Naive, ""}};
        if (runtime.device().fp64) {
            variants.push_back({"double/stable", Precision::Double, PowerFormula::Stable, ""});
            variants.push_back({"double/naive", Precision::Double, PowerFormula::Naive, ""});
        }
        for (const std::string& opt : custom)
            variants.push_back({"precise " + opt, Precision::Precise, PowerFormula::Stable, opt});
        if (experiments) {
            for (const char* opt : {"-DCLS_BUILTIN_MATH", "-cl-mad-enable", "-cl-fast-relaxed-math",
                                    "-cl-unsafe-math-optimizations", "-cl-finite-math-only", "-DCLS_FAST"})
                variants.push_back({std::string("precise ") + opt, Precision::Precise, PowerFormula::Stable, opt});
            variants.push_back({"fast -cl-fast-relaxed-math", Precision::Fast, PowerFormula::Stable,
                                "-cl-fast-relaxed-math"});
        }

        std::printf("precision_bench: %dx%d sphere (%s), %d warm runs per row, device %s\n", width, height,
                    "every pixel covered", runs, runtime.device().name.c_str());
        std::printf("%-34s %6s %9s %8s %8s %10s %10s %6s\n", "variant", "n", "median_ms", "min_ms", "cpu_ms",
                    "max_abs", "rmse", "levels");
        std::vector<Row> rows;
        for (double shininess : shininesses) {
            const ShadingInputs base = stress::make_highlight_inputs(gbuffer, hx, hy, shininess);
            const ReferenceImage reference = reference_shade_pixels(gbuffer, base);
            ReferenceImage precise_rgba8;
            for (const Variant& v : variants) {
                ShadingInputs in = base;
                in.precision = v.precision;
                in.power = v.power;
                Row row;
                row.variant = v.name;
                row.shininess = shininess;
                // Timing: one launch to build the variant and warm the caches, then `runs`
                // launches back to back (the same kernel, options and chunk list as
                // `clshade render`, RGBA8 output).
                stress::shade_with_options(runtime, gbuffer, in, v.extra, stress::KernelOutput::Rgba8);
                stress::KernelRun timed =
                    stress::shade_with_options(runtime, gbuffer, in, v.extra, stress::KernelOutput::Rgba8, runs);
                row.median_ms = median(timed.kernel_ms);
                row.min_ms = *std::min_element(timed.kernel_ms.begin(), timed.kernel_ms.end());
                row.cpu_ms = timed.cpu_ms;
                row.options = timed.options;
                // The error: float colours (double colours in double mode) against the reference.
                const stress::KernelOutput colours =
                    v.precision == Precision::Double ? stress::KernelOutput::Double : stress::KernelOutput::Float;
                stress::KernelRun k = stress::shade_with_options(runtime, gbuffer, in, v.extra, colours);
                Error e = error_of(k.colours, reference);
                row.max_abs = e.max_abs;
                row.rmse = e.rmse;
                // 8-bit levels against precise/stable (the first variant).
                if (&v == &variants[0])
                    precise_rgba8 = timed.colours;
                int worst = 0;
                for (size_t i = 0; i < timed.colours.valid.size(); ++i) {
                    if (!timed.colours.valid[i])
                        continue;
                    const double* planes[2][4] = {
                        {&timed.colours.r[i], &timed.colours.g[i], &timed.colours.b[i], &timed.colours.a[i]},
                        {&precise_rgba8.r[i], &precise_rgba8.g[i], &precise_rgba8.b[i], &precise_rgba8.a[i]}};
                    for (int c = 0; c < 4; ++c)
                        worst = std::max(worst, static_cast<int>(std::lround(std::fabs(*planes[0][c] - *planes[1][c]) * 255)));
                }
                row.max_levels = worst;
                std::printf("%-34s %6g %9.2f %8.2f %8.2f %10.3e %10.3e %6d\n", row.variant.c_str(), shininess,
                            row.median_ms, row.min_ms, row.cpu_ms, row.max_abs, row.rmse, row.max_levels);
                std::fflush(stdout);
                rows.push_back(row);
            }
        }

        std::ofstream csv(out_dir / "precision.csv");
        csv << "variant,shininess,median_ms,min_ms,cpu_ms,max_abs,rmse,max_8bit_levels_vs_precise,options\n";
        for (const Row& r : rows)
            csv << r.variant << ',' << r.shininess << ',' << r.median_ms << ',' << r.min_ms << ',' << r.cpu_ms << ','
                << r.max_abs << ',' << r.rmse << ',' << r.max_levels << ",\"" << r.options << "\"\n";
        std::ofstream md(out_dir / "precision.md");
        md << "Shading kernel at " << width << "x" << height << " (analytic sphere, every pixel covered, 1 point "
           << "light, RGBA8 output), median and min of " << runs << " warm runs, device " << runtime.device().name
           << ". Error against the double host reference (float colours; double colours for double mode). "
           << "levels: largest 8-bit difference from precise/stable.\n\n"
           << "| variant | shininess | median ms | min ms | CPU ms | max abs | rmse | levels |\n"
           << "|---|---:|---:|---:|---:|---:|---:|---:|\n";
        for (const Row& r : rows) {
            char line[256];
            std::snprintf(line, sizeof line, "| %s | %g | %.2f | %.2f | %.2f | %.2e | %.2e | %d |\n",
                          r.variant.c_str(), r.shininess, r.median_ms, r.min_ms, r.cpu_ms, r.max_abs, r.rmse,
                          r.max_levels);
            md << line;
        }
        std::printf("wrote %s and %s\n", (out_dir / "precision.csv").c_str(), (out_dir / "precision.md").c_str());
        return 0;
    } catch (const InputError& e) {
        std::fprintf(stderr, "precision_bench: error: %s\n", e.what());
        return 2;
    } catch (const DeviceError& e) {
        std::fprintf(stderr, "precision_bench: device error: %s\n", e.what());
        return 3;
    }
}
