// clshade's program cache (host/opencl/program_cache.h) on its own: an entry is found only
// under exactly the key it was stored with, a damaged or foreign file is a miss, a cache
// that cannot write says so without throwing, and the folder keeps to its size by
// removing the least recently used entries.
#include <chrono>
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
         {whole.substr(0, whole.size() - 1), whole + "x", std::string(), std::string(ProgramCache::kMagic) + " 9999999999",
          "clshade program 9" + whole.substr(17), flip_last(whole),
          std::string(ProgramCache::kMagic) + " " + std::to_string(key.size()) + " 1152921504606846976 0\n" + key}) {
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

TEST(ProgramCache, StoringBeyondItsSizeRemovesTheLeastRecentlyUsedEntries)
{
    const fs::path folder = test::temp_dir() / "cache";
    const std::string a = ProgramCache::key("d", "", "a"), b = ProgramCache::key("d", "", "b"),
                      c = ProgramCache::key("d", "", "c");
    const std::vector<unsigned char> binary(1000, 'x'); // every entry the same size
    ASSERT_TRUE(ProgramCache(folder).store(a, binary));
    const uintmax_t entry_bytes = fs::file_size(ProgramCache(folder).entry(a));

    const ProgramCache cache(folder, entry_bytes * 5 / 2); // room for two entries
    ASSERT_TRUE(cache.store(b, binary));
    EXPECT_TRUE(fs::exists(cache.entry(a)));
    const auto now = fs::file_time_type::clock::now();
    fs::last_write_time(cache.entry(a), now - std::chrono::seconds(300));
    fs::last_write_time(cache.entry(b), now - std::chrono::seconds(200));
    // Finding a makes it the most recently used: storing c removes b, the oldest.
    ASSERT_TRUE(cache.find(a));
    ASSERT_TRUE(cache.store(c, binary));
    EXPECT_TRUE(cache.find(a));
    EXPECT_FALSE(fs::exists(cache.entry(b)));
    EXPECT_TRUE(cache.find(c));

    // An entry larger than the whole size is kept, alone: the one just stored never goes.
    const std::string d = ProgramCache::key("d", "", "d");
    ASSERT_TRUE(cache.store(d, std::vector<unsigned char>(entry_bytes * 3, 'y')));
    EXPECT_TRUE(cache.find(d));
    EXPECT_FALSE(fs::exists(cache.entry(a)));
    EXPECT_FALSE(fs::exists(cache.entry(c)));
}

TEST(ProgramCache, AStoreRemovesTemporaryFilesLeftAnHourAgoOnly)
{
    const ProgramCache cache(test::temp_dir() / "cache");
    const fs::path stale = test::write_file(cache.folder() / "00000000000000aa.bin.tmp.host.1.0", "half");
    const fs::path fresh = test::write_file(cache.folder() / "00000000000000bb.bin.tmp.host.2.0", "half");
    const fs::path other = test::write_file(cache.folder() / "notes.txt", "not an entry");
    fs::last_write_time(stale, fs::file_time_type::clock::now() - std::chrono::minutes(61));
    fs::last_write_time(other, fs::file_time_type::clock::now() - std::chrono::hours(48));
    ASSERT_TRUE(cache.store(ProgramCache::key("d", "", "a"), kBinary));
    EXPECT_FALSE(fs::exists(stale));
    EXPECT_TRUE(fs::exists(fresh)); // another process may be writing it
    EXPECT_TRUE(fs::exists(other));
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
