// Text helpers the mesh readers share (host/mesh/mesh_obj.cpp, mesh_ply.cpp, mesh_off.cpp,
// mesh_stl.cpp): white space, tokens, and numbers checked the way the loader promises
// (decimal, finite in float), with the messages of host/mesh.h's contract.
#pragma once

#include <cfloat>
#include <charconv>
#include <climits>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <string>
#include <string_view>

#include "host/common/errors.h"

namespace clshade::mesh_text {

inline bool is_space(char c)
{
    // ' ', '\t', '\n', '\v', '\f', '\r': bits of a mask, one test for the hot loops.
    const unsigned u = static_cast<unsigned char>(c);
    return u <= 32 && ((uint64_t(1) << u) & ((uint64_t(1) << 32) | 0x3E00u)) != 0;
}

// At most 40 characters of a token, in quotes, for a message.
inline std::string quoted(std::string_view token)
{
    std::string s(token.substr(0, 40));
    return "\"" + s + (token.size() > 40 ? "...\"" : "\"");
}

// The next token of `line` from `at` (white space separated); empty at the end.
inline std::string_view next_token(std::string_view line, size_t& at)
{
    while (at < line.size() && is_space(line[at]))
        ++at;
    const size_t start = at;
    while (at < line.size() && !is_space(line[at]))
        ++at;
    return line.substr(start, at - start);
}

// The lines of a text, one at a time, numbered from 1 (a last line without '\n' counts).
class Lines {
public:
    explicit Lines(std::string_view text) : text_(text) {}
    bool next(std::string_view& line)
    {
        if (from_ >= text_.size())
            return false;
        const void* nl = std::memchr(text_.data() + from_, '\n', text_.size() - from_);
        const size_t end = nl ? static_cast<size_t>(static_cast<const char*>(nl) - text_.data()) : text_.size();
        line = text_.substr(from_, end - from_);
        from_ = end + 1;
        ++number_;
        return true;
    }
    size_t number() const { return number_; }
    // Offset of the byte after the current line's '\n'.
    size_t offset() const { return from_; }

private:
    std::string_view text_;
    size_t from_ = 0;
    size_t number_ = 0;
};

namespace detail {
// The decimal numbers most files hold ("-0.037830", "1.5e-3"), parsed exactly: at most
// 19 significant digits and a power of ten within 10^22 give the correctly rounded double
// by one multiplication or division (Clinger's fast path), as strtod would. False for any
// other token, which the caller then parses the slow way.
inline bool fast_decimal(std::string_view token, double& value)
{
    static constexpr double kPow10[23] = {1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,  1e8,  1e9,  1e10, 1e11,
                                          1e12, 1e13, 1e14, 1e15, 1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22};
    const char* p = token.data();
    const char* const end = p + token.size();
    bool negative = false;
    if (p != end && (*p == '-' || *p == '+'))
        negative = *p++ == '-';
    uint64_t mantissa = 0;
    int digits = 0, exponent = 0;
    bool any = false;
    while (p != end && *p == '0') // leading zeros are not significant
        ++p, any = true;
    for (; p != end && unsigned(*p - '0') < 10; ++p, any = true)
        if (digits < 19)
            mantissa = mantissa * 10 + unsigned(*p - '0'), ++digits;
        else
            return false;
    if (p != end && *p == '.') {
        ++p;
        for (; p != end && unsigned(*p - '0') < 10; ++p, any = true) {
            if (mantissa == 0 && *p == '0') {
                --exponent; // zeros after the point and before the first digit
                continue;
            }
            if (digits >= 19)
                return false;
            mantissa = mantissa * 10 + unsigned(*p - '0'), ++digits, --exponent;
        }
    }
    if (!any)
        return false;
    if (p != end && (*p == 'e' || *p == 'E')) {
        ++p;
        bool negative_exponent = false;
        if (p != end && (*p == '-' || *p == '+'))
            negative_exponent = *p++ == '-';
        if (p == end)
            return false;
        int e = 0;
        for (; p != end && unsigned(*p - '0') < 10; ++p) {
            if (e > 10000)
                return false;
            e = e * 10 + (*p - '0');
        }
        exponent += negative_exponent ? -e : e;
    }
    if (p != end || mantissa > (uint64_t(1) << 53))
        return false;
    double v = static_cast<double>(mantissa);
    if (mantissa == 0)
        v = 0;
    else if (exponent < -22 || exponent > 22)
        return false;
    else
        v = exponent < 0 ? v / kPow10[-exponent] : v * kPow10[exponent];
    value = negative ? -v : v;
    return true;
}

inline bool decimal_chars_only(std::string_view token)
{
    for (char c : token)
        if (!((c >= '0' && c <= '9') || c == '+' || c == '-' || c == '.' || c == 'e' || c == 'E'))
            return false;
    return true;
}
} // namespace detail

// A coordinate as the mesh stores it (float): throws unless the whole token is a decimal
// number that is finite in float. where() names the place (built only for the message).
// The rules and their order are those of strtod on the whole token: not a number, then
// not finite (nan, inf, beyond FLT_MAX), then not decimal (hexadecimal "0x1p3", which
// strtod reads but a stream reader would not).
template <typename Where>
double checked_coordinate(std::string_view token, Where where)
{
    double fast = 0;
    if (detail::fast_decimal(token, fast))
        return fast; // finite and within float's range (at most 2^53 x 10^22)
    if (detail::decimal_chars_only(token)) {
        // from_chars does not take a leading '+'; strtod does, once.
        std::string_view digits = token;
        if (!digits.empty() && digits[0] == '+' && (digits.size() == 1 || (digits[1] != '+' && digits[1] != '-')))
            digits.remove_prefix(1);
        double value = 0;
        const auto [end, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), value);
        if (ec == std::errc() && end == digits.data() + digits.size()) {
            if (std::fabs(value) > FLT_MAX)
                throw input_error(where(), ": ", quoted(token),
                                  " is not finite (as a float), expected a finite number");
            return value;
        }
        if (ec != std::errc::result_out_of_range)
            throw input_error(where(), ": ", quoted(token), " is not a number, expected a finite number");
        // Out of double's range (1e999, 1e-999): strtod below says which.
    }
    const std::string copy(token); // null-terminated
    char* end = nullptr;
    const double value = std::strtod(copy.c_str(), &end);
    if (end != copy.c_str() + copy.size())
        throw input_error(where(), ": ", quoted(token), " is not a number, expected a finite number");
    if (!std::isfinite(value) || std::fabs(value) > FLT_MAX)
        throw input_error(where(), ": ", quoted(token), " is not finite (as a float), expected a finite number");
    if (!detail::decimal_chars_only(token))
        throw input_error(where(), ": ", quoted(token),
                          " is not a decimal number, expected digits, sign, "
                          "point and exponent only");
    return value;
}

// A whole number token as strtoll reads it (an optional sign, decimal digits); false when
// the token is not all of one. Saturates at the limits of long long, as strtoll does,
// and says so through `overflow`.
inline bool parse_integer(std::string_view token, long long& value, bool* overflow = nullptr)
{
    if (overflow)
        *overflow = false;
    std::string_view digits = token;
    if (!digits.empty() && digits[0] == '+')
        digits.remove_prefix(1);
    if (digits.empty() || (digits.size() < token.size() && (digits[0] == '+' || digits[0] == '-')))
        return false;
    const auto [end, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), value);
    if (end != digits.data() + digits.size())
        return false;
    if (ec == std::errc::result_out_of_range) {
        value = digits[0] == '-' ? LLONG_MIN : LLONG_MAX;
        if (overflow)
            *overflow = true;
        return true;
    }
    return ec == std::errc();
}

} // namespace clshade::mesh_text
