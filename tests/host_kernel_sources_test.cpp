// The expanded kernel sources (host/opencl/kernel_sources.h) and the device options
// (host/opencl/device_options.h), without a device.
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "host/common/errors.h"
#include "host/opencl/device_options.h"
#include "host/opencl/kernel_sources.h"
#include "tests/test_support.h"

namespace clshade {
namespace {

std::vector<std::string> lines_of(const std::string& text)
{
    std::vector<std::string> out;
    std::istringstream in(text);
    for (std::string line; std::getline(in, line);)
        out.push_back(line);
    return out;
}

// A header included inside #if ... #endif (shade_pixels.cl: texture_sampling.h with
// CLS_TEXTURES) is skipped with its block, and so is the #line marker after it: each
// #else, #elif and #endif of the file must be followed by a marker naming the file's next
// line, counted here on the file itself.
TEST(KernelSources, EveryConditionalEndIsFollowedByTheFilesNextLine)
{
    for (const char* file : {"shade_pixels.cl", "shade_vertices.cl", "shading_model.h", "surface_mapping.h"}) {
        std::ifstream in(test::source_dir() / "kernels" / file);
        ASSERT_TRUE(in) << file;
        std::stringstream text;
        text << in.rdbuf();
        const std::vector<std::string> original = lines_of(text.str());
        const std::string expanded = kernel_program_source(file);
        int checked = 0;
        for (size_t i = 0; i < original.size(); ++i) {
            const std::string& line = original[i];
            if (line.rfind("#endif", 0) != 0 && line.rfind("#else", 0) != 0 && line.rfind("#elif", 0) != 0)
                continue;
            const std::string marked =
                line + "\n#line " + std::to_string(i + 2) + " \"kernels/" + file + "\"\n";
            EXPECT_NE(expanded.find(marked), std::string::npos) << file << ":" << i + 1 << ": " << line;
            ++checked;
        }
        EXPECT_GT(checked, 0) << file;
    }
}

// The line after a conditionally included header keeps its number: the marker after the
// #endif that closes `#if defined(CLS_TEXTURES) ...` in shade_pixels.cl.
TEST(KernelSources, TheLineAfterASkippedHeaderKeepsItsNumber)
{
    const std::vector<std::string> expanded = lines_of(kernel_program_source("shade_pixels.cl"));
    size_t include = expanded.size();
    for (size_t i = 0; i < expanded.size(); ++i)
        if (expanded[i] == "#line 1 \"kernels/texture_sampling.h\"")
            include = i;
    ASSERT_LT(include, expanded.size());
    // After the header's text and its own closing marker comes the file's #endif, then a
    // marker for the line after that #endif.
    size_t endif = include;
    while (endif < expanded.size() && expanded[endif] != "#endif")
        ++endif;
    for (; endif < expanded.size(); ++endif)
        if (expanded[endif] == "#endif" && endif + 1 < expanded.size() &&
            expanded[endif + 1].rfind("#line ", 0) == 0 && expanded[endif + 1].find("shade_pixels.cl") != std::string::npos)
            break;
    ASSERT_LT(endif + 1, expanded.size());
    std::ifstream in(test::source_dir() / "kernels" / "shade_pixels.cl");
    std::stringstream text;
    text << in.rdbuf();
    const std::vector<std::string> original = lines_of(text.str());
    const int next = std::stoi(expanded[endif + 1].substr(6));
    ASSERT_GE(next, 2);
    ASSERT_LE(next, static_cast<int>(original.size()));
    EXPECT_EQ(original[next - 2], "#endif");
    EXPECT_EQ(original[next - 1], expanded[endif + 2]);
}

TEST(DeviceOptions, OclgrindGetsTheAnyAllFallbackAndCopiedInputs)
{
    unsetenv("CLSHADE_KERNEL_WARNINGS");
    const DeviceOptions oclgrind = device_options("Oclgrind");
    EXPECT_EQ(oclgrind.build, " -DCLS_NO_VECTOR_REDUCE");
    EXPECT_TRUE(oclgrind.copy_inputs);
    const DeviceOptions pocl = device_options("Portable Computing Language");
    EXPECT_EQ(pocl.build, "");
    EXPECT_FALSE(pocl.copy_inputs);
}

TEST(DeviceOptions, StrictWarningsAddWerrorAndABadValueIsRefused)
{
    setenv("CLSHADE_KERNEL_WARNINGS", "strict", 1);
    EXPECT_EQ(device_options("Portable Computing Language").build, " -Werror -DCLS_STRICT_WARNINGS");
    EXPECT_EQ(device_options("Oclgrind").build, " -DCLS_NO_VECTOR_REDUCE -Werror -DCLS_STRICT_WARNINGS");
    setenv("CLSHADE_KERNEL_WARNINGS", "loud", 1);
    try {
        (void)device_options("Oclgrind");
        ADD_FAILURE() << "expected an InputError";
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("CLSHADE_KERNEL_WARNINGS: got \"loud\""), std::string::npos) << e.what();
    }
    unsetenv("CLSHADE_KERNEL_WARNINGS");
}

} // namespace
} // namespace clshade
