// Small helpers for file names.
#pragma once

#include <cctype>
#include <filesystem>
#include <string>

namespace clshade {

// ASCII lower case.
inline std::string lower_ascii(std::string s)
{
    for (char& c : s)
        c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return s;
}

// The extension in lower case, with its dot: "scene.EXR" -> ".exr".
inline std::string lower_extension(const std::filesystem::path& file)
{
    return lower_ascii(file.extension().string());
}

} // namespace clshade
