// clshade's version, as --version prints it (the file defining these is generated at build
// time by cmake/version.cmake).
#pragma once

namespace clshade {

extern const char* const kVersion;        // the project's version (CMakeLists.txt)
extern const char* const kGitDescription; // `git describe --always --dirty --tags` of the build's tree

} // namespace clshade
