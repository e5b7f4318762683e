// What a user waiting on a render sees on standard error: a line when a kernel program is
// compiled (no cache has it: seconds), and, once a render has run for a second, the stage
// it is in and the time so far, updated in place. Silent unless standard error is a
// terminal or --verbose asks for it (then as plain lines, one per stage).
#pragma once

#include <chrono>
#include <condition_variable>
#include <mutex>
#include <string>
#include <thread>

namespace clshade {

class Feedback {
public:
    enum class Mode { Off, Terminal, Lines };
    // Terminal when standard error is one, Lines with `verbose`, else Off.
    static Mode mode_for(bool verbose);

    explicit Feedback(Mode mode);
    ~Feedback(); // finish()
    // Stops the progress and clears its line, before the summary is printed.
    void finish();
    Feedback(const Feedback&) = delete;
    Feedback& operator=(const Feedback&) = delete;

    bool on() const { return mode_ != Mode::Off; }
    // The render enters `stage` ("rasterization", "encoding", ...).
    void stage(const char* stage);
    // A kernel program of kernels/`file` is compiled: ms < 0 as it starts, then its time.
    void compile(const std::string& file, double ms);

private:
    void tick(); // the progress thread's loop
    void print_progress(); // with mutex_ held
    void clear_line();     // with mutex_ held

    const Mode mode_;
    const std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
    double quiet_seconds_ = 1.0; // progress shows after this long
    std::mutex mutex_;
    std::condition_variable wake_;
    std::string stage_ = "starting";
    bool line_open_ = false; // a progress line is shown without its newline
    bool done_ = false;
    std::thread thread_;
};

} // namespace clshade
