// Progress of a long run of jobs: a one-line bar on a terminal, plain log lines otherwise.
//
// On a terminal the bar is redrawn in place (carriage return, at most 10 times a second):
//   [##########..........] 50/100  4.2 jobs/s  elapsed 0:12  ETA 0:12  (1 failed)
// Messages (failures) print on their own line above it. When the stream is not a
// terminal (a log file, CI, a pipe), each finished job is one line:
//   clshade batch: [50/100] done out/a.png (12.1 ms)  4.2 jobs/s, elapsed 0:12, ETA 0:12
#pragma once

#include "host/opencl/engine_layer.h"

#include <chrono>
#include <cstddef>
#include <cstdio>
#include <string>

namespace clshade {

// Formats seconds as "M:SS" (or "H:MM:SS"); "-" for a negative or non-finite value.
std::string format_duration(double seconds);

class Progress {
public:
    // `total` jobs, of which `already_done` need no work (resumed). terminal: draw a bar
    // (true) or log lines (false). Writes to `out` (not owned).
    Progress(size_t total, size_t already_done, bool terminal, std::FILE* out = stdout);

    // One job finished: ok or failed. `line` describes it (log mode prints it; the bar
    // prints it only for failures).
    void job_finished(bool ok, const std::string& line);

    // Prints a line above the bar (or as a log line).
    void message(const std::string& line);

    // Ends the bar (newline); call once at the end.
    void finish();

    size_t done() const { return done_; }
    size_t failed() const { return failed_; }
    double elapsed_s() const;
    // Jobs per second over the jobs run here (not the resumed ones).
    double rate() const;

private:
    std::string status() const; // "50/100  4.2 jobs/s  elapsed 0:12  ETA 0:12"
    void draw(bool force);

    size_t total_, resumed_, done_, failed_ = 0;
    bool terminal_;
    std::FILE* out_;
    std::chrono::steady_clock::time_point start_, last_draw_;
    bool drawn_ = false;
};

} // namespace clshade
