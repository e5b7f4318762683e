#include "host/common/output_files.h"

#include <atomic>
#include <cerrno>
#include <cstring>

#include <fcntl.h>
#include <unistd.h>

#include "host/common/errors.h"

namespace clshade {
namespace {

namespace fs = std::filesystem;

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

} // namespace

fs::path resolve_output(const fs::path& file)
{
    fs::path p = file;
    // 40 links, as Linux's own limit (ELOOP).
    for (int hops = 0; hops < 40; ++hops) {
        std::error_code ec;
        // /proc's links (/dev/stdout's /proc/self/fd/1) name open descriptors: not followed.
        if (!fs::is_symlink(fs::symlink_status(p, ec)) || p.string().rfind("/proc/", 0) == 0)
            return p;
        const fs::path target = fs::read_symlink(p, ec);
        if (ec)
            return p;
        p = target.is_absolute() ? target : (p.parent_path() / target).lexically_normal();
    }
    throw input_error(file.string(), ": too many levels of symbolic links, expected a file or a link to one");
}

fs::path temporary_path_for(const fs::path& file)
{
    static std::atomic<int> counter{0};
    const fs::path target = resolve_output(file);
    const std::string name = "." + target.stem().string() + ".tmp-" + std::to_string(getpid()) + "-" +
                             std::to_string(counter++) + target.extension().string();
    return target.parent_path() / name;
}

void commit_file(const fs::path& temporary, const fs::path& file)
{
    std::error_code ec;
    fs::rename(temporary, resolve_output(file), ec);
    if (ec) {
        fs::remove(temporary, ec);
        throw input_error(file.string(), ": cannot write the output (rename failed: ", ec.message(), ")");
    }
}

OutputFiles::~OutputFiles()
{
    std::error_code ec;
    for (const Entry& e : entries_)
        if (!e.temporary.empty())
            fs::remove(e.temporary, ec);
}

fs::path OutputFiles::add(const fs::path& file, const std::string& option)
{
    Entry e{file, resolve_output(file), {}, option};
    const std::string named = option + ": \"" + file.string() + "\"";
    const fs::path dir = e.target.parent_path().empty() ? "." : e.target.parent_path();
    std::error_code ec;
    if (!fs::is_directory(dir, ec))
        throw input_error(named, ": the folder \"", dir.string(), "\" does not exist");
    // /dev/stdout and the like are links into /proc/self/fd: a descriptor, not a file to replace.
    if (e.target.lexically_normal().string().rfind("/proc/", 0) == 0)
        throw input_error(named, ": is under /proc (", e.target.string(),
                          ": a process's open files), expected a regular file to write",
                          option == "--stats" ? " (`--stats -` writes to the standard output)" : "");
    const fs::file_status status = fs::status(e.target, ec);
    if (fs::exists(status) && !fs::is_regular_file(status))
        throw input_error(named, ": is ", kind_of(status.type()),
                          ", expected a regular file (or a link to one) to write",
                          option == "--stats" ? " (`--stats -` writes to the standard output)" : "");
    for (const Entry& other : entries_)
        if (same_file(other.target, e.target))
            throw input_error(named, ": ", other.option, " writes \"", other.file.string(),
                              "\", the same file; expected a different file for each output");
    e.temporary = temporary_path_for(e.target);
    const int fd = ::open(e.temporary.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
    if (fd < 0)
        throw input_error(named, ": cannot create a file in the folder \"", dir.string(), "\" (",
                          std::strerror(errno), ")");
    ::close(fd);
    entries_.push_back(e);
    return e.temporary;
}

void OutputFiles::commit()
{
    for (Entry& e : entries_) {
        commit_file(e.temporary, e.target); // removes its own temporary on failure
        e.temporary.clear();
    }
}

} // namespace clshade
