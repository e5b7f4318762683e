#include "host/opencl/kernel_sources.h"

#include <cstdlib>
#include <fstream>
#include <regex>
#include <sstream>

#include "host/common/errors.h"

namespace clshade {
namespace {

std::string read_kernel_file(std::string_view name)
{
    if (const char* dir = std::getenv("CLSHADE_KERNEL_DIR"); dir != nullptr && *dir != '\0') {
        std::string path = std::string(dir) + "/" + std::string(name);
        std::ifstream in(path, std::ios::binary);
        if (!in)
            throw input_error(path, ": cannot read kernel file (CLSHADE_KERNEL_DIR is set to '",
                              dir, "')");
        std::ostringstream text;
        text << in.rdbuf();
        return text.str();
    }
    std::string_view text = embedded_kernel_file(name);
    CLS_CHECK(!text.empty());
    return std::string(text);
}

// Appends kernels/`name` with each `#include "x.h"` line replaced by x.h's own expansion
// between #line markers (headers that include headers nest; their include guards keep a
// header included twice to one copy).
void append_expanded(std::string_view name, std::ostringstream& out)
{
    static const std::regex include_line(R"re(^#include "([A-Za-z0-9_]+\.h)"\s*$)re");
    std::istringstream in(read_kernel_file(name));
    out << "#line 1 \"kernels/" << name << "\"\n";
    std::string line;
    int number = 0;
    while (std::getline(in, line)) {
        ++number;
        std::smatch match;
        if (std::regex_match(line, match, include_line)) {
            append_expanded(match[1].str(), out);
            out << "\n#line " << number + 1 << " \"kernels/" << name << "\"\n";
        } else {
            out << line << '\n';
        }
    }
}

} // namespace

std::string kernel_program_source(std::string_view name)
{
    std::ostringstream out;
    append_expanded(name, out);
    return out.str();
}

} // namespace clshade
