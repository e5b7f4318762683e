#include "host/batch/batch.h"

#include <algorithm>
#include <atomic>
#include <charconv>
#include <chrono>
#include <condition_variable>
#include <csignal>
#include <cstring>
#include <deque>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <sstream>
#include <thread>

#include <fcntl.h>
#include <unistd.h>

#include "host/common/timing.h"
#include "host/common/errors.h"
#include "host/common/file_names.h"
#include "host/common/fnv1a.h"
#include "host/common/output_files.h"
#include "host/scene/scene_overrides.h"
#include "host/image/image.h"
#include "host/batch/progress.h"
#include "host/render/memory_budget.h"
#include "host/render/renderer.h"

namespace clshade {
namespace {

using nlohmann::json;
using Row = nlohmann::ordered_json; // manifest rows keep their fields in a readable order
// JSON text for rows and messages; invalid UTF-8 (from file names) becomes U+FFFD.
std::string dump(const json& j) { return j.dump(-1, ' ', false, json::error_handler_t::replace); }
std::string dump(const Row& j) { return j.dump(-1, ' ', false, Row::error_handler_t::replace); }

std::string shown(const json& j)
{
    std::string s = dump(j);
    return s.size() > 60 ? s.substr(0, 57) + "..." : s;
}

// FNV-1a of the text, as 16 hex digits: identifies parameters.
std::string text_hash(const std::string& text)
{
    char hex[17];
    std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(fnv1a(text)));
    return hex;
}

json read_json_file(const std::filesystem::path& file, const char* what)
{
    std::ifstream in(file, std::ios::binary);
    if (!in)
        throw input_error(file.string(), ": cannot open ", what, " (",
                          std::filesystem::exists(file) ? "not readable" : "no such file", ")");
    const std::string text{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
    return parse_json_text(text, file.string());
}

// ---- The job file ----------------------------------------------------------------------

BatchJob parse_job(const json& v, const std::string& where, const std::string& file)
{
    if (!v.is_object())
        throw input_error(file, ": ", where, ": got ", shown(v), ", expected a job object such as "
                                                             "{\"output\": \"a.png\", \"set\": {...}}");
    BatchJob job;
    job.where = where;
    for (auto it = v.begin(); it != v.end(); ++it)
        if (it.key() != "output" && it.key() != "set")
            throw input_error(file, ": ", where, ".", it.key(), ": unknown key (expected one of: output, set)");
    auto out = v.find("output");
    if (out == v.end() || !out->is_string())
        throw input_error(file, ": ", where, ".output: ", out == v.end() ? "missing" : "got " + shown(*out),
                          ", expected an output file name (.png or .exr) relative to the output folder");
    std::filesystem::path p = std::filesystem::path(out->get<std::string>()).lexically_normal();
    const std::string ext = lower_extension(p);
    bool escapes = p.empty() || p.is_absolute() || !p.has_filename();
    for (const auto& part : p)
        escapes = escapes || part == "..";
    if (escapes || (ext != ".png" && ext != ".exr"))
        throw input_error(file, ": ", where, ".output: got ", shown(*out),
                          ", expected a relative file name ending in .png or .exr, inside the output "
                          "folder (no \"..\")");
    job.output = p.generic_string();
    if (auto set = v.find("set"); set != v.end()) {
        if (!set->is_object())
            throw input_error(file, ": ", where, ".set: got ", shown(*set),
                              ", expected an object of overrides such as {\"lights.0.position\": [1, 2, 3, 1]}");
        for (auto it = set->begin(); it != set->end(); ++it)
            override_path(it.key()); // a malformed key is the job file's error, found now
        job.set = *set;
    }
    return job;
}

// ---- Jobs resolved into scenes ---------------------------------------------------------

// Material fields that only the shading reads; every other field (name, mask, UV
// generation, wrap and filter of the mask, fields added later) may change the G-buffer.
const char* const kShadingOnlyMaterialFields[] = {"Ke", "Ka", "Kd", "Ks", "shininess",
                                                  "base_map", "second_map", "combine", "texture_mode"};

struct ResolvedJob {
    json document;
    Scene scene;
    std::string hash;     // of everything the output depends on
    std::string geometry; // of everything the G-buffer depends on
    bool full_render = false; // not through the shared G-buffer (vertex modes, masks)
};

ResolvedJob resolve_job(const JobFile& jf, const BatchJob& job)
{
    const std::string file = jf.file.string();
    ResolvedJob r;
    r.document = apply_overrides(jf.scene, jf.set, file + ": set");
    r.document = apply_overrides(r.document, job.set, file + ": " + job.where + ".set");
    r.scene = parse_scene(r.document, file + ": " + job.where, jf.base_dir);

    json materials = json::array();
    if (auto m = r.document.find("materials"); m != r.document.end() && m->is_array())
        for (const json& material : *m) {
            json kept = material;
            for (const char* field : kShadingOnlyMaterialFields)
                kept.erase(field);
            r.full_render = r.full_render || kept.contains("mask_map");
            materials.push_back(kept);
        }
    const Space space = r.scene.shading.space;
    const json key = {{"width", r.scene.image.width},
                      {"height", r.scene.image.height},
                      {"camera", r.document.value("camera", json())},
                      {"objects", r.document["objects"]},
                      {"space", space == Space::World ? "world" : "view"},
                      {"materials", materials}};
    r.full_render = r.full_render || r.scene.shading.mode != ShadingMode::Pixel;
    r.geometry = text_hash(dump(key));

    // The sizes and times of the files the output is made of stand for their contents: an
    // edited mesh, MTL file or image, or a missing one that appears, reruns the job. The
    // warnings name what was missing or ignored.
    std::string stamps;
    const auto stamp = [&stamps](const std::filesystem::path& path) {
        if (path.empty())
            return;
        std::error_code ec;
        auto size = std::filesystem::file_size(path, ec);
        auto time = std::filesystem::last_write_time(path, ec);
        stamps += path.string() + ":" + std::to_string(ec ? 0 : size) + ":" +
                  std::to_string(ec ? 0 : time.time_since_epoch().count()) + ";";
    };
    for (const Object& o : r.scene.objects)
        stamp(o.mesh);
    for (const Material& m : r.scene.materials)
        for (const std::filesystem::path* map :
             {&m.from_mtl, &m.base_map, &m.second_map, &m.mask_map, &m.normal_map, &m.height_map})
            stamp(*map);
    for (const std::string& w : r.scene.warnings.texts())
        stamps += w + ";";
    // --reference adds figures, not pixels: it is not part of the identity (a rerun with it
    // renders the jobs whose rows lack the figures, plan_jobs).
    r.hash = text_hash(dump(r.document) + "\n" + jf.base_dir.string() + "\n" + job.output + "\n" + stamps);
    return r;
}

// ---- The manifest ----------------------------------------------------------------------

// The last well-formed row of each job in an existing manifest; a line cut short by a
// killed run, or anything else that is not a row, is ignored.
std::map<size_t, Row> read_manifest(const std::filesystem::path& file)
{
    std::map<size_t, Row> rows;
    std::ifstream in(file, std::ios::binary);
    std::string line;
    while (std::getline(in, line)) {
        Row row = Row::parse(line, nullptr, false);
        if (row.is_object() && row.contains("job") && row["job"].is_number_unsigned()) {
            const size_t job = row["job"].get<size_t>();
            rows[job] = std::move(row);
        }
    }
    return rows;
}

// Appends whole lines to the manifest: one write() per row on an O_APPEND descriptor.
class ManifestWriter {
public:
    explicit ManifestWriter(const std::filesystem::path& file)
        : file_(file), fd_(::open(file.c_str(), O_WRONLY | O_APPEND | O_CREAT | O_CLOEXEC, 0644))
    {
        if (fd_ < 0)
            throw input_error(file.string(), ": cannot open the manifest: ", std::strerror(errno));
    }
    ~ManifestWriter() { ::close(fd_); }
    ManifestWriter(const ManifestWriter&) = delete;
    ManifestWriter& operator=(const ManifestWriter&) = delete;

    void append(const Row& row)
    {
        const std::string line = dump(row) + "\n";
        size_t written = 0;
        while (written < line.size()) {
            ssize_t n = ::write(fd_, line.data() + written, line.size() - written);
            if (n < 0 && errno == EINTR)
                continue;
            if (n <= 0)
                throw input_error(file_.string(), ": cannot write the manifest: ", std::strerror(errno));
            written += static_cast<size_t>(n);
        }
    }

private:
    std::filesystem::path file_;
    int fd_;
};

void write_text_file(const std::filesystem::path& file, const std::string& text)
{
    const std::filesystem::path temporary = temporary_path_for(file);
    {
        std::ofstream out(temporary, std::ios::binary);
        out << text;
        if (!out.flush())
            throw input_error(file.string(), ": cannot write the manifest");
    }
    commit_file(temporary, file);
}

// Removes what a killed run left of this shard's outputs: write_image's temporary files
// ".STEM.tmp-PID-N.EXT" beside them. Only this shard writes these outputs, so any such
// file is stale.
void remove_stale_temporaries(const std::filesystem::path& out_dir, const std::vector<std::string>& outputs)
{
    std::map<std::filesystem::path, std::set<std::string>> by_dir; // dir -> ".STEM.tmp-" + EXT
    for (const std::string& output : outputs) {
        const std::filesystem::path p = out_dir / output;
        by_dir[p.parent_path()].insert("." + p.stem().string() + ".tmp-\n" + p.extension().string());
    }
    for (const auto& [dir, names] : by_dir) {
        std::error_code ec;
        for (const auto& entry : std::filesystem::directory_iterator(dir, ec)) {
            const std::string name = entry.path().filename().string();
            const size_t tmp = name.find(".tmp-");
            if (name.empty() || name[0] != '.' || tmp == std::string::npos)
                continue;
            const std::string key = name.substr(0, tmp + 5) + "\n" + entry.path().extension().string();
            if (names.count(key)) {
                std::error_code ignored;
                std::filesystem::remove(entry.path(), ignored);
            }
        }
    }
}

// ---- The pipeline ----------------------------------------------------------------------

// A queue of bounded size between two threads; close() ends it for both sides.
template <typename T>
class BoundedQueue {
public:
    explicit BoundedQueue(size_t capacity) : capacity_(capacity) {}

    // Blocks while full; false when the queue was closed.
    bool push(T item)
    {
        std::unique_lock lock(mutex_);
        not_full_.wait(lock, [&] { return closed_ || items_.size() < capacity_; });
        if (closed_)
            return false;
        items_.push_back(std::move(item));
        not_empty_.notify_one();
        return true;
    }

    // Blocks while empty; nullopt once closed and drained.
    std::optional<T> pop()
    {
        std::unique_lock lock(mutex_);
        not_empty_.wait(lock, [&] { return closed_ || !items_.empty(); });
        if (items_.empty())
            return std::nullopt;
        T item = std::move(items_.front());
        items_.pop_front();
        not_full_.notify_one();
        return item;
    }

    void close()
    {
        std::lock_guard lock(mutex_);
        closed_ = true;
        not_empty_.notify_all();
        not_full_.notify_all();
    }

private:
    std::mutex mutex_;
    std::condition_variable not_empty_, not_full_;
    std::deque<T> items_;
    size_t capacity_;
    bool closed_ = false;
};

// A rasterized geometry, shared by the jobs that shade it.
struct Raster {
    GBuffer gbuffer;
    CoverageIndex coverage; // the rasterizer's, for the shader
    glm::dmat4 view{1};
    size_t triangles = 0;
};

// One job on its way through the stages: prepared (scene resolved, G-buffer rasterized
// or shared), shaded, written.
struct Work {
    size_t job = 0; // into JobFile::jobs
    std::string hash, geometry;
    std::optional<Scene> scene;
    std::shared_ptr<const Raster> raster;
    bool full_render = false;
    std::string gbuffer = "none"; // "rasterized", "reused" or "none"
    double raster_ms = 0, shade_ms = 0, kernel_ms = 0, kernel_build_ms = 0, write_ms = 0, encode_ms = 0;
    Clock::time_point started;
    Image image;
    std::optional<CompareImages> compare; // compare mode's per-vertex image and heat map
    RenderReport report;
    std::string error; // set: the job failed at the stage that set it
    std::vector<std::string> warnings; // its scene's (host/scene/warnings.h)
};

// SIGINT/SIGTERM: the first asks the batch to stop after the current job; the handler
// then restores the default action, so a second one ends the process at once.
std::atomic<bool> g_stop{false};
static_assert(std::atomic<bool>::is_always_lock_free, "the signal handler needs a lock-free flag");

extern "C" void on_stop_signal(int signal)
{
    g_stop.store(true);
    std::signal(signal, SIG_DFL);
}

class StopSignals {
public:
    StopSignals()
    {
        g_stop.store(false);
        struct sigaction action {};
        action.sa_handler = on_stop_signal;
        sigemptyset(&action.sa_mask);
        sigaction(SIGINT, &action, &old_int_);
        sigaction(SIGTERM, &action, &old_term_);
    }
    ~StopSignals()
    {
        sigaction(SIGINT, &old_int_, nullptr);
        sigaction(SIGTERM, &old_term_, nullptr);
    }
    StopSignals(const StopSignals&) = delete;
    StopSignals& operator=(const StopSignals&) = delete;

private:
    struct sigaction old_int_ {}, old_term_ {};
};

} // namespace

JobFile load_job_file(const std::filesystem::path& file, std::istream* more_jobs)
{
    JobFile jf;
    jf.file = file;
    const std::string name = file.string();
    const json doc = read_json_file(file, "job file");
    if (!doc.is_object())
        throw input_error(name, ": (top level): got ", shown(doc),
                          ", expected an object with \"scene\" and \"jobs\"");
    for (auto it = doc.begin(); it != doc.end(); ++it)
        if (it.key() != "scene" && it.key() != "set" && it.key() != "jobs")
            throw input_error(name, ": ", it.key(), ": unknown key (expected one of: jobs, scene, set)");

    auto scene = doc.find("scene");
    if (scene == doc.end() || !(scene->is_string() || scene->is_object()))
        throw input_error(name, ": scene: ", scene == doc.end() ? "missing" : "got " + shown(*scene),
                          ", expected the base scene: a scene file path (relative to the job file) "
                          "or a scene object");
    if (scene->is_string()) {
        std::filesystem::path p = scene->get<std::string>();
        if (p.is_relative())
            p = file.parent_path() / p;
        jf.scene = read_json_file(p, "scene file");
        jf.base_dir = p.parent_path();
    } else {
        jf.scene = *scene;
        jf.base_dir = file.parent_path();
    }
    if (auto set = doc.find("set"); set != doc.end()) {
        if (!set->is_object())
            throw input_error(name, ": set: got ", shown(*set), ", expected an object of overrides");
        for (auto it = set->begin(); it != set->end(); ++it)
            override_path(it.key());
        jf.set = *set;
    }
    if (auto jobs = doc.find("jobs"); jobs != doc.end()) {
        if (!jobs->is_array())
            throw input_error(name, ": jobs: got ", shown(*jobs), ", expected an array of jobs");
        for (size_t i = 0; i < jobs->size(); ++i)
            jf.jobs.push_back(parse_job((*jobs)[i], "jobs[" + std::to_string(i) + "]", name));
    }
    if (more_jobs != nullptr) {
        std::string line;
        for (size_t number = 1; std::getline(*more_jobs, line); ++number) {
            if (line.find_first_not_of(" \t\r") == std::string::npos)
                continue;
            const std::string where = "stdin line " + std::to_string(number);
            jf.jobs.push_back(parse_job(parse_json_text(line, name + ": " + where), where, name));
        }
    }
    if (jf.jobs.empty())
        throw input_error(name, ": jobs: empty, expected at least one job such as "
                                "{\"output\": \"a.png\", \"set\": {...}}");
    std::map<std::string, size_t> outputs;
    for (size_t i = 0; i < jf.jobs.size(); ++i) {
        jf.jobs[i].index = i;
        auto [it, fresh] = outputs.emplace(jf.jobs[i].output, i);
        if (!fresh)
            throw input_error(name, ": ", jf.jobs[i].where, ".output: \"", jf.jobs[i].output,
                              "\" is already the output of ", jf.jobs[it->second].where,
                              ", expected a name of its own");
    }
    return jf;
}

void parse_shard(const std::string& text, int& index, int& count)
{
    int i = -1, n = 0;
    char slash = 0, extra = 0;
    std::istringstream in(text);
    if (!(in >> i >> slash >> n) || slash != '/' || (in >> extra) || n < 1 || i < 0 || i >= n)
        throw input_error("--shard: got \"", text, "\", expected I/N with 0 <= I < N (e.g. 0/4)");
    index = i;
    count = n;
}

std::string manifest_name(int shard_index, int shard_count)
{
    if (shard_count <= 1)
        return "manifest.jsonl";
    return "manifest-" + std::to_string(shard_index) + "-of-" + std::to_string(shard_count) + ".jsonl";
}

int manifest_shard_count(std::string_view name)
{
    if (name == "manifest.jsonl")
        return 1;
    // The decimal number at the front of `rest`, which it then leaves; -1 without one.
    const auto number = [](std::string_view& rest) {
        int value = -1;
        const auto [end, ec] = std::from_chars(rest.data(), rest.data() + rest.size(), value);
        if (ec != std::errc() || rest.front() < '0' || rest.front() > '9') // no sign
            return -1;
        rest.remove_prefix(static_cast<size_t>(end - rest.data()));
        return value;
    };
    const auto take = [](std::string_view& rest, std::string_view word) {
        if (rest.substr(0, word.size()) != word)
            return false;
        rest.remove_prefix(word.size());
        return true;
    };
    std::string_view rest = name;
    if (!take(rest, "manifest-") || number(rest) < 0 || !take(rest, "-of-"))
        return 0;
    const int count = number(rest);
    return count > 0 && rest == ".jsonl" ? count : 0;
}

// A job of this shard that still has to run, and where its geometry's group starts.
struct Planned {
    size_t job;
    std::string geometry; // empty when the job cannot even be resolved
    size_t group = 0;     // the position in the plan of its geometry's first job
};

// This shard's jobs (every N-th from I) less those a previous run finished with the same
// parameters and whose output is whole (their rows go to `kept`), ordered so that jobs
// with the same geometry run one after another. *jobs receives the shard's job count.
// Whether the extra images a done compare-mode row names are there (rows of other modes
// name none).
bool extra_outputs_present(const Row& row, const std::filesystem::path& out_dir)
{
    for (const char* key : {"vertex_output", "diff_output"}) {
        std::error_code ec;
        if (row.contains(key) && !std::filesystem::is_regular_file(out_dir / row.value(key, ""), ec))
            return false;
    }
    return true;
}

std::vector<Planned> plan_jobs(const JobFile& jf, const BatchOptions& options, const std::filesystem::path& out_dir,
                               const std::filesystem::path& manifest, std::vector<Row>& kept, size_t* jobs)
{
    std::vector<size_t> mine;
    for (size_t i = options.shard_index; i < jf.jobs.size(); i += options.shard_count)
        mine.push_back(i);
    *jobs = mine.size();
    const std::map<size_t, Row> old_rows = read_manifest(manifest);
    std::map<std::string, size_t> output_of; // every job's output, for compare mode's extra images
    for (const BatchJob& job : jf.jobs)
        output_of.emplace(job.output, job.index);
    std::vector<Planned> plan;
    for (size_t i : mine) {
        const BatchJob& job = jf.jobs[i];
        std::optional<ResolvedJob> r;
        try {
            r = resolve_job(jf, job);
        } catch (const std::exception&) {
            // Recorded as the job's failure when the pipeline gets to it.
        }
        if (r && r->scene.shading.mode == ShadingMode::Compare) {
            const CompareOutputs extra = compare_outputs(job.output);
            for (const std::filesystem::path& file : {extra.vertex, extra.diff})
                if (const auto other = output_of.find(file.string()); other != output_of.end())
                    throw input_error(jf.file.string(), ": ", job.where, ": compare mode writes \"", file.string(),
                                      "\" beside \"", job.output, "\", which is the output of ",
                                      jf.jobs[other->second].where, "; expected an output name of its own");
        }
        auto old = old_rows.find(i);
        if (r && old != old_rows.end()) {
            const Row& row = old->second;
            std::error_code size_ec;
            const auto bytes = std::filesystem::file_size(out_dir / job.output, size_ec);
            if (row.value("status", "") == "done" && row.value("hash", "") == r->hash &&
                row.value("output", "") == job.output && !size_ec && row.value("bytes", uint64_t(0)) == bytes &&
                (!options.reference || row.contains("reference")) && extra_outputs_present(row, out_dir) &&
                (!options.strict || row.value("warnings", Row::array()).empty())) {
                kept.push_back(row);
                continue;
            }
        }
        plan.push_back({i, r ? r->geometry : std::string(), 0});
    }

    // Groups in order of first appearance, so each G-buffer is rasterized once and only
    // one is alive at a time.
    {
        std::map<std::string, size_t> first; // geometry -> position of its first job
        for (size_t k = 0; k < plan.size(); ++k) {
            plan[k].group = k; // a job that cannot be resolved stays where it is
            if (!plan[k].geometry.empty())
                plan[k].group = first.emplace(plan[k].geometry, k).first->second;
        }
        std::stable_sort(plan.begin(), plan.end(),
                         [](const Planned& a, const Planned& b) { return a.group < b.group; });
    }

    return plan;
}

namespace {

// What the prepare stage remembers between jobs: the last geometry and its G-buffer.
struct PrepareState {
    std::string last_geometry, last_error;
    std::shared_ptr<const Raster> last_raster;
    std::set<std::string> warned; // the warnings printed so far, each once a batch
};

} // namespace

// Stage 1 for one job: resolve its scene and rasterize its geometry, or share the last one.
std::unique_ptr<Work> prepare_job(const JobFile& jf, const Planned& p, const BatchOptions& options, Renderer& renderer,
                                  std::mutex& renderer_mutex, PrepareState& state, std::atomic<size_t>& rasterized)
{
    auto w = std::make_unique<Work>();
    w->job = p.job;
    w->started = Clock::now();
    try {
        ResolvedJob r = resolve_job(jf, jf.jobs[p.job]);
        w->warnings = r.scene.warnings.texts();
        if (options.strict && !r.scene.warnings.empty())
            throw r.scene.warnings.to_error();
        for (const std::string& text : w->warnings)
            if (state.warned.insert(text).second)
                std::fprintf(stderr, "clshade: warning: %s\n", text.c_str());
        check_memory({r.scene.image.width, r.scene.image.height, r.scene.shading.mode != ShadingMode::Pixel,
                      output_format(jf.jobs[p.job].output), false, options.reference,
                      scene_uses_mapping(r.scene) && r.scene.shading.mode != ShadingMode::Vertex},
                     options.max_memory, jf.file.string() + ": " + jf.jobs[p.job].where);
        w->hash = r.hash;
        w->geometry = r.geometry;
        w->full_render = r.full_render;
        if (!r.full_render && r.geometry == state.last_geometry) {
            if (!state.last_raster)
                throw InputError(state.last_error); // this geometry already failed
            w->raster = state.last_raster;
            w->gbuffer = "reused";
        } else if (!r.full_render) {
            state.last_raster.reset();
            state.last_geometry = r.geometry;
            state.last_error = "";
            try {
                const auto t = Clock::now();
                auto raster = std::make_shared<Raster>();
                Geometry geo;
                {
                    std::lock_guard lock(renderer_mutex);
                    // Meshes of earlier geometries stay cached while few.
                    if (renderer.cached_meshes() > 8)
                        renderer.forget_meshes();
                    geo = renderer.geometry(r.scene);
                }
                // Tangent planes where a material maps its surface (geometry gives the mesh
                // tangents then); unwritten, as the rasterizer writes every pixel.
                raster->gbuffer.allocate(r.scene.image.width, r.scene.image.height, false, options.max_memory,
                                         !geo.mesh.tangents.empty(), PlaneFill::Unwritten);
                rasterize(geo.mesh, geo.to_clip, raster->gbuffer, 0, nullptr, &raster->coverage);
                raster->view = geo.view;
                raster->triangles = geo.mesh.triangle_count();
                w->raster_ms = ms_since(t);
                state.last_raster = raster;
                w->raster = raster;
                w->gbuffer = "rasterized";
                ++rasterized;
            } catch (const std::exception& e) {
                state.last_error = e.what();
                throw;
            }
        }
        w->scene = std::move(r.scene);
    } catch (const std::bad_alloc&) {
        w->error = "out of memory (try a smaller image size or --max-memory)";
    } catch (const std::exception& e) {
        w->error = e.what();
    }
    return w;
}

// Writes a job's image, and in compare mode its per-vertex image and heat map beside it
// (compare_outputs), renamed into place once all are written.
void write_job_images(Work& w, const std::filesystem::path& path, Compression compression)
{
    OutputFiles outputs;
    const RenderImageFiles files = claim_render_images(outputs, path, "output", w.compare.has_value());
    w.encode_ms = write_render_images(outputs, files, w.image, w.compare ? &*w.compare : nullptr, compression).encode_ms;
    outputs.commit();
    w.compare.reset();
}

// The manifest row of a finished (or failed) job.
Row manifest_row(const Work& w, const BatchJob& job, const BatchOptions& options, uint64_t bytes)
{
    Row row = {{"job", job.index},
                {"output", job.output},
                {"set", job.set},
                {"status", w.error.empty() ? "done" : "failed"},
                {"hash", w.hash},
                {"geometry", w.geometry},
                {"gbuffer", w.gbuffer},
                {"raster_ms", w.raster_ms},
                {"shade_ms", w.shade_ms},
                {"kernel_ms", w.kernel_ms},
                {"kernel_build_ms", w.kernel_build_ms},
                {"write_ms", w.write_ms},
                {"encode_ms", w.encode_ms},
                {"total_ms", ms_since(w.started)}};
    if (options.shard_count > 1)
        row["shard"] = std::to_string(options.shard_index) + "/" + std::to_string(options.shard_count);
    row["warnings"] = w.warnings;
    if (w.error.empty()) {
        row["bytes"] = bytes;
        row["width"] = w.report.width;
        row["height"] = w.report.height;
        row["pixels_covered"] = w.report.pixels_covered;
        if (w.report.reference)
            row["reference"] = to_json(*w.report.reference);
        if (w.report.mode == ShadingMode::Compare) {
            const CompareOutputs extra = compare_outputs(job.output);
            row["vertex_output"] = extra.vertex.string();
            row["diff_output"] = extra.diff.string();
        }
    } else {
        row["error"] = w.error;
    }
    return row;
}

// Stage 2 for one job: shade its G-buffer, or render it whole (compare mode and the like).
// Written images, kept for the next frames' planes (each fresh plane costs its page faults
// and the kernel's zeroing of every page).
class ImagePool {
public:
    explicit ImagePool(size_t capacity) : capacity_(capacity) {}
    Image take()
    {
        std::lock_guard lock(mutex_);
        if (free_.empty())
            return {};
        Image image = std::move(free_.back());
        free_.pop_back();
        return image;
    }
    void give(Image&& image)
    {
        std::lock_guard lock(mutex_);
        if (free_.size() < capacity_)
            free_.push_back(std::move(image));
        image = Image{};
    }

private:
    std::mutex mutex_;
    std::vector<Image> free_;
    size_t capacity_;
};

void shade_job(Work& w, const JobFile& jf, const BatchOptions& options, Renderer& renderer, std::mutex& renderer_mutex,
               std::atomic<size_t>& rasterized, ImagePool& images)
{
    if (w.error.empty()) {
        try {
            Image recycled = images.take();
            RenderRequest request;
            request.recycle = &recycled;
            request.reference = options.reference;
            request.format = output_format(jf.jobs[w.job].output);
            request.max_memory = options.max_memory;
            const auto t = Clock::now();
            if (w.full_render) {
                std::lock_guard lock(renderer_mutex);
                if (w.scene->shading.mode == ShadingMode::Compare)
                    w.compare.emplace();
                w.image = renderer.render(*w.scene, request, w.report, w.compare ? &*w.compare : nullptr);
                w.raster_ms = w.report.raster_ms;
                w.gbuffer = "rasterized";
                ++rasterized;
            } else {
                w.image = renderer.shade_rasterized(w.raster->gbuffer, w.raster->coverage, w.raster->view,
                                                    *w.scene, request, w.report);
                w.report.triangles = w.raster->triangles;
            }
            w.shade_ms = ms_since(t) - (w.full_render ? w.raster_ms : 0) - w.report.reference_ms;
            w.kernel_ms = w.report.kernel_ms;
            w.kernel_build_ms = w.report.kernel_build_ms;
        } catch (const std::bad_alloc&) {
            w.error = "out of memory (try a smaller image size or --max-memory)";
        } catch (const std::exception& e) {
            w.error = e.what();
        }
    }
}

BatchSummary run_batch(const BatchOptions& options)
{
    const auto start = Clock::now();
    JobFile jf = load_job_file(options.jobs_file, options.jobs_from_stdin ? &std::cin : nullptr);
    const std::filesystem::path out_dir = options.out_dir;
    std::error_code ec;
    std::filesystem::create_directories(out_dir, ec);
    if (!std::filesystem::is_directory(out_dir, ec))
        throw input_error("-o: \"", out_dir.string(), "\": cannot create the output folder");

    BatchSummary summary;
    summary.manifest = out_dir / manifest_name(options.shard_index, options.shard_count);

    std::vector<Row> kept;
    std::vector<Planned> plan = plan_jobs(jf, options, out_dir, summary.manifest, kept, &summary.jobs);
    summary.skipped = kept.size();
    {
        std::string text;
        for (const Row& row : kept)
            text += dump(row) + "\n";
        write_text_file(summary.manifest, text);
    }
    ManifestWriter manifest(summary.manifest);

    std::vector<std::string> outputs;
    for (const Planned& p : plan) {
        outputs.push_back(jf.jobs[p.job].output);
        std::filesystem::create_directories((out_dir / outputs.back()).parent_path(), ec);
    }
    remove_stale_temporaries(out_dir, outputs);

    Renderer renderer(options.device);
    renderer.set_max_memory(options.max_memory);
    const bool terminal = options.progress < 0 ? ::isatty(STDOUT_FILENO) != 0 : options.progress == 1;
    Progress progress(summary.jobs, summary.skipped, terminal);
    {
        std::ostringstream line;
        line << summary.jobs << " jobs";
        if (options.shard_count > 1)
            line << " in shard " << options.shard_index << "/" << options.shard_count << " (of "
                 << jf.jobs.size() << ")";
        line << ", " << summary.skipped << " already done, " << plan.size() << " to run on "
             << renderer.runtime().device().name;
        progress.message(line.str());
    }

    StopSignals signals;
    std::mutex renderer_mutex; // the mesh cache: geometry() on the prepare thread, render() here
    // Encoding an image can take longer than shading it (small compression always does),
    // so there is a writer per core; the manifest, the counts and the progress are theirs,
    // one at a time.
    const size_t writers = std::clamp<size_t>(std::thread::hardware_concurrency(), 1, 4);
    BoundedQueue<std::unique_ptr<Work>> prepared(2), shaded(writers);
    ImagePool images(writers + 1); // every image in flight: one being shaded, the queue's, the writers'

    std::mutex report_mutex;
    std::atomic<size_t> rasterized{0};

    // Stage 1: resolve each job's scene and rasterize its geometry, or share the last one.
    std::thread preparer([&] {
        PrepareState state;
        for (const Planned& p : plan) {
            if (g_stop.load())
                break;
            std::unique_ptr<Work> w = prepare_job(jf, p, options, renderer, renderer_mutex, state, rasterized);
            if (!prepared.push(std::move(w)))
                break;
        }
        prepared.close();
    });

    // Stage 3: write each image and its manifest row, as they come.
    auto write_stage = [&] {
        while (auto item = shaded.pop()) {
            Work& w = **item;
            const BatchJob& job = jf.jobs[w.job];
            const std::filesystem::path path = out_dir / job.output;
            uint64_t bytes = 0;
            if (w.error.empty()) {
                try {
                    const auto t = Clock::now();
                    write_job_images(w, path, options.compression);
                    w.write_ms = ms_since(t);
                    bytes = std::filesystem::file_size(path);
                } catch (const std::exception& e) {
                    w.error = e.what();
                }
            }
            images.give(std::move(w.image)); // its planes serve a later frame
            const Row row = manifest_row(w, job, options, bytes);
            std::string line;
            std::lock_guard lock(report_mutex);
            try {
                manifest.append(row);
            } catch (const std::exception& e) {
                w.error = e.what();
            }
            if (w.error.empty()) {
                ++summary.done;
                char text[200];
                std::snprintf(text, sizeof text, " (%s, shade %.1f ms)", w.gbuffer.c_str(), w.shade_ms);
                line = "done " + path.string() + text;
            } else {
                ++summary.failed;
                line = "FAILED " + path.string() + ": " + w.error;
            }
            progress.job_finished(w.error.empty(), line);
        }
    };
    std::vector<std::thread> writer_threads;
    for (size_t k = 0; k < writers; ++k)
        writer_threads.emplace_back(write_stage);

    // Stage 2, here: shade.
    while (auto item = prepared.pop()) {
        Work& w = **item;
        if (g_stop.load())
            continue; // stopping: jobs not shaded yet are left for the rerun
        shade_job(w, jf, options, renderer, renderer_mutex, rasterized, images);
        w.raster.reset(); // the G-buffer goes when its last job is shaded
        w.scene.reset();
        if (!shaded.push(std::move(*item)))
            break;
    }
    shaded.close();
    prepared.close();
    preparer.join();
    for (std::thread& t : writer_threads)
        t.join();
    progress.finish();

    summary.rasterized = rasterized.load();
    summary.interrupted = g_stop.load() && summary.skipped + summary.done + summary.failed < summary.jobs;
    summary.seconds = std::chrono::duration<double>(Clock::now() - start).count();
    return summary;
}

} // namespace clshade
