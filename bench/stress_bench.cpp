// The stress suite at full size: every edge case of host/testing/stress.h, shaded by the kernel in
// each precision mode and measured against the double-precision host reference.
//
//   stress_bench [--seed S] [--samples N] [--random-samples M] [--precision precise|fast|double|all]
//                [--no-obvious] [--out DIR]
//
// Prints one table per precision mode: case, samples, max error (by the case's bound:
// absolute or relative), the bound, max_abs, non-finite outputs, and the worst input.
// Then (unless --no-obvious) a table of the stable formulations against the obvious ones
// on every case, in precise mode: the error with the textbook specular power, normalise
// and attenuation (CLS_POWER_NAIVE, CLS_NORMALIZE_NAIVE, CLS_ATTENUATION_NAIVE), each
// alone, with its count of non-finite outputs.
// With --out, also writes stress_<mode>.csv, stress_obvious.csv and stress.md there. Exit status 1 when a
// precise- or double-mode case misses its bound (fast mode has no stress bound: it is
// only checked for finite output).
#include <cfloat>
#include <chrono>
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

struct Options {
    uint64_t seed = 20240605;
    size_t samples = 200000;
    size_t random_samples = 4000000;
    std::vector<Precision> modes = {Precision::Precise, Precision::Fast, Precision::Double};
    std::filesystem::path out;
    bool obvious = true;
};

const char* mode_name(Precision p)
{
    return p == Precision::Precise ? "precise" : p == Precision::Fast ? "fast" : "double";
}

[[noreturn]] void usage(const char* why)
{
    std::fprintf(stderr,
                 "stress_bench: %s\nusage: stress_bench [--seed S] [--samples N] [--random-samples M] "
                 "[--precision precise|fast|double|all] [--no-obvious] [--out DIR]\n",
                 why);
    std::exit(1);
}

Options parse(int argc, char** argv)
{
    Options o;
    for (int i = 1; i < argc; ++i) {
        std::string a = argv[i];
        auto value = [&]() -> std::string {
            if (i + 1 >= argc)
                usage(("missing value after " + a).c_str());
            return argv[++i];
        };
        if (a == "--seed")
            o.seed = std::strtoull(value().c_str(), nullptr, 10);
        else if (a == "--samples")
            o.samples = std::strtoull(value().c_str(), nullptr, 10);
        else if (a == "--random-samples")
            o.random_samples = std::strtoull(value().c_str(), nullptr, 10);
        else if (a == "--no-obvious")
            o.obvious = false;
        else if (a == "--out")
            o.out = value();
        else if (a == "--precision") {
            std::string p = value();
            if (p == "all")
                continue;
            o.modes = {p == "precise" ? Precision::Precise
                       : p == "fast"  ? Precision::Fast
                       : p == "double" ? Precision::Double
                                       : (usage("--precision: expected precise, fast, double or all"), Precision::Fast)};
        } else
            usage(("unknown argument " + a).c_str());
    }
    if (o.samples == 0 || o.random_samples == 0)
        usage("--samples and --random-samples must be positive");
    return o;
}

std::string csv_quote(const std::string& s)
{
    std::string q = "\"";
    for (char c : s)
        q += c == '"' ? std::string("\"\"") : std::string(1, c);
    return q + "\"";
}

} // namespace

