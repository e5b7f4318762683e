#include "host/opencl/kernel_sources.h"

#include <algorithm>
#include <cctype>
#include <cstdlib>
#include <fstream>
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

// The header of a line `#include "x.h"` (x of letters, digits and underscores; blanks may
// follow), else empty.
std::string_view included_header(std::string_view line)
{
    constexpr std::string_view start = "#include \"";
    if (line.substr(0, start.size()) != start)
        return {};
    const std::string_view rest = line.substr(start.size());
    const size_t quote = rest.find('"');
    if (quote == std::string_view::npos || rest.find_first_not_of(" \t\r\v\f", quote + 1) != std::string_view::npos)
        return {};
    const std::string_view header = rest.substr(0, quote);
    const bool word = header.size() > 2 && header.substr(header.size() - 2) == ".h" &&
                      std::all_of(header.begin(), header.end() - 2, [](char c) {
                          return std::isalnum(static_cast<unsigned char>(c)) || c == '_';
                      });
    return word ? header : std::string_view();
}

// Whether `line` closes or switches a conditional block (#else, #elif, #endif).
bool ends_conditional_block(std::string_view line)
{
    const size_t hash = line.find_first_not_of(" \t");
    if (hash == std::string_view::npos || line[hash] != '#')
        return false;
    const size_t word = line.find_first_not_of(" \t", hash + 1);
    if (word == std::string_view::npos)
        return false;
    const std::string_view directive = line.substr(word);
    return directive.rfind("endif", 0) == 0 || directive.rfind("else", 0) == 0 || directive.rfind("elif", 0) == 0;
}

// Appends kernels/`name` with each `#include "x.h"` line replaced by x.h's own expansion
// between #line markers (headers that include headers nest; their include guards keep a
// header included twice to one copy). The marker after a header lies inside the header's
// conditional block where the include does (#ifdef CLS_TEXTURES ... #endif), and the
// compiler skips it with the block; so every #else, #elif and #endif of the file is
// followed by a marker too, and the lines after a skipped header keep their numbers.
void append_expanded(std::string_view name, std::ostringstream& out)
{
    std::istringstream in(read_kernel_file(name));
    out << "#line 1 \"kernels/" << name << "\"\n";
    std::string line;
    int number = 0;
    while (std::getline(in, line)) {
        ++number;
        if (const std::string_view header = included_header(line); !header.empty()) {
            append_expanded(header, out);
            out << "\n#line " << number + 1 << " \"kernels/" << name << "\"\n";
        } else if (ends_conditional_block(line) && line.find('\\') == std::string::npos) {
            out << line << "\n#line " << number + 1 << " \"kernels/" << name << "\"\n";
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
