// clshade's program cache (host/opencl/program_cache.h) on its own: an entry is found only
// under exactly the key it was stored with, a damaged or foreign file is a miss, and a
// cache that cannot write says so without throwing.
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "host/opencl/driver_cache.h"
#include "host/opencl/program_cache.h"
#include "tests/test_support.h"

namespace clshade {
namespace {

namespace fs = std::filesystem;

const std::vector<unsigned char> kBinary = {'p', 'o', 'c', 'l', 0, 1, 2, 255, '\n', 7};

TEST(ProgramCache, FindsTheBinaryUnderItsExactKeyOnly)
{
    const ProgramCache cache(test::temp_dir() / "cache");
    const std::string key = ProgramCache::key("PoCL | cpu", "-DA", "kernel void k() {}");
    EXPECT_FALSE(cache.find(key));
    ASSERT_TRUE(cache.store(key, kBinary));
    ASSERT_TRUE(cache.find(key));
    EXPECT_EQ(*cache.find(key), kBinary);
    // Each part of the key matters, and a key of the same length differing in one byte too.
    EXPECT_FALSE(cache.find(ProgramCache::key("PoCL | gpu", "-DA", "kernel void k() {}")));
    EXPECT_FALSE(cache.find(ProgramCache::key("PoCL | cpu", "-DB", "kernel void k() {}")));
    EXPECT_FALSE(cache.find(ProgramCache::key("PoCL | cpu", "-DA", "kernel void j() {}")));
    // Storing again replaces the entry whole.
    const std::vector<unsigned char> other(5000, 'x');
    ASSERT_TRUE(cache.store(key, other));
    EXPECT_EQ(*cache.find(key), other);
}

TEST(ProgramCache, AnEntryWhoseFileHoldsAnotherKeyIsAMiss)
{
    // Two keys whose entry file is the same (as a hash collision would make it): the file
    // keeps the whole key, so the second key does not get the first key's binary.
    const ProgramCache cache(test::temp_dir() / "cache");
    const std::string a = ProgramCache::key("d", "", "a"), b = ProgramCache::key("d", "", "b");
    ASSERT_TRUE(cache.store(a, kBinary));
    fs::rename(cache.entry(a), cache.entry(b));
    EXPECT_FALSE(cache.find(b));
    EXPECT_FALSE(cache.find(a));
}

std::string flip_last(std::string bytes)
{
    bytes.back() ^= 1;
    return bytes;
}

// A file cut short, lengthened, empty, with an impossible length, another format's
// header, a binary with one bit flipped (the checksum's case), or a header claiming an
// exabyte binary (refused from the file's size, before any allocation).
TEST(ProgramCache, DamagedFilesAreMisses)
{
    const ProgramCache cache(test::temp_dir() / "cache");
    const std::string key = ProgramCache::key("d", "-O", "source");
    ASSERT_TRUE(cache.store(key, kBinary));
    const std::string whole = test::read_file(cache.entry(key));
    ASSERT_FALSE(whole.empty());
    for (const std::string& damaged :
         {whole.substr(0, whole.size() - 1), whole + "x", std::string(), std::string("clshade program 1 9999999999"),
          "clshade program 2" + whole.substr(17), flip_last(whole),
          "clshade program 1 " + std::to_string(key.size()) + " 1152921504606846976 0\n" + key}) {
        test::write_file(cache.entry(key), damaged);
        EXPECT_FALSE(cache.find(key)) << damaged.size() << " bytes";
    }
    test::write_file(cache.entry(key), whole);
    EXPECT_TRUE(cache.find(key));
}

TEST(ProgramCache, AFolderThatCannotBeMadeIsAMissNotAnError)
{
    const fs::path file = test::write_file(test::temp_dir() / "not-a-folder", "x");
    const ProgramCache cache(file / "cache"); // under a plain file: never a folder
    EXPECT_FALSE(cache.store("k", kBinary));
    EXPECT_FALSE(cache.find("k"));
    EXPECT_TRUE(fs::is_regular_file(file));
}

// Sets an environment variable (or unsets it: nullptr) for a scope, then puts it back.
class ScopedEnv {
public:
    ScopedEnv(const char* name, const char* value) : name_(name)
    {
        const char* old = std::getenv(name);
        had_ = old != nullptr;
        old_ = had_ ? old : "";
        value ? setenv(name, value, 1) : unsetenv(name);
    }
    ~ScopedEnv() { had_ ? setenv(name_, old_.c_str(), 1) : unsetenv(name_); }

private:
    const char* name_;
    bool had_;
    std::string old_;
};

TEST(ProgramCache, TheEnvironmentNamesTheFolderOrTurnsItOff)
{
    {
        ScopedEnv dir("CLSHADE_CACHE_DIR", "/somewhere/else");
        EXPECT_EQ(ProgramCache().folder(), fs::path("/somewhere/else/programs"));
    }
    {
        ScopedEnv dir("CLSHADE_CACHE_DIR", "off");
        EXPECT_FALSE(ProgramCache().on());
    }
    ScopedEnv dir("CLSHADE_CACHE_DIR", nullptr);
    {
        ScopedEnv xdg("XDG_CACHE_HOME", "/xdg");
        EXPECT_EQ(ProgramCache().folder(), fs::path("/xdg/clshade/programs"));
    }
    ScopedEnv xdg("XDG_CACHE_HOME", nullptr);
    ScopedEnv home("HOME", "/home/someone");
    EXPECT_EQ(ProgramCache().folder(), fs::path("/home/someone/.cache/clshade/programs"));
}

// The label of a render's builds (builds, compiled, PoCL's hits, program-cache hits).
TEST(KernelCacheState, EachMixOfBuildsHasItsLabel)
{
    EXPECT_EQ(kernel_cache_state(0, 0, 0, 0), "reused");
    EXPECT_EQ(kernel_cache_state(1, 1, 0, 0), "compiled");
    EXPECT_EQ(kernel_cache_state(2, 1, 0, 1), "compiled");     // one compile is enough
    EXPECT_EQ(kernel_cache_state(2, 0, 0, 2), "program_cache");
    EXPECT_EQ(kernel_cache_state(1, 0, 1, 0), "driver_cache");
    EXPECT_EQ(kernel_cache_state(2, 0, 1, 1), "driver_cache"); // every build from a cache
    EXPECT_EQ(kernel_cache_state(2, 0, 0, 1), "built");        // one the probe could not tell
    EXPECT_EQ(kernel_cache_state(1, 0, 0, 0), "built");
}

} // namespace
} // namespace clshade
