// `clshade batch`: many renders of variations of one scene, cheap, observable, resumable.
//
// A job file names a base scene and a list of jobs; each job overrides fields of the
// scene's JSON and names its output image:
//
//   {"scene": "base.json",                      // relative to the job file, or inline {...}
//    "set": {"image.width": 96},                // optional: overrides for every job
//    "jobs": [{"output": "a.png", "set": {"lights.0.position": [2, 2, 2, 1]}},
//             {"output": "b.exr", "set": {"/materials/0/Kd": [1, 0, 0, 0],
//                                          "shading.precision": "fast"}}]}
//
// An override key is a JSON pointer ("/lights/0/position") or a dotted path
// ("lights.0.position"), as host/scene/scene_overrides.h describes. The result is
// validated as a scene file (parse_scene); paths in it resolve against the base scene's
// folder. With --jobs-from-stdin, further jobs are read from standard input, one JSON
// object per line.
//
// The run (run_batch): each kernel variant is built once (the runtime's program cache);
// jobs with the same geometry (image size, camera, objects, shading space, the materials'
// names and rasterization fields) are run together and rasterized once, the G-buffer being
// reused for every lighting or material variation. The stages overlap: one thread
// resolves jobs and rasterizes the next geometry, the calling thread shades (OpenCL), and
// a writer per core (up to 4) encodes and writes the images (PNG encoding costs several
// times the shading), each stage at most a few jobs ahead of the next.
//
// OUTDIR/manifest.jsonl (manifest-I-of-N.jsonl for --shard I/N) gets one JSON line per
// job as it finishes: its index, overrides, output, status, times, whether the G-buffer
// was reused, the hash of its resolved scene (with the sizes and times of the meshes, MTL
// files and images it reads, and its warnings), and with --reference its error against the
// double-precision reference, and its scene's warnings (host/scene/warnings.h; with
// --strict such a job fails). A compare-mode job also writes its per-vertex image and
// heat map beside its output (compare_outputs, host/render/renderer.h), listed in its row
// as vertex_output and diff_output. Outputs are written to a temporary name and renamed. A
// rerun skips the jobs whose manifest row says done with the same hash and whose output
// is there with the recorded size (with --reference: and whose row has the reference
// figures; --reference is not part of the hash), reruns the others, and rewrites the
// manifest so that every job is listed once. A failed job is recorded and the batch goes on. SIGINT or
// SIGTERM stops after the job being shaded (a second one kills at once).
#pragma once

#include "host/opencl/engine_layer.h"

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <istream>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "host/image/image_encode.h"
#include "host/scene/scene_overrides.h"

namespace clshade {

struct BatchJob {
    size_t index = 0;   // position in the job list (file jobs, then stdin jobs)
    std::string where;  // "jobs[3]" or "stdin line 4", for messages
    std::string output; // relative to OUTDIR, ends in .png or .exr
    nlohmann::json set = nlohmann::json::object(); // the job's own overrides
};

struct JobFile {
    std::filesystem::path file;     // the job file, for messages
    std::filesystem::path base_dir; // where the scene's relative paths resolve
    nlohmann::json scene;           // the base scene document
    nlohmann::json set = nlohmann::json::object(); // overrides for every job
    std::vector<BatchJob> jobs;
};

// Reads and checks a job file (its structure; overrides are checked per job when they
// are applied). `more_jobs`, when not null, supplies further jobs, one JSON object a line.
// Throws InputError naming the file (or "stdin line N"), the field and the value.
JobFile load_job_file(const std::filesystem::path& file, std::istream* more_jobs = nullptr);

// Parses "I/N" (0 <= I < N) for --shard; throws InputError.
void parse_shard(const std::string& text, int& index, int& count);

// The manifest's file name for a shard: manifest.jsonl, or manifest-I-of-N.jsonl.
std::string manifest_name(int shard_index, int shard_count);

// manifest_name's inverse: the shard count a manifest's file name says (1 for
// manifest.jsonl, N for manifest-I-of-N.jsonl with decimal I and N), or 0 for any other name.
int manifest_shard_count(std::string_view file_name);

struct BatchOptions {
    std::filesystem::path jobs_file;
    std::filesystem::path out_dir;
    int shard_index = 0, shard_count = 1;
    bool jobs_from_stdin = false;
    bool reference = false;
    bool strict = false; // a job whose scene has warnings fails (host/scene/warnings.h)
    int device = -1;
    size_t max_memory = size_t(8) << 30; // bounds G-buffers and meshes
    int progress = -1; // -1: a bar when stdout is a terminal; 0: log lines; 1: bar
    Compression compression = Compression::Fast; // the images' encoding (host/image/image_encode.h)
};

struct BatchSummary {
    size_t jobs = 0;       // in this shard
    size_t skipped = 0;    // already done (resumed)
    size_t done = 0;       // rendered in this run
    size_t failed = 0;
    size_t rasterized = 0; // G-buffers rasterized (the other jobs reused one)
    bool interrupted = false; // stopped by SIGINT/SIGTERM before the end
    double seconds = 0;
    std::filesystem::path manifest;
};

// Runs a batch (see the top of this file). Throws InputError for a bad job file or
// output folder and DeviceError when no OpenCL device opens; a job's own failure is
// recorded in the manifest and counted in the summary.
BatchSummary run_batch(const BatchOptions& options);

} // namespace clshade
