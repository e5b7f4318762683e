// Output files written whole or not at all, through symbolic links, never over each other.
//
// Every writer goes through a temporary file beside the file's final target that is renamed
// into place when it is whole. A path that is a symbolic link is written through: the file it
// names is replaced, the link stays. OutputFiles gathers the outputs of one run, checks them
// all before any work and renames them together at the end, once every one is complete.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace clshade {

// The file `file` names once its symbolic links are followed, those of its folders too (a
// dangling link gives the path it points to); `file` itself when it is not a link. Links
// under /proc (where /dev/stdout and /dev/fd lead) are not followed. Throws InputError for a
// loop of links.
std::filesystem::path resolve_output(const std::filesystem::path& file);

// A new name for a temporary file in the folder of resolve_output(file), with the same
// extension, unique within the host. Registered for remove_temporaries_on_signal until
// commit_file or discard_temporary.
std::filesystem::path temporary_path_for(const std::filesystem::path& file);

// Renames `temporary` onto resolve_output(file) (same folder); removes `temporary` and
// throws InputError on failure.
void commit_file(const std::filesystem::path& temporary, const std::filesystem::path& file);

// Removes a temporary that will not be committed (no error if it is not there).
void discard_temporary(const std::filesystem::path& temporary);

// From now on, SIGINT and SIGTERM remove the temporaries not yet committed or discarded and
// end the process with exit code 130. For a single render, which has nothing to resume.
void remove_temporaries_on_signal();

// The outputs of one run. Not copyable; uncommitted temporaries are removed on destruction.
class OutputFiles {
public:
    OutputFiles() = default;
    OutputFiles(const OutputFiles&) = delete;
    OutputFiles& operator=(const OutputFiles&) = delete;
    ~OutputFiles();

    // Adds the output `file`, given by the command-line option `option` (for messages), and
    // returns the temporary path its writer writes to (directly: it is already a
    // temporary). Throws InputError when its folder does not exist, when it exists and is
    // not a regular file or a link to one, when it is under /proc, when an output added
    // before names the same file (links followed, hard links too), or when no file can be
    // created in its folder. The temporary exists (empty) from then on.
    std::filesystem::path add(const std::filesystem::path& file, const std::string& option);

    // The option and file of an added output's temporary, for messages: `-o: "x.png"`.
    std::string describe(const std::filesystem::path& temporary) const;

    // Renames every temporary onto its file, in the order added. On a failure the
    // temporaries not yet renamed are removed, and InputError is thrown (the files renamed
    // before stay: a rename within a folder fails only when the folder itself goes).
    void commit();

private:
    struct Entry {
        std::filesystem::path file, target, temporary;
        std::string option;
    };
    std::vector<Entry> entries_;
};

} // namespace clshade
