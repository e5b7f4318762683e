#include "host/common/process_clock.h"

#include <cstdio>
#include <ctime>
#include <fstream>
#include <sstream>
#include <string>

#include <unistd.h>

namespace clshade {
namespace {

// -1 when unknown.
double schedstat_ms()
{
    std::ifstream in("/proc/self/schedstat");
    unsigned long long run = 0, wait = 0;
    if (!(in >> run >> wait))
        return -1;
    return (static_cast<double>(run) + static_cast<double>(wait)) / 1e6;
}

double stat_start_ms()
{
    std::ifstream in("/proc/self/stat");
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    // Field 22 (starttime); the command name (field 2) may hold spaces, so count from ')'.
    const size_t close = text.rfind(')');
    if (close == std::string::npos)
        return -1;
    std::istringstream fields(text.substr(close + 2));
    std::string field;
    for (int i = 3; i < 22 && fields >> field; ++i) {
    }
    unsigned long long ticks = 0;
    if (!(fields >> ticks))
        return -1;
    timespec now{};
    clock_gettime(CLOCK_BOOTTIME, &now);
    const double now_ms = now.tv_sec * 1e3 + now.tv_nsec / 1e6;
    const double start_ms = 1e3 * static_cast<double>(ticks) / static_cast<double>(sysconf(_SC_CLK_TCK));
    return now_ms >= start_ms ? now_ms - start_ms : -1;
}

} // namespace

const ProcessClock& process_clock()
{
    static const ProcessClock clock = [] {
        ProcessClock c;
        c.main = std::chrono::steady_clock::now();
        double ms = schedstat_ms();
        if (ms < 0)
            ms = stat_start_ms();
        c.before_main_ms = ms < 0 ? 0 : ms;
        return c;
    }();
    return clock;
}

} // namespace clshade
