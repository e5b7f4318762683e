// A file name as an MTL or OBJ file writes it (mtllib, map_Kd, bump, norm, ...), resolved
// against that file's folder. Exporters on Windows (3ds Max, Crytek's Sponza) write
// backslashes: they are separators here, as in every common loader.
#pragma once

#include <filesystem>
#include <string>

namespace clshade {

struct AssetPath {
    std::string written;            // as the file spells it
    std::filesystem::path resolved; // backslashes as '/', relative to the folder
    bool found = false;             // a regular file is there

    // "\"textures\\a.png\" (resolved as /abs/textures/a.png)", for messages.
    std::string both_spellings() const { return "\"" + written + "\" (resolved as " + resolved.string() + ")"; }
};

// Resolves `written` against `folder`: backslashes become '/', a relative path is taken
// from `folder`. When that names no regular file but the name as written does (a Linux
// file name holding a backslash), that one is used.
inline AssetPath resolve_asset_path(const std::string& written, const std::filesystem::path& folder)
{
    const auto from_folder = [&](const std::filesystem::path& p) { return p.is_relative() ? folder / p : p; };
    std::string separated = written;
    for (char& c : separated)
        if (c == '\\')
            c = '/';
    AssetPath out{written, from_folder(separated), false};
    std::error_code ec;
    out.found = std::filesystem::is_regular_file(out.resolved, ec);
    if (!out.found && separated != written) {
        const std::filesystem::path literal = from_folder(written);
        if (std::filesystem::is_regular_file(literal, ec)) {
            out.resolved = literal;
            out.found = true;
        }
    }
    return out;
}

} // namespace clshade
