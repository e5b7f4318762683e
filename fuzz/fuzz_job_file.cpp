// A batch job file on arbitrary bytes: load_job_file, then every job's overrides applied
// to the base scene and the result parsed as a scene, as `clshade batch` does. Each step
// must succeed or throw InputError.
#include <cstdint>

#include <nlohmann/json.hpp>

#include "fuzz/fuzz_support.h"
#include "host/batch/batch.h"
#include "host/common/errors.h"
#include "host/scene/scene.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size)
{
    const std::filesystem::path file = clshade::fuzz::input_file(data, size, ".json");
    clshade::JobFile jobs;
    try {
        jobs = clshade::load_job_file(file);
    } catch (const clshade::InputError&) {
        return 0;
    }
    for (const clshade::BatchJob& job : jobs.jobs) {
        try {
            nlohmann::json scene = clshade::apply_overrides(jobs.scene, jobs.set, "set");
            scene = clshade::apply_overrides(scene, job.set, job.where);
            clshade::parse_scene(scene, "fuzz.json", jobs.base_dir);
        } catch (const clshade::InputError&) {
        }
    }
    return 0;
}