int main(int argc, char** argv)
{
    try {
        const Options o = parse(argc, argv);
        OpenClRuntime runtime;
        std::printf("stress suite: seed %llu, %zu samples per case, %zu well-conditioned, device %s\n",
                    static_cast<unsigned long long>(o.seed), o.samples, o.random_samples,
                    runtime.device().name.c_str());
        const auto start = std::chrono::steady_clock::now();
        std::vector<stress::StressCase> cases = stress::make_stress_cases(o.seed, o.samples, o.random_samples);
        std::vector<ReferenceImage> references;
        for (const auto& c : cases)
            references.push_back(reference_shade_pixels(c.gbuffer, c.inputs));
        std::printf("generated and referenced in %.1f s\n",
                    std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());

        if (!o.out.empty())
            std::filesystem::create_directories(o.out);
        std::ofstream md;
        if (!o.out.empty()) {
            md.open(o.out / "stress.md");
            md << "Stress suite, seed " << o.seed << ", " << o.samples << " samples per case ("
               << o.random_samples << " well-conditioned), device " << runtime.device().name << ".\n\n";
        }
        bool ok = true;
        for (Precision mode : o.modes) {
            if (mode == Precision::Double && !runtime.device().fp64)
                continue;
            std::printf("\n%s mode\n%-17s %9s %11s %-13s %10s %6s %s\n", mode_name(mode), "case", "samples",
                        "max error", "bound", "max_abs", "nonfin", "worst input");
            std::ofstream csv;
            if (!o.out.empty()) {
                csv.open(o.out / (std::string("stress_") + mode_name(mode) + ".csv"));
                csv << "case,samples,max_error,bound_kind,bound,max_abs,max_rel,non_finite,wrong_invalid,"
                       "invalid_counted,passed,worst_kernel,worst_reference,worst_input\n";
                md << "### " << mode_name(mode) << "\n\n| case | samples | max error | bound | non-finite | "
                      "worst input |\n|---|---:|---:|---|---:|---|\n";
            }
            for (size_t k = 0; k < cases.size(); ++k) {
                const stress::StressCase& c = cases[k];
                ShadeStats stats;
                stress::StressResult r =
                    stress::run_stress_case(runtime, c, mode, PowerFormula::Stable, references[k], &stats);
                // Double mode is held to 1e-12 of the reference (kind as the case's bound).
                stress::Bound bound = c.bound;
                if (mode == Precision::Double)
                    bound.value = 1e-12;
                const bool counted = mode == Precision::Double || stats.pixels_invalid == c.non_finite_inputs;
                const bool passed = r.passed(bound) && counted;
                const bool checked = mode != Precision::Fast;
                if (checked && !passed)
                    ok = false;
                if (mode == Precision::Fast && (r.non_finite || r.wrong_invalid || !counted))
                    ok = false;
                char bound_text[32];
                std::snprintf(bound_text, sizeof bound_text, "%s %.0e",
                              bound.kind == stress::BoundKind::Absolute ? "abs" : "rel", bound.value);
                const std::string worst = stress::describe_pixel(c, r.worst_pixel);
                std::printf("%-17s %9zu %11.3e %-13s %10.3e %6zu %s%s\n", c.name.c_str(), r.samples, r.max_error,
                            bound_text, r.max_abs, r.non_finite, checked ? (passed ? "" : "FAIL ") : "",
                            worst.c_str());
                if (csv) {
                    csv << c.name << ',' << r.samples << ',' << r.max_error << ','
                        << (bound.kind == stress::BoundKind::Absolute ? "abs" : "rel") << ',' << bound.value << ','
                        << r.max_abs << ',' << r.max_rel << ',' << r.non_finite << ',' << r.wrong_invalid << ','
                        << (counted ? 1 : 0) << ',' << (passed ? 1 : 0) << ',' << r.worst_kernel << ','
                        << r.worst_reference << ',' << csv_quote(worst) << '\n';
                    char line[128];
                    std::snprintf(line, sizeof line, "| %s | %zu | %.3e | %s | %zu | ", c.name.c_str(), r.samples,
                                  r.max_error, bound_text, r.non_finite);
                    md << line << "`" << worst << "` |\n";
                }
            }
            if (md)
                md << "\n";
        }
        if (o.obvious) {
            // The stable formulations against the obvious ones, one at a time.
            const char* names[] = {"stable", "naive power", "naive normalize", "naive attenuation"};
            const char* options[] = {"", "-DCLS_POWER_NAIVE", "-DCLS_NORMALIZE_NAIVE", "-DCLS_ATTENUATION_NAIVE"};
            std::printf("\nprecise mode, stable against obvious formulations: max error (non-finite outputs)\n%-17s",
                        "case");
            for (const char* n : names)
                std::printf(" %22s", n);
            std::printf("\n");
            std::ofstream csv;
            if (!o.out.empty()) {
                csv.open(o.out / "stress_obvious.csv");
                csv << "case,formulation,max_error,non_finite\n";
                md << "### stable against obvious formulations (precise mode): max error (non-finite outputs)\n\n"
                      "| case | bound | stable | naive power | naive normalize | naive attenuation |\n"
                      "|---|---|---:|---:|---:|---:|\n";
            }
            for (size_t k = 0; k < cases.size(); ++k) {
                const stress::StressCase& c = cases[k];
                std::printf("%-17s", c.name.c_str());
                if (md)
                    md << "| " << c.name << " | " << (c.bound.kind == stress::BoundKind::Absolute ? "abs " : "rel ")
                       << c.bound.value << " |";
                for (int f = 0; f < 4; ++f) {
                    stress::KernelRun run = stress::shade_with_options(runtime, c.gbuffer, c.inputs, options[f],
                                                                       stress::KernelOutput::Float);
                    stress::StressResult r = stress::evaluate(c, run.colours, references[k], true);
                    char cell[64];
                    std::snprintf(cell, sizeof cell, "%.2e (%zu)", r.max_error, r.non_finite);
                    std::printf(" %22s", cell);
                    if (csv)
                        csv << c.name << ',' << names[f] << ',' << r.max_error << ',' << r.non_finite << '\n';
                    if (md)
                        md << ' ' << cell << " |";
                }
                std::printf("\n");
                if (md)
                    md << '\n';
            }
        }
        std::printf("\n%s\n", ok ? "every checked case within its bound" : "SOME CASES MISSED THEIR BOUND");
        return ok ? 0 : 1;
    } catch (const InputError& e) {
        std::fprintf(stderr, "stress_bench: error: %s\n", e.what());
        return 2;
    } catch (const DeviceError& e) {
        std::fprintf(stderr, "stress_bench: device error: %s\n", e.what());
        return 3;
    }
}
