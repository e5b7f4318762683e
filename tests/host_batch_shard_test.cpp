// --shard slurm: a Slurm job array task's shard from SLURM_ARRAY_TASK_{ID,MIN,MAX,STEP,COUNT}.
// The expected shards are worked out by hand from the array specs: the tasks of a spec,
// in id order, are shards 0..N-1 of N. The variables are those Slurm 22.05 sets (checked
// by tests/slurm/run_slurm_test.sh on a real one: a list such as 1,5,9 gets STEP 1).
#include <gtest/gtest.h>

#include <cstdlib>
#include <optional>
#include <string>
#include <vector>

#include "host/batch/batch_shard.h"
#include "host/common/errors.h"
#include "tests/test_support.h"

namespace clshade {
namespace {

using test::input_error_of;
struct Shard {
    int index, count;
};

SlurmArrayEnvironment array(long id, long min, long max, std::optional<long> step, long count)
{
    SlurmArrayEnvironment env;
    env.id = std::to_string(id);
    env.min = std::to_string(min);
    env.max = std::to_string(max);
    if (step)
        env.step = std::to_string(*step);
    env.count = std::to_string(count);
    return env;
}

Shard shard_of(const SlurmArrayEnvironment& env)
{
    Shard s{-1, -1};
    shard_from_slurm_array(env, s.index, s.count);
    return s;
}

// id -> expected shard index, for each array spec.
void expect_shards(long min, long max, std::optional<long> step, long count,
                   const std::vector<std::pair<long, int>>& expected)
{
    for (const auto& [id, index] : expected) {
        const Shard s = shard_of(array(id, min, max, step, count));
        EXPECT_EQ(s.index, index) << "task " << id << " of " << min << "-" << max << ":" << step.value_or(1);
        EXPECT_EQ(s.count, count) << "task " << id;
    }
}

TEST(SlurmShard, RangesNumberTheirTasksFromZeroWhateverTheFirstIdAndStep)
{
    expect_shards(0, 3, 1, 4, {{0, 0}, {1, 1}, {2, 2}, {3, 3}});          // --array=0-3
    expect_shards(1, 4, 1, 4, {{1, 0}, {2, 1}, {3, 2}, {4, 3}});          // --array=1-4
    expect_shards(0, 6, 2, 4, {{0, 0}, {2, 1}, {4, 2}, {6, 3}});          // --array=0-6:2
    expect_shards(5, 25, 5, 5, {{5, 0}, {10, 1}, {15, 2}, {20, 3}, {25, 4}}); // --array=5-25:5
    expect_shards(0, 6, 3, 3, {{0, 0}, {3, 1}, {6, 2}});                  // --array=0-7:3
    expect_shards(10, 12, std::nullopt, 3, {{10, 0}, {11, 1}, {12, 2}});  // STEP unset: 1
    expect_shards(7, 7, 1, 1, {{7, 0}});                                  // --array=7
}

TEST(SlurmShard, ListsThatAreNotEvenlySpacedAreRefusedWithTheValues)
{
    // --array=1,5,9 as Slurm reports it: STEP 1, so MIN + (COUNT-1)*STEP = 3, not 9.
    const std::string e = input_error_of([] { shard_of(array(5, 1, 9, 1, 3)); });
    EXPECT_NE(e.find("not evenly spaced"), std::string::npos) << e;
    EXPECT_NE(e.find("SLURM_ARRAY_TASK_ID=5"), std::string::npos) << e;
    EXPECT_NE(e.find("SLURM_ARRAY_TASK_MAX=9"), std::string::npos) << e;
    EXPECT_NE(e.find("MIN + (COUNT-1)*STEP = 3"), std::string::npos) << e;
    EXPECT_NE(input_error_of([] { shard_of(array(1, 0, 5, 1, 3)); }).find("not evenly spaced"),
              std::string::npos); // 0,1,5
    // An id that the step does not reach from MIN.
    EXPECT_NE(input_error_of([] { shard_of(array(3, 0, 6, 2, 4)); }).find("not evenly spaced"), std::string::npos);
    // An id outside [MIN, MAX].
    EXPECT_NE(input_error_of([] { shard_of(array(8, 0, 6, 2, 4)); }).find("outside the array"), std::string::npos);
    EXPECT_NE(input_error_of([] { shard_of(array(0, 1, 4, 1, 4)); }).find("outside the array"), std::string::npos);
}

TEST(SlurmShard, MissingAndMalformedVariablesAreNamed)
{
    SlurmArrayEnvironment env = array(1, 0, 3, 1, 4);
    env.id.reset();
    EXPECT_NE(input_error_of([&] { shard_of(env); }).find("SLURM_ARRAY_TASK_ID is not set"), std::string::npos);
    env = array(1, 0, 3, 1, 4);
    env.count.reset();
    EXPECT_NE(input_error_of([&] { shard_of(env); }).find("SLURM_ARRAY_TASK_COUNT is not set"), std::string::npos);
    env = array(1, 0, 3, 1, 4);
    env.max.reset();
    EXPECT_NE(input_error_of([&] { shard_of(env); }).find("SLURM_ARRAY_TASK_MAX is not set"), std::string::npos);
    for (const char* bad : {"", "x", "1.5", "2 ", "-1", "99999999999999999999"}) {
        env = array(1, 0, 3, 1, 4);
        env.id = bad;
        EXPECT_NE(input_error_of([&] { shard_of(env); }).find("SLURM_ARRAY_TASK_ID=\"" + std::string(bad) + "\""),
                  std::string::npos)
            << bad;
    }
    env = array(1, 0, 3, 1, 4);
    env.step = "0";
    EXPECT_NE(input_error_of([&] { shard_of(env); }).find("SLURM_ARRAY_TASK_STEP=\"0\", expected an integer >= 1"),
              std::string::npos);
    env = array(0, 0, 0, 1, 1);
    env.count = "0";
    EXPECT_NE(input_error_of([&] { shard_of(env); }).find("SLURM_ARRAY_TASK_COUNT=\"0\""), std::string::npos);
}

TEST(SlurmShard, TheShardOptionReadsTheEnvironmentForSlurmAndParsesIOverNOtherwise)
{
    int i = -1, n = -1;
    parse_shard_option("2/5", i, n);
    EXPECT_EQ(i, 2);
    EXPECT_EQ(n, 5);
    ::setenv("SLURM_ARRAY_TASK_ID", "4", 1);
    ::setenv("SLURM_ARRAY_TASK_MIN", "0", 1);
    ::setenv("SLURM_ARRAY_TASK_MAX", "6", 1);
    ::setenv("SLURM_ARRAY_TASK_STEP", "2", 1);
    ::setenv("SLURM_ARRAY_TASK_COUNT", "4", 1);
    parse_shard_option("slurm", i, n);
    EXPECT_EQ(i, 2);
    EXPECT_EQ(n, 4);
    ::unsetenv("SLURM_ARRAY_TASK_STEP");
    ::setenv("SLURM_ARRAY_TASK_ID", "2", 1);
    ::setenv("SLURM_ARRAY_TASK_MAX", "3", 1);
    parse_shard_option("slurm", i, n);
    EXPECT_EQ(i, 2);
    EXPECT_EQ(n, 4);
    for (const char* v : {"SLURM_ARRAY_TASK_ID", "SLURM_ARRAY_TASK_MIN", "SLURM_ARRAY_TASK_MAX", "SLURM_ARRAY_TASK_COUNT"})
        ::unsetenv(v);
    EXPECT_NE(input_error_of([&] { parse_shard_option("slurm", i, n); }).find("is not set"), std::string::npos);
}

} // namespace
} // namespace clshade
