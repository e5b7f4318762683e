// What an OpenEXR file's header claims, checked before OpenEXR reads it.
//
// OpenEXR (through OpenImageIO) allocates what the header says before it reads the data:
// an attribute's value by its stated size (a 40-byte file that claims a 1.7 GB attribute
// makes it allocate 1.7 GB), and the chunk offset table by the data window's size. So the
// header is walked here first: every attribute must fit in the file, the data window
// must be 1 to max_side pixels a side, and the offset table the data window implies must
// fit in the rest of the file. Files that pass are at most as costly to open as they are
// large (plus the image itself, which the caller bounds).
#pragma once

#include <cstdint>
#include <filesystem>

namespace clshade {

struct ExrClaim {
    int parts = 0;
    int width = 0, height = 0; // of the first part's data window
    int channels = 0;          // of the first part
    bool tiled = false;
    bool deep = false;
};

// Walks the header(s) of `file` (OpenEXR 2: single or multi-part, scanline or tiled).
// Throws InputError naming the file and what is wrong for a file that is not OpenEXR,
// a truncated header, an attribute larger than the file, a data window outside 1 to
// max_side pixels a side, or an offset table longer than the file.
ExrClaim inspect_exr_header(const std::filesystem::path& file, int max_side);

} // namespace clshade
