// Which shard of a batch a task runs: `--shard I/N`, or `--shard slurm`, where a Slurm
// job array's own numbers say it.
//
// Slurm gives every task of `sbatch --array=SPEC` its id and the array's shape:
// SLURM_ARRAY_TASK_ID, _MIN, _MAX, _COUNT and _STEP (the step of an A-B:S range; 1 for a
// plain range and for a list such as 1,5,9). The task's shard is
//
//   I = (ID - MIN) / STEP,   N = COUNT
//
// which numbers the tasks 0..N-1 whatever the array's first id and step: --array=0-3,
// 1-4 and 0-6:2 all give 0/4 .. 3/4. That holds only for evenly spaced ids, so the shard
// is refused unless MIN + (COUNT - 1) * STEP == MAX and STEP divides ID - MIN: a list such
// as --array=1,5,9 (Slurm reports STEP 1 for it) or 0,1,5 has no such numbering.
#pragma once

#include <optional>
#include <string>

namespace clshade {

// The SLURM_ARRAY_TASK_* variables as the environment has them (absent: nullopt).
struct SlurmArrayEnvironment {
    std::optional<std::string> id, min, max, step, count;
};

// Reads SLURM_ARRAY_TASK_{ID,MIN,MAX,STEP,COUNT} from this process's environment.
SlurmArrayEnvironment slurm_array_environment();

// The shard (index I of count N) of the task `env` describes, as above. STEP defaults
// to 1 when unset; the others are required. Throws InputError naming the variables and
// their values when one is missing or not an integer, or the ids are not evenly spaced.
void shard_from_slurm_array(const SlurmArrayEnvironment& env, int& index, int& count);

// --shard's value: "slurm" (shard_from_slurm_array on this process's environment) or
// "I/N" (parse_shard). Throws InputError.
void parse_shard_option(const std::string& text, int& index, int& count);

} // namespace clshade
