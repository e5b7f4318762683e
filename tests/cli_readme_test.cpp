// Every shell code block of README.md and docs/*.md runs, in order, as a user would run
// it from the repository's folder: in a temporary folder holding a copy of the shipped
// files (meshes/, bench/slurm_array.sh) and `build`, a link to this build. Each block
// must exit 0 and leave every output it names (-o, --stats, --gbuffer-out, > FILE).
// README.md starts without clshade on the PATH: its install block installs this build
// to a temporary prefix, and the blocks after it run the installed clshade from this
// other folder. docs/ runs with the build's clshade on the PATH.
//
// A block that cannot run inside the suite is listed in kNotRun with the reason; a block
// that is neither run nor listed fails, as does a listed block the documents no longer
// hold. A block's variables (export) carry over to the next block of the same file.
#include <algorithm>
#include <cctype>
#include <fstream>
#include <iostream>
#include <regex>
#include <set>
#include <sstream>

#include <gtest/gtest.h>

#include "tests/test_support.h"

namespace clshade {
namespace {
namespace readme { // the tier's files share a translation unit: these names stay apart

namespace fs = std::filesystem;

struct ShellBlock {
    std::string file; // relative to the source tree, e.g. "docs/accuracy.md"
    int line = 0;     // of the opening fence
    std::string text;
};

// A block the suite does not run: the file, the block's first line, and why.
struct NotRun {
    const char* file;
    const char* first_line;
    const char* reason;
};

const NotRun kNotRun[] = {
    {"README.md", "bash build.sh demo",
     "installs Debian packages as root and builds build/, the build this suite is testing"},
    {"README.md", "bash build.sh test", "is this suite (what CI runs, .ci/run)"},
    {"README.md", "sbatch --array=0-3 bench/slurm_array.sh meshes/demo_jobs.json /scratch/out",
     "needs a Slurm cluster: tests/slurm/run_slurm_test.sh runs this recipe on a real Slurm (a stage of "
     "bash build.sh test)"},
    {"docs/slurm.md", "sbatch --array=0-15 bench/slurm_array.sh jobs.json /scratch/out     # CLSHADE=path if not on PATH",
     "needs a Slurm cluster: tests/slurm/run_slurm_test.sh runs this recipe on a real Slurm"},
    {"docs/accuracy.md", "build/bench/precision_bench OUTDIR",
     "a benchmark (1080p frames at four shininesses); kernel_precision_test.cpp checks the bounds"},
    {"docs/performance.md", "bash build.sh bench", "the benchmarks: about a minute of timing runs"},
    {"docs/startup.md", "PROCESS_BENCH_RUNS=9 sh bench/process_bench.sh build/host/clshade build/bench/glref/clshade-glref",
     "benchmarks of whole processes, with a mesh outside the repository (the Stanford bunny)"},
    {"docs/encoders.md", "build/bench/clshade-bench --only encode --runs 7", "a benchmark (timings)"},
    {"docs/oclgrind.md",
     "oclgrind --data-races --uninitialized --check-api build/host/clshade render meshes/demo.json --size 32x24 -o out.png --stats stats.json",
     "the Oclgrind stage of bash build.sh test (tests/oclgrind/run_oclgrind_test.sh) runs this form on 21 scenes"},
    {"docs/startup.md", "sh bench/texture_asset.sh build/host/clshade /tmp/clshade-texture-asset 5",
     "a benchmark: generates 23 textures of 1024x1024 (about 25 s) and times renders of them"},
    {"docs/batch.md", "sh bench/batch_bench.sh build/host/clshade ../shared/meshes/stanford-bunny.obj",
     "a benchmark, with a mesh outside the repository (the Stanford bunny)"},
    {"docs/surface-mapping.md", "cmake --build build -j2 --target clshade make_mapping_assets",
     "rebuilds targets and redraws a shipped picture with oiiotool (4 renders at 480x360)"},
    {"docs/surface-mapping.md", "build/bench/clshade-bench --only mapping", "a benchmark (timings at 1920x1080)"},
    {"docs/opengl-oracle.md", "bash bench/glref/agreement.sh build MESH_DIR OUT 1280x720",
     "needs meshes outside the repository; the OpenGLAgreement tests run the shipped ones"},
    {"docs/fuzzing.md", "sh fuzz/run_fuzzers.sh",
     "stages of bash build.sh test: the fuzzers and this suite again, in their own clang build (minutes)"},
    {"docs/ci-timings.md", "CI=true bash .ci/run", "is CI itself, in a fresh clone (about 20 minutes)"},
    {"docs/mutation-run.md", "tests/mutations/run_mutations.sh [--baseline] [PATCH or NN ...]",
     "rebuilds and reruns the suite once per planted mistake (36 minutes)"},
    {"docs/architecture.md", "tools/identity_images.sh CLSHADE OUTDIR",
     "compares two builds pixel for pixel (18 full-size renders); run by hand around a change"},
};

// A block run with a text replaced, so that it runs inside the suite: the file, the
// block's first line, the text and what replaces it.
struct Rewrite {
    const char* file;
    const char* first_line;
    const char* from;
    const char* to;
};

// Installing to /usr/local needs root and changes the machine: the suite installs to a
// temporary prefix and puts its bin/ first on the PATH (/usr/local/bin is there already).
const Rewrite kRewrites[] = {
    {"README.md", "cmake --install build --prefix /usr/local", "/usr/local",
     "\"$CLSHADE_TEST_PREFIX\" && export PATH=\"$CLSHADE_TEST_PREFIX/bin:$PATH\""},
};

std::string first_line(const std::string& text) { return text.substr(0, text.find('\n')); }

std::string file_text(const fs::path& file)
{
    std::ifstream in(file);
    std::stringstream text;
    text << in.rdbuf();
    return text.str();
}

// The fenced blocks of a Markdown file whose language is sh, bash, shell or console. A
// fence without a language is an error (a command must not hide in an untagged block).
std::vector<ShellBlock> shell_blocks(const std::string& name, std::vector<std::string>& untagged)
{
    std::vector<ShellBlock> blocks;
    std::istringstream in(file_text(fs::path(CLSHADE_SOURCE_DIR) / name));
    std::string line;
    int number = 0;
    bool inside = false, shell = false;
    ShellBlock block;
    while (std::getline(in, line)) {
        ++number;
        const size_t indent = line.find_first_not_of(' ');
        if (indent != std::string::npos && line.compare(indent, 3, "```") == 0) {
            if (!inside) {
                const std::string lang = line.substr(indent + 3);
                inside = true;
                shell = lang == "sh" || lang == "bash" || lang == "shell" || lang == "console";
                if (lang.empty())
                    untagged.push_back(name + ":" + std::to_string(number));
                block = ShellBlock{name, number, ""};
            } else {
                inside = false;
                if (shell)
                    blocks.push_back(block);
            }
            continue;
        }
        if (inside && shell)
            block.text += line + "\n";
    }
    return blocks;
}

// The outputs a block names: the word after -o, --output, --stats, --gbuffer-out or >,
// except `-` (standard output). Comments (` # ...`) are not read; continued lines are joined.
std::vector<std::string> named_outputs(const std::string& text)
{
    std::string joined = std::regex_replace(text, std::regex("\\\\\n"), " ");
    std::vector<std::string> out;
    std::istringstream lines(joined);
    std::string line;
    while (std::getline(lines, line)) {
        const size_t hash = line.find(" #");
        if (hash != std::string::npos)
            line.erase(hash);
        std::istringstream words(line);
        std::vector<std::string> w;
        for (std::string word; words >> word;)
            w.push_back(word);
        for (size_t i = 0; i + 1 < w.size(); ++i) {
            const std::string& opt = w[i];
            if ((opt == "-o" || opt == "--output" || opt == "--stats" || opt == "--gbuffer-out" || opt == ">") &&
                w[i + 1] != "-")
                out.push_back(w[i + 1]);
        }
    }
    return out;
}

const NotRun* not_run(const ShellBlock& b)
{
    for (const NotRun& n : kNotRun)
        if (b.file == n.file && first_line(b.text) == n.first_line)
            return &n;
    return nullptr;
}

std::string rewritten(const ShellBlock& b, bool& was_rewritten)
{
    std::string text = b.text;
    was_rewritten = false;
    for (const Rewrite& r : kRewrites)
        if (b.file == r.file && first_line(b.text) == r.first_line) {
            const size_t at = text.find(r.from);
            if (at != std::string::npos) {
                text.replace(at, std::string(r.from).size(), r.to);
                was_rewritten = true;
            }
        }
    return text;
}

std::vector<std::string> documents()
{
    std::vector<std::string> names{"README.md"};
    std::vector<std::string> docs;
    const fs::path dir = fs::path(CLSHADE_SOURCE_DIR) / "docs";
    if (fs::is_directory(dir))
        for (const auto& entry : fs::directory_iterator(dir))
            if (entry.path().extension() == ".md")
                docs.push_back("docs/" + entry.path().filename().string());
    std::sort(docs.begin(), docs.end());
    names.insert(names.end(), docs.begin(), docs.end());
    return names;
}

// A folder that looks like the repository to the documents' commands: copies of the
// shipped files they use (so that nothing is written into the source tree) and `build`,
// a link to this build.
fs::path repository_copy(const fs::path& root)
{
    const fs::path repo = root / "repo";
    fs::create_directories(repo / "bench");
    fs::copy(fs::path(CLSHADE_SOURCE_DIR) / "meshes", repo / "meshes", fs::copy_options::recursive);
    fs::create_directories(repo / "tests/data");
    fs::copy(fs::path(CLSHADE_SOURCE_DIR) / "tests/data/exporters", repo / "tests/data/exporters",
             fs::copy_options::recursive); // docs/mtl.md's exporter example
    fs::copy_file(fs::path(CLSHADE_SOURCE_DIR) / "bench" / "slurm_array.sh", repo / "bench" / "slurm_array.sh");
    fs::create_directory_symlink(CLSHADE_BUILD_DIR, repo / "build");
    return repo;
}

std::string shell_quoted(const fs::path& p) { return "'" + p.string() + "'"; }

// Runs the shell blocks of one document in order, each checked as the file's comment says.
void run_document(const std::string& document)
{
    SCOPED_TRACE(document);
    std::vector<std::string> untagged;
    const std::vector<ShellBlock> blocks = shell_blocks(document, untagged);
    EXPECT_TRUE(untagged.empty()) << "code blocks without a language (```sh, ```json, ```text ...): "
                                  << ::testing::PrintToString(untagged);

    const fs::path root = test::temp_dir() / fs::path(document).stem();
    const fs::path repo = repository_copy(root);
    const fs::path prefix = root / "prefix";
    const fs::path env = root / "env.sh";
    const fs::path clshade_dir = fs::path(test::clshade_binary()).parent_path();
    // README.md: no clshade on the PATH until its install block; docs/: the build's.
    const bool readme = document == "README.md";
    std::string path = std::getenv("PATH") ? std::getenv("PATH") : "/usr/bin:/bin";
    if (!readme)
        path = clshade_dir.string() + ":" + path;
    test::write_file(env, "export PATH=" + shell_quoted(path) + "\nexport CLSHADE_TEST_PREFIX=" +
                              shell_quoted(prefix) + "\n");

    std::set<std::string> listed_seen;
    bool installed = false;
    for (const ShellBlock& b : blocks) {
        const std::string where = b.file + ":" + std::to_string(b.line);
        if (const NotRun* n = not_run(b)) {
            listed_seen.insert(n->first_line);
            std::cout << "[ not run  ] " << where << " `" << n->first_line << "`: " << n->reason << "\n";
            continue;
        }
        bool was_rewritten = false;
        const std::string text = rewritten(b, was_rewritten);
        if (!was_rewritten && text.find("cmake --install") != std::string::npos) {
            // Run as written it would install into the machine: kRewrites must know it.
            ADD_FAILURE() << where << ": an install block that kRewrites does not name:\n" << text;
            continue;
        }
        const fs::path script = root / ("block-" + std::to_string(b.line) + ".sh");
        // The variables a block exports carry over (export -p, minus bash's read-only ones).
        test::write_file(script, "set -euo pipefail\n. " + shell_quoted(env) + "\ncd " + shell_quoted(repo) +
                                     "\n" + text + "\n{ export -p | grep -v '^declare -[a-zA-Z]*r' || true; } > " +
                                     shell_quoted(env) + ".next\n");
        std::string output;
        const int status = test::run_command("bash " + shell_quoted(script) + " </dev/null", &output);
        EXPECT_EQ(status, 0) << where << ": the block\n" << text << "exited " << status << ":\n" << output;
        if (status != 0)
            continue;
        fs::rename(root / "env.sh.next", env);
        for (const std::string& out : named_outputs(text))
            EXPECT_TRUE(fs::exists(repo / out)) << where << ": names the output " << out << ", which is absent";
        if (was_rewritten) {
            // The install block: the installed tree holds the executable and its module, and
            // `clshade` on the PATH is now the installed one, run from this other folder.
            installed = true;
            EXPECT_TRUE(fs::is_regular_file(prefix / "bin" / "clshade")) << where;
            EXPECT_TRUE(fs::is_regular_file(prefix / "lib" / "clshade" / "libclshade_oiio.so")) << where;
            std::string which;
            test::run_command("bash -c '. " + env.string() + " && command -v clshade'", &which);
            EXPECT_EQ(which, (prefix / "bin" / "clshade").string() + "\n") << where;
        }
    }
    if (readme) {
        EXPECT_TRUE(installed) << "README.md has no install block (" << kRewrites[0].first_line << ")";
        // The installed clshade loads its module from the prefix, never from the build: with
        // the module moved away, a textured scene (which needs it) fails and names only the
        // installed places.
        if (installed) {
            const fs::path module = prefix / "lib" / "clshade" / "libclshade_oiio.so";
            fs::rename(module, root / "moved.so");
            std::string output;
            // The texture cache off: a cached texture would need no module.
            const int status = test::run_command("cd " + shell_quoted(repo) + " && CLSHADE_CACHE_DIR=off " +
                                                     shell_quoted(prefix / "bin" / "clshade") +
                                                     " render meshes/spot_textured.json -o t.png --size 8x8",
                                                 &output);
            EXPECT_EQ(status, 2) << output;
            EXPECT_NE(output.find("cannot load libclshade_oiio.so"), std::string::npos) << output;
            EXPECT_EQ(output.find(CLSHADE_BUILD_DIR), std::string::npos) << "the installed clshade tried the build:\n"
                                                                         << output;
            EXPECT_FALSE(fs::exists(repo / "t.png"));
        }
    }
    for (const NotRun& n : kNotRun) {
        if (document == n.file) {
            EXPECT_TRUE(listed_seen.count(n.first_line))
                << "kNotRun lists a block " << document << " no longer holds: " << n.first_line;
        }
    }
}

// README.md, with the install step (one test process: each costs a second to start).
TEST(DocumentExamples, EveryShellBlockOfTheReadmeRuns) { run_document("README.md"); }

// Every file of docs/, in one process.
TEST(DocumentExamples, EveryShellBlockOfTheDocsRuns)
{
    const std::vector<std::string> names = documents();
    ASSERT_GT(names.size(), 1u) << "no docs/*.md found";
    for (size_t i = 1; i < names.size(); ++i)
        run_document(names[i]);
}

// The scene and the job file the README shows are the shipped files, word for word.
TEST(DocumentExamples, TheReadmeShowsTheShippedSceneAndJobFile)
{
    const std::string readme = file_text(fs::path(CLSHADE_SOURCE_DIR) / "README.md");
    for (const char* shown : {"meshes/demo.json", "meshes/demo_jobs.json"}) {
        const std::string text = file_text(fs::path(CLSHADE_SOURCE_DIR) / shown);
        ASSERT_FALSE(text.empty()) << shown;
        EXPECT_NE(readme.find("```json\n" + text + "```\n"), std::string::npos)
            << "README.md does not show " << shown << " as it is:\n" << text;
    }
}

// Every file kNotRun and kRewrites name is a document the suite reads.
TEST(DocumentExamples, TheListsNameExistingDocuments)
{
    const std::vector<std::string> names = documents();
    for (const NotRun& n : kNotRun)
        EXPECT_NE(std::find(names.begin(), names.end(), n.file), names.end()) << n.file;
    for (const Rewrite& r : kRewrites)
        EXPECT_NE(std::find(names.begin(), names.end(), r.file), names.end()) << r.file;
}

} // namespace readme
} // namespace
} // namespace clshade
