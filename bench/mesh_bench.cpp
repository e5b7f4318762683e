// Mesh loading speed: `clshade-bench-mesh [--runs N] FILE...` loads each file N times
// (default 10) after one warm-up load (warm file cache) and prints the best and median
// wall time with the throughput in MB/s (file bytes / best time, 1 MB = 10^6 bytes), and
// the best CPU time of the loading thread (the better figure on a machine shared with
// other work, where the wall time includes the time the thread waited for a core).
#include <algorithm>
#include <chrono>
#include <ctime>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "host/common/errors.h"
#include "host/mesh/mesh.h"

double thread_cpu_ms()
{
    timespec t{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
    return t.tv_sec * 1e3 + t.tv_nsec / 1e6;
}

int main(int argc, char** argv)
{
    int runs = 10;
    std::vector<std::string> files;
    for (int i = 1; i < argc; ++i) {
        const std::string arg = argv[i];
        if (arg == "--runs" && i + 1 < argc)
            runs = std::max(1, std::atoi(argv[++i]));
        else
            files.push_back(arg);
    }
    if (files.empty()) {
        std::fprintf(stderr, "usage: clshade-bench-mesh [--runs N] FILE...\n");
        return 1;
    }
    std::printf("%-28s %10s %10s %9s %9s %9s %9s %9s\n", "file", "bytes", "triangles", "best ms", "median ms", "MB/s",
                "cpu ms", "cpu MB/s");
    try {
        for (const std::string& file : files) {
            const double bytes = static_cast<double>(std::filesystem::file_size(file));
            size_t triangles = clshade::load_mesh(file).triangle_count(); // warm-up
            std::vector<double> ms, cpu_ms;
            for (int r = 0; r < runs; ++r) {
                const double cpu_start = thread_cpu_ms();
                const auto start = std::chrono::steady_clock::now();
                triangles = clshade::load_mesh(file).triangle_count();
                ms.push_back(
                    std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count());
                cpu_ms.push_back(thread_cpu_ms() - cpu_start);
            }
            std::sort(ms.begin(), ms.end());
            std::sort(cpu_ms.begin(), cpu_ms.end());
            std::printf("%-28s %10.0f %10zu %9.2f %9.2f %9.1f %9.2f %9.1f\n",
                        std::filesystem::path(file).filename().string().c_str(), bytes, triangles, ms.front(),
                        ms[ms.size() / 2], bytes / 1e6 / (ms.front() / 1e3), cpu_ms.front(),
                        bytes / 1e6 / (cpu_ms.front() / 1e3));
        }
    } catch (const clshade::InputError& e) {
        std::fprintf(stderr, "%s\n", e.what());
        return 2;
    }
    return 0;
}
