#include "host/common/output_files.h"

#include <array>
#include <atomic>
#include <cerrno>
#include <csignal>
#include <cstring>

#include <fcntl.h>
#include <unistd.h>

#include "host/common/errors.h"

namespace clshade {
namespace {

namespace fs = std::filesystem;

// The temporaries in flight, for the signal handler: fixed slots of fixed text, so that the
// handler only reads memory and calls unlink (both async-signal-safe). A slot is 0 free,
// 1 being filled or emptied, 2 holding a path. With every slot taken a temporary is not
// registered (it is left behind if a signal comes).
constexpr size_t kSlots = 32;
std::array<std::atomic<int>, kSlots> g_slot_state{};
char g_slot_path[kSlots][4096];

void register_temporary(const fs::path& temporary)
{
    const std::string& text = temporary.native();
    if (text.size() >= sizeof g_slot_path[0])
        return;
    for (size_t i = 0; i < kSlots; ++i) {
        int expected = 0;
        if (g_slot_state[i].compare_exchange_strong(expected, 1)) {
            std::memcpy(g_slot_path[i], text.c_str(), text.size() + 1);
            g_slot_state[i].store(2);
            return;
        }
    }
}

void unregister_temporary(const fs::path& temporary)
{
    for (size_t i = 0; i < kSlots; ++i) {
        int expected = 2;
        if (g_slot_state[i].load() == 2 && std::strcmp(g_slot_path[i], temporary.c_str()) == 0 &&
            g_slot_state[i].compare_exchange_strong(expected, 1)) {
            g_slot_state[i].store(0);
            return;
        }
    }
}

extern "C" void remove_temporaries_and_exit(int)
{
    for (size_t i = 0; i < kSlots; ++i)
        if (g_slot_state[i].load() == 2)
            unlink(g_slot_path[i]);
    _exit(130);
}

// What a path that is not a regular file is, for messages.
const char* kind_of(fs::file_type type)
{
    switch (type) {
    case fs::file_type::directory: return "a folder";
    case fs::file_type::character: return "a character device";
    case fs::file_type::block: return "a block device";
    case fs::file_type::fifo: return "a pipe";
    case fs::file_type::socket: return "a socket";
    default: return "not a regular file";
    }
}

// The same file, by the path once made absolute and normal, or by device and inode when
// both exist (hard links).
bool same_file(const fs::path& a, const fs::path& b)
{
    std::error_code ec;
    if (fs::weakly_canonical(fs::absolute(a, ec), ec) == fs::weakly_canonical(fs::absolute(b, ec), ec))
        return true;
    return fs::exists(a, ec) && fs::exists(b, ec) && fs::equivalent(a, b, ec);
}

bool under_proc(const fs::path& p) { return p.native().rfind("/proc/", 0) == 0; }

} // namespace

fs::path resolve_output(const fs::path& file)
{
    std::error_code ec;
    // The folder with its own links followed, so that a relative link's ".." starts from
    // where the link really is.
    const auto real_folder = [&ec](const fs::path& p) {
        return fs::weakly_canonical(fs::absolute(p.parent_path().empty() ? "." : p.parent_path(), ec), ec);
    };
    fs::path p = file;
    // 40 links, as Linux's own limit (ELOOP).
    for (int hops = 0; hops < 40; ++hops) {
        const fs::path folder = real_folder(p);
        // /proc's links (/dev/stdout's /proc/self/fd/1) name open descriptors: not followed.
        if (under_proc(folder / p.filename()) || !fs::is_symlink(fs::symlink_status(p, ec)))
            return hops == 0 && !under_proc(folder) ? p : folder / p.filename();
        const fs::path target = fs::read_symlink(p, ec);
        if (ec)
            return p;
        p = target.is_absolute() ? target : (folder / target).lexically_normal();
    }
    throw input_error(file.string(), ": too many levels of symbolic links, expected a file or a link to one");
}

fs::path temporary_path_for(const fs::path& file)
{
    static std::atomic<int> counter{0};
    const fs::path target = resolve_output(file);
    const std::string name = "." + target.stem().string() + ".tmp-" + std::to_string(getpid()) + "-" +
                             std::to_string(counter++) + target.extension().string();
    const fs::path temporary = target.parent_path() / name;
    register_temporary(temporary);
    return temporary;
}

void discard_temporary(const fs::path& temporary)
{
    std::error_code ec;
    fs::remove(temporary, ec);
    unregister_temporary(temporary);
}

void commit_file(const fs::path& temporary, const fs::path& file)
{
    std::error_code ec;
    fs::rename(temporary, resolve_output(file), ec);
    if (ec) {
        discard_temporary(temporary);
        throw input_error(file.string(), ": cannot write the output (rename failed: ", ec.message(), ")");
    }
    unregister_temporary(temporary);
}

void remove_temporaries_on_signal()
{
    struct sigaction action {};
    action.sa_handler = remove_temporaries_and_exit;
    sigemptyset(&action.sa_mask);
    sigaction(SIGINT, &action, nullptr);
    sigaction(SIGTERM, &action, nullptr);
}

OutputFiles::~OutputFiles()
{
    for (const Entry& e : entries_)
        if (!e.temporary.empty())
            discard_temporary(e.temporary);
}

fs::path OutputFiles::add(const fs::path& file, const std::string& option)
{
    Entry e{file, resolve_output(file), {}, option};
    const std::string named = option + ": \"" + file.string() + "\"";
    const std::string stats_hint = option == "--stats" ? " (`--stats -` writes to the standard output)" : "";
    const fs::path dir = e.target.parent_path().empty() ? "." : e.target.parent_path();
    if (under_proc(e.target))
        throw input_error(named, ": is under /proc (", e.target.string(),
                          ": a process's open files), expected a regular file to write", stats_hint);
    std::error_code ec;
    if (!fs::is_directory(dir, ec))
        throw input_error(named, ": the folder \"", dir.string(), "\" does not exist");
    const fs::file_status status = fs::status(e.target, ec);
    if (fs::exists(status) && !fs::is_regular_file(status))
        throw input_error(named, ": is ", kind_of(status.type()), ", expected a regular file (or a link to one) to write",
                          stats_hint);
    for (const Entry& other : entries_)
        if (same_file(other.target, e.target))
            throw input_error(named, ": ", other.option, " writes \"", other.file.string(),
                              "\", the same file; expected a different file for each output");
    e.temporary = temporary_path_for(e.target);
    const int fd = ::open(e.temporary.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
    if (fd < 0) {
        const int error = errno;
        unregister_temporary(e.temporary);
        throw input_error(named, ": cannot create a file in the folder \"", dir.string(), "\" (",
                          std::strerror(error), ")");
    }
    ::close(fd);
    entries_.push_back(e);
    return e.temporary;
}

std::string OutputFiles::describe(const fs::path& temporary) const
{
    for (const Entry& e : entries_)
        if (e.temporary == temporary)
            return e.option + ": \"" + e.file.string() + "\"";
    return "\"" + temporary.string() + "\"";
}

void OutputFiles::commit()
{
    for (Entry& e : entries_) {
        const fs::path temporary = e.temporary;
        e.temporary.clear(); // commit_file removes it on failure
        commit_file(temporary, e.target);
    }
}

} // namespace clshade
