#include "host/batch/progress.h"

#include <cmath>

namespace clshade {

std::string format_duration(double seconds)
{
    if (!(seconds >= 0) || !std::isfinite(seconds))
        return "-";
    long long s = std::llround(seconds);
    char text[32];
    if (s >= 3600)
        std::snprintf(text, sizeof text, "%lld:%02lld:%02lld", s / 3600, s / 60 % 60, s % 60);
    else
        std::snprintf(text, sizeof text, "%lld:%02lld", s / 60, s % 60);
    return text;
}

Progress::Progress(size_t total, size_t already_done, bool terminal, std::FILE* out)
    : total_(total), resumed_(already_done), done_(already_done), terminal_(terminal), out_(out),
      start_(std::chrono::steady_clock::now()), last_draw_(start_)
{
    if (terminal_)
        draw(true);
}

double Progress::elapsed_s() const
{
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

double Progress::rate() const
{
    const double t = elapsed_s();
    return t > 0 ? static_cast<double>(done_ - resumed_) / t : 0;
}

std::string Progress::status() const
{
    const double r = rate();
    // The ETA assumes the remaining jobs take as long as the ones run so far.
    const double eta = r > 0 ? static_cast<double>(total_ - done_) / r : -1;
    char text[160];
    std::snprintf(text, sizeof text, "%zu/%zu  %.1f jobs/s  elapsed %s  ETA %s", done_, total_, r,
                  format_duration(elapsed_s()).c_str(), format_duration(eta).c_str());
    std::string s = text;
    if (failed_ > 0)
        s += "  (" + std::to_string(failed_) + " failed)";
    return s;
}

void Progress::draw(bool force)
{
    const auto now = std::chrono::steady_clock::now();
    if (!force && now - last_draw_ < std::chrono::milliseconds(100))
        return;
    last_draw_ = now;
    constexpr int kWidth = 30;
    const int filled = total_ > 0 ? static_cast<int>(kWidth * done_ / total_) : kWidth;
    std::string bar(static_cast<size_t>(filled), '#');
    bar.append(static_cast<size_t>(kWidth - filled), '.');
    // \r returns to the line start, \033[K clears what a longer previous line left.
    std::fprintf(out_, "\r[%s] %s\033[K", bar.c_str(), status().c_str());
    std::fflush(out_);
    drawn_ = true;
}

void Progress::job_finished(bool ok, const std::string& line)
{
    ++done_;
    if (!ok)
        ++failed_;
    if (terminal_) {
        if (!ok)
            message(line);
        draw(done_ == total_);
        return;
    }
    std::fprintf(out_, "clshade batch: [%zu/%zu] %s  %.1f jobs/s, elapsed %s, ETA %s\n", done_, total_,
                 line.c_str(), rate(), format_duration(elapsed_s()).c_str(),
                 format_duration(rate() > 0 ? static_cast<double>(total_ - done_) / rate() : -1).c_str());
    std::fflush(out_);
}

void Progress::message(const std::string& line)
{
    if (terminal_) {
        std::fprintf(out_, "\r\033[K%s\n", line.c_str());
        draw(true);
    } else {
        std::fprintf(out_, "clshade batch: %s\n", line.c_str());
        std::fflush(out_);
    }
}

void Progress::finish()
{
    if (terminal_ && drawn_) {
        draw(true);
        std::fprintf(out_, "\n");
        std::fflush(out_);
    }
}

} // namespace clshade
