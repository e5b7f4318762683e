// Text helpers the mesh readers share (host/mesh_obj.cpp, mesh_ply.cpp, mesh_off.cpp,
// mesh_stl.cpp): white space, tokens, and numbers checked the way the loader promises
// (decimal, finite in float), with the messages of host/mesh.h's contract.
#pragma once

#include <cfloat>
#include <charconv>
#include <climits>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <string>
#include <string_view>

#include "host/errors.h"

namespace clshade::mesh_text {

inline bool is_space(char c)
{
    return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\v' || c == '\f';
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
    if (detail::decimal_chars_only(token)) {
        // from_chars does not take a leading '+'; strtod does, once.
        std::string_view digits = token;
        if (!digits.empty() && digits[0] == '+' && (digits.size() == 1 || (digits[1] != '+' && digits[1] != '-')))
            digits.remove_prefix(1);
        double value = 0;
        const auto [end, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), value);
        if (ec == std::errc() && end == digits.data() + digits.size()) {
            if (std::fabs(value) > FLT_MAX)
                throw input_error(where(), ": ", quoted(token), " is not finite (as a float), expected a finite number");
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
        throw input_error(where(), ": ", quoted(token), " is not a decimal number, expected digits, sign, "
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
