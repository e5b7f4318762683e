// The clocks clshade measures with: wall time since a point, and the CPU time of the
// whole process (every thread, an OpenCL CPU device's workers included).
#pragma once

#include <chrono>

#include <time.h>

namespace clshade {

using Clock = std::chrono::steady_clock;

// Milliseconds of wall time since `start`.
inline double ms_since(Clock::time_point start)
{
    return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

// CPU time of the process so far, in ms (CLOCK_PROCESS_CPUTIME_ID).
inline double process_cpu_ms()
{
    timespec t{};
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
    return t.tv_sec * 1e3 + t.tv_nsec * 1e-6;
}

} // namespace clshade
