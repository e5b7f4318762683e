// Two tiers of failure (see README, "Command line": exit codes).
//
// A bug in clshade is a broken contract: CLS_CHECK prints the failed condition with its
// values and aborts. Bad input or a missing device is the user's to fix: it is thrown as
// InputError or DeviceError with one line that names the file, the field, the value and
// what was expected; main() catches it once, prints it and exits non-zero.
#pragma once

#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <stdexcept>
#include <string>

namespace clshade {

// A scene, mesh, texture, G-buffer or parameter the user gave is wrong. Exit code 2.
class InputError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

// A command-line option or its value is wrong: bad input (exit code 2) that main() reports
// with a pointer to --help.
class UsageError : public InputError {
public:
    using InputError::InputError;
};

// No usable OpenCL platform or device, or a kernel failed to build. Exit code 3.
class DeviceError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

// Builds a message from streamable parts: input_error("scene.json: ", field, ": ", value).
template <typename... Parts>
[[nodiscard]] InputError input_error(const Parts&... parts)
{
    std::ostringstream message;
    (message << ... << parts);
    return InputError(message.str());
}

// input_error for a command-line option: usage_error("--device: got ", text, ...).
template <typename... Parts>
[[nodiscard]] UsageError usage_error(const Parts&... parts)
{
    return UsageError(input_error(parts...).what());
}

[[noreturn]] inline void check_failed(const char* expression, const char* file, int line,
                                      const std::string& detail)
{
    std::fprintf(stderr, "clshade: internal error: CHECK(%s) failed at %s:%d%s%s\n", expression,
                 file, line, detail.empty() ? "" : ": ", detail.c_str());
    std::abort();
}

} // namespace clshade

// Always on: a violated precondition is a bug, reported with the condition's text.
#define CLS_CHECK(condition)                                                                   \
    do {                                                                                       \
        if (!(condition))                                                                      \
            ::clshade::check_failed(#condition, __FILE__, __LINE__, {});                       \
    } while (0)

// Like CLS_CHECK for a comparison, printing both operands.
#define CLS_CHECK_OP(a, op, b)                                                                 \
    do {                                                                                       \
        const auto& cls_a_ = (a);                                                              \
        const auto& cls_b_ = (b);                                                              \
        if (!(cls_a_ op cls_b_)) {                                                             \
            std::ostringstream cls_detail_;                                                    \
            cls_detail_ << cls_a_ << " vs " << cls_b_;                                         \
            ::clshade::check_failed(#a " " #op " " #b, __FILE__, __LINE__, cls_detail_.str()); \
        }                                                                                      \
    } while (0)
