// How long the process ran before main(): loading and relocating its shared libraries and
// running their static initialisers.
//
// Read from /proc/self/schedstat at main()'s start: the thread's time on a CPU plus its
// time waiting for one, in nanoseconds, since the process was created (fork; the shell's
// fork-to-exec is a fraction of a millisecond). Time spent blocked (a library read from a
// cold disk) is not in it; with the libraries in the page cache, start-up is CPU work.
// Where the kernel has no schedstat, the process's start time from /proc/self/stat
// (clock ticks, 10 ms) against CLOCK_BOOTTIME is used instead.
#pragma once

#include <chrono>

namespace clshade {

struct ProcessClock {
    double before_main_ms = 0;                  // start to main()
    std::chrono::steady_clock::time_point main; // main()'s start
};

// Call first thing in main(); later calls return the first call's figures.
const ProcessClock& process_clock();

} // namespace clshade
