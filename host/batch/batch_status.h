// `clshade batch JOBS.json -o OUTDIR --status`: did every job of a batch run, once?
//
// Reads every manifest in OUTDIR (manifest.jsonl and each shard's manifest-I-of-N.jsonl,
// as if merged) and sorts the job file's jobs into:
//   done       exactly one row, status "done", its output there with the recorded size
//   missing    no row in any manifest (a shard that never ran, or stopped before it)
//   not done   one row that says failed, names another output than the job file (the
//              job file changed), or whose output is gone or has another size
//   duplicated rows in more than one place: two shardings of the same folder (e.g. an
//              array rerun with another task count) or two runs of one shard at once
// Rows for job indices the job file does not have are counted as unknown. An OUTDIR that
// does not exist means that nothing ran (every task refused its shard, say): all missing. The batch is
// complete when every job is done and nothing else is reported. The resolved scene is
// not compared (a rerun does that, and reruns a job whose parameters changed).
#pragma once

#include <cstddef>
#include <filesystem>
#include <string>
#include <vector>

#include "host/batch/batch.h"

namespace clshade {

struct BatchStatus {
    struct Entry {
        size_t job;
        std::string detail; // why, for not done and duplicated; empty otherwise
    };
    size_t jobs = 0;
    std::vector<std::string> manifests; // file names read, sorted
    size_t done = 0;
    std::vector<Entry> missing, not_done, duplicated;
    size_t unknown_rows = 0;  // rows whose job index is not in the job file
    size_t unreadable_lines = 0; // lines that are not rows (cut short by a killed run)
    int shard_count = 0; // the N of the shard manifests when they all share one, else 0
    bool out_dir_missing = false; // OUTDIR does not exist: every job is missing
    bool complete() const
    {
        return done == jobs && missing.empty() && not_done.empty() && duplicated.empty() && unknown_rows == 0;
    }
};

// The status of `jobs` in `out_dir` (see the top of this file). Throws InputError when
// out_dir is there but not a readable folder.
BatchStatus batch_status(const JobFile& jobs, const std::filesystem::path& out_dir);

// The report: a summary line, then one line per job that is not done (at most
// `max_listed` of each kind, then how many more), each naming the job and its output.
std::string format_batch_status(const BatchStatus& status, const JobFile& jobs, size_t max_listed = 20);

} // namespace clshade
