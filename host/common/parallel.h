// Fork-join helpers for the host passes that split an image into bands of rows, or a list
// of independent items (a scene's texture files) among the cores.
#pragma once

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <exception>
#include <thread>
#include <vector>

namespace clshade {

// The threads host passes use: one per core, at least 1 and at most 64.
inline int worker_threads() { return static_cast<int>(std::clamp(std::thread::hardware_concurrency(), 1u, 64u)); }

// Runs work(t) for t in [0, threads) on `threads` threads (the caller is thread 0), waits
// for all of them and rethrows the first exception a worker threw.
template <typename Work>
void run_parallel(int threads, Work work)
{
    std::vector<std::exception_ptr> errors(threads);
    auto guarded = [&](int t) {
        try {
            work(t);
        } catch (...) {
            errors[t] = std::current_exception();
        }
    };
    std::vector<std::thread> pool;
    for (int t = 1; t < threads; ++t)
        pool.emplace_back(guarded, t);
    guarded(0);
    for (auto& thread : pool)
        thread.join();
    for (auto& e : errors)
        if (e)
            std::rethrow_exception(e);
}

// Runs work(i) for every i in [0, count), the items taken in turn by up to worker_threads()
// threads, and waits for all. When items throw, the exception of the lowest i is rethrown
// (the one a loop in order would have met first), whatever the timing.
template <typename Work>
void for_each_in_parallel(size_t count, Work work)
{
    std::vector<std::exception_ptr> errors(count);
    std::atomic<size_t> next{0};
    run_parallel(static_cast<int>(std::min<size_t>(static_cast<size_t>(worker_threads()), std::max<size_t>(count, 1))),
                 [&](int) {
                     for (size_t i = next++; i < count; i = next++) {
                         try {
                             work(i);
                         } catch (...) {
                             errors[i] = std::current_exception();
                         }
                     }
                 });
    for (auto& e : errors)
        if (e)
            std::rethrow_exception(e);
}

} // namespace clshade
