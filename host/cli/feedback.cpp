#include "host/cli/feedback.h"

#include <cstdio>
#include <cstdlib>

#include <unistd.h>

namespace clshade {
namespace {

double seconds_since(std::chrono::steady_clock::time_point t)
{
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

} // namespace

Feedback::Mode Feedback::mode_for(bool verbose)
{
    if (isatty(STDERR_FILENO))
        return Mode::Terminal;
    return verbose ? Mode::Lines : Mode::Off;
}

Feedback::Feedback(Mode mode) : mode_(mode)
{
    if (const char* after = std::getenv("CLSHADE_PROGRESS_AFTER"); after && *after) {
        char* end = nullptr;
        const double seconds = std::strtod(after, &end);
        if (*end == '\0' && seconds >= 0)
            quiet_seconds_ = seconds;
    }
    if (mode_ == Mode::Terminal)
        thread_ = std::thread([this] { tick(); });
}

Feedback::~Feedback() { finish(); }

void Feedback::finish()
{
    {
        std::lock_guard<std::mutex> lock(mutex_);
        done_ = true;
        clear_line();
    }
    wake_.notify_all();
    if (thread_.joinable())
        thread_.join();
}

void Feedback::stage(const char* stage)
{
    std::lock_guard<std::mutex> lock(mutex_);
    if (done_)
        return;
    stage_ = stage;
    if (mode_ == Mode::Lines)
        std::fprintf(stderr, "clshade: %s (%.2f s)\n", stage, seconds_since(start_));
    else if (mode_ == Mode::Terminal && seconds_since(start_) >= quiet_seconds_)
        print_progress();
}

void Feedback::compile(const std::string& file, double ms)
{
    if (mode_ == Mode::Off)
        return;
    std::lock_guard<std::mutex> lock(mutex_);
    clear_line();
    if (ms < 0)
        std::fprintf(stderr, "clshade: compiling kernels/%s for this combination of features (the first "
                             "use on this device; later runs take it from the program cache)\n",
                     file.c_str());
    else
        std::fprintf(stderr, "clshade: compiled kernels/%s in %.1f s\n", file.c_str(), ms / 1000);
}

void Feedback::tick()
{
    std::unique_lock<std::mutex> lock(mutex_);
    while (!done_) {
        wake_.wait_for(lock, std::chrono::milliseconds(250));
        if (!done_ && seconds_since(start_) >= quiet_seconds_)
            print_progress();
    }
}

void Feedback::print_progress()
{
    std::fprintf(stderr, "\rclshade: %s... %.1f s\033[K", stage_.c_str(), seconds_since(start_));
    std::fflush(stderr);
    line_open_ = true;
}

void Feedback::clear_line()
{
    if (line_open_)
        std::fputs("\r\033[K", stderr);
    line_open_ = false;
}

} // namespace clshade
