// Output files written whole or not at all, through symbolic links, never over each other.
//
// Every writer goes through a temporary file beside the file's final target that is renamed
// into place when it is whole. A path that is a symbolic link is written through: the file it
// names is replaced, the link stays. OutputFiles gathers the outputs of one run, checks them
// all before any work and commits them together at the end, so that a run leaves all of its
// outputs or none.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace clshade {

// The file `file` names once its symbolic links are followed (a dangling link gives the
// path it points to); `file` itself when it is not a link. Links under /proc (where
// /dev/stdout leads) are not followed. Throws InputError for a loop of links.
std::filesystem::path resolve_output(const std::filesystem::path& file);

// A new name for a temporary file in the folder of resolve_output(file), with the same
// extension, unique within the host.
std::filesystem::path temporary_path_for(const std::filesystem::path& file);

// Renames `temporary` onto resolve_output(file) (same folder); removes `temporary` and
// throws InputError on failure.
void commit_file(const std::filesystem::path& temporary, const std::filesystem::path& file);

// The outputs of one run. Not copyable; uncommitted temporaries are removed on destruction.
class OutputFiles {
public:
    OutputFiles() = default;
    OutputFiles(const OutputFiles&) = delete;
    OutputFiles& operator=(const OutputFiles&) = delete;
    ~OutputFiles();

    // Adds the output `file`, given by the command-line option `option` (for messages), and
    // returns the temporary path its writer writes to. Throws InputError when its folder
    // does not exist, when it exists and is not a regular file or a link to one, when an
    // output added before names the same file (links followed), or when no file can be
    // created in its folder. The temporary exists (empty) from then on.
    std::filesystem::path add(const std::filesystem::path& file, const std::string& option);

    // Renames every temporary onto its file, in the order added. On a failure the
    // temporaries not yet renamed are removed, and InputError is thrown.
    void commit();

private:
    struct Entry {
        std::filesystem::path file, target, temporary;
        std::string option;
    };
    std::vector<Entry> entries_;
};

} // namespace clshade
