#include "host/batch/batch_status.h"

#include <algorithm>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include <nlohmann/json.hpp>

#include "host/common/errors.h"

namespace clshade {
namespace {

using nlohmann::json;

struct SeenRow {
    std::string manifest;
    json row;
};

} // namespace

BatchStatus batch_status(const JobFile& jobs, const std::filesystem::path& out_dir)
{
    BatchStatus status;
    status.jobs = jobs.jobs.size();
    std::error_code ec;
    if (!std::filesystem::exists(out_dir, ec) && !ec) {
        // No task got as far as creating it: nothing ran.
        status.out_dir_missing = true;
        for (size_t j = 0; j < status.jobs; ++j)
            status.missing.push_back({j, ""});
        return status;
    }
    if (!std::filesystem::is_directory(out_dir, ec))
        throw input_error("-o: \"", out_dir.string(), "\": not a folder, expected the output folder of a batch");

    // The names run_batch gives its manifests (manifest_name), not temporaries or copies.
    std::set<int> shard_counts;
    for (const auto& entry : std::filesystem::directory_iterator(out_dir, ec)) {
        const std::string name = entry.path().filename().string();
        const int count = manifest_shard_count(name);
        if (count == 0)
            continue;
        shard_counts.insert(count);
        status.manifests.push_back(name);
    }
    if (ec)
        throw input_error("-o: \"", out_dir.string(), "\": cannot list the folder: ", ec.message());
    std::sort(status.manifests.begin(), status.manifests.end());
    if (shard_counts.size() == 1 && *shard_counts.begin() > 1)
        status.shard_count = *shard_counts.begin();

    std::map<size_t, std::vector<SeenRow>> rows;
    for (const std::string& name : status.manifests) {
        std::ifstream in(out_dir / name, std::ios::binary);
        if (!in)
            throw input_error(out_dir.string(), "/", name, ": cannot open the manifest");
        std::string line;
        while (std::getline(in, line)) {
            json row = json::parse(line, nullptr, false);
            if (!row.is_object() || !row.contains("job") || !row["job"].is_number_unsigned()) {
                status.unreadable_lines += !line.empty();
                continue;
            }
            const size_t job = row["job"].get<size_t>();
            if (job >= status.jobs)
                ++status.unknown_rows;
            else
                rows[job].push_back({name, std::move(row)});
        }
    }

    for (size_t j = 0; j < status.jobs; ++j) {
        auto it = rows.find(j);
        if (it == rows.end()) {
            status.missing.push_back({j, ""});
            continue;
        }
        const std::vector<SeenRow>& seen = it->second;
        if (seen.size() > 1) {
            std::string where;
            for (const SeenRow& s : seen)
                where += (where.empty() ? "" : ", ") + s.manifest + " (" + s.row.value("status", "?") + ")";
            status.duplicated.push_back({j, std::to_string(seen.size()) + " rows: " + where});
            continue;
        }
        const json& row = seen.front().row;
        const BatchJob& job = jobs.jobs[j];
        const std::string state = row.value("status", "");
        const std::string output = row.value("output", "");
        std::string why;
        if (state != "done") {
            why = "status \"" + state + "\"";
            if (row.contains("error") && row["error"].is_string())
                why += ": " + row["error"].get<std::string>();
        } else if (output != job.output) {
            why = "the row's output is \"" + output + "\" (the job file changed since)";
        } else {
            std::error_code size_ec;
            const auto bytes = std::filesystem::file_size(out_dir / job.output, size_ec);
            const uint64_t recorded = row.value("bytes", uint64_t(0));
            if (size_ec)
                why = "its output is not there";
            else if (bytes != recorded)
                why = "its output has " + std::to_string(bytes) + " bytes, the manifest says " +
                      std::to_string(recorded);
        }
        if (why.empty())
            ++status.done;
        else
            status.not_done.push_back({j, seen.front().manifest + ": " + why});
    }
    return status;
}

std::string format_batch_status(const BatchStatus& status, const JobFile& jobs, size_t max_listed)
{
    std::ostringstream out;
    out << "clshade batch --status: " << status.jobs << " jobs: " << status.done << " done once, "
        << status.missing.size() << " missing, " << status.not_done.size() << " not done, "
        << status.duplicated.size() << " duplicated";
    if (status.unknown_rows > 0)
        out << ", " << status.unknown_rows << " rows for jobs the job file does not have";
    if (status.out_dir_missing)
        out << " (no output folder: nothing ran";
    else
        out << " (" << status.manifests.size() << (status.manifests.size() == 1 ? " manifest" : " manifests");
    if (status.unreadable_lines > 0)
        out << ", " << status.unreadable_lines << " unreadable lines skipped";
    out << ")" << (status.complete() ? ": complete" : ": INCOMPLETE") << "\n";

    auto list = [&](const char* kind, const std::vector<BatchStatus::Entry>& entries) {
        for (size_t k = 0; k < entries.size() && k < max_listed; ++k) {
            const BatchJob& job = jobs.jobs[entries[k].job];
            out << kind << " " << job.where << " " << job.output;
            if (!entries[k].detail.empty())
                out << ": " << entries[k].detail;
            else if (status.shard_count > 1)
                out << " (shard " << entries[k].job % size_t(status.shard_count) << "/" << status.shard_count
                    << ")";
            out << "\n";
        }
        if (entries.size() > max_listed)
            out << kind << " ... and " << entries.size() - max_listed << " more\n";
    };
    list("missing", status.missing);
    list("not done", status.not_done);
    list("duplicated", status.duplicated);
    return out.str();
}

} // namespace clshade
