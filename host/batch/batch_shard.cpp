#include "host/batch/batch_shard.h"

#include <cerrno>
#include <climits>
#include <cstdlib>

#include "host/batch/batch.h"
#include "host/common/errors.h"

namespace clshade {
namespace {

// The variables as "NAME=value, ...", for messages.
std::string described(const SlurmArrayEnvironment& env)
{
    auto one = [](const char* name, const std::optional<std::string>& v) {
        return std::string(name) + "=" + (v ? *v : "(unset)");
    };
    return one("SLURM_ARRAY_TASK_ID", env.id) + ", " + one("SLURM_ARRAY_TASK_MIN", env.min) + ", " +
           one("SLURM_ARRAY_TASK_MAX", env.max) + ", " + one("SLURM_ARRAY_TASK_STEP", env.step) + ", " +
           one("SLURM_ARRAY_TASK_COUNT", env.count);
}

// A decimal integer in [lowest, INT_MAX], the whole text.
long integer(const std::optional<std::string>& text, const char* name, long lowest,
             const SlurmArrayEnvironment& env)
{
    if (!text)
        throw input_error("--shard slurm: ", name, " is not set (", described(env),
                          "), expected to run as a task of a Slurm job array (sbatch --array=...)");
    errno = 0;
    char* end = nullptr;
    const long v = std::strtol(text->c_str(), &end, 10);
    if (text->empty() || *end != '\0' || errno == ERANGE || v < lowest || v > INT_MAX)
        throw input_error("--shard slurm: ", name, "=\"", *text, "\", expected an integer >= ", lowest,
                          " (", described(env), ")");
    return v;
}

std::optional<std::string> variable(const char* name)
{
    const char* v = std::getenv(name);
    return v ? std::optional<std::string>(v) : std::nullopt;
}

} // namespace

SlurmArrayEnvironment slurm_array_environment()
{
    return {variable("SLURM_ARRAY_TASK_ID"), variable("SLURM_ARRAY_TASK_MIN"), variable("SLURM_ARRAY_TASK_MAX"),
            variable("SLURM_ARRAY_TASK_STEP"), variable("SLURM_ARRAY_TASK_COUNT")};
}

void shard_from_slurm_array(const SlurmArrayEnvironment& env, int& index, int& count)
{
    const long id = integer(env.id, "SLURM_ARRAY_TASK_ID", 0, env);
    const long min = integer(env.min, "SLURM_ARRAY_TASK_MIN", 0, env);
    const long max = integer(env.max, "SLURM_ARRAY_TASK_MAX", 0, env);
    const long step = env.step ? integer(env.step, "SLURM_ARRAY_TASK_STEP", 1, env) : 1;
    const long n = integer(env.count, "SLURM_ARRAY_TASK_COUNT", 1, env);
    if (id < min || id > max)
        throw input_error("--shard slurm: the task id is outside the array (", described(env),
                          "), expected MIN <= ID <= MAX");
    // long long: (COUNT - 1) * STEP of two ints cannot overflow it.
    const long long last = min + static_cast<long long>(n - 1) * step;
    if (last != max || (id - min) % step != 0)
        throw input_error("--shard slurm: the array's task ids are not evenly spaced (", described(env),
                          "; MIN + (COUNT-1)*STEP = ", last, ", not MAX), expected an array given as a "
                          "range A-B or A-B:S (e.g. --array=0-15 or --array=0-30:2), not a list such as 1,5,9");
    index = static_cast<int>((id - min) / step);
    count = static_cast<int>(n);
}

void parse_shard_option(const std::string& text, int& index, int& count)
{
    if (text == "slurm")
        shard_from_slurm_array(slurm_array_environment(), index, count);
    else
        parse_shard(text, index, count);
}

} // namespace clshade
