// The part of clshade that uses OpenImageIO, built as its own shared module
// (libclshade_oiio.so) that the core loads with dlopen() on first use.
//
// Debian's OpenImageIO links about 250 shared libraries, whose loading and relocation cost
// about 0.3 s at every start of a process that links it; `clshade --help`, `info` and
// renders without textures or G-buffer files never need it. The clshade executable does
// not link OpenImageIO: textures, images read back (tests, batch checks) and G-buffer EXR
// files go through this interface. Rendered images are written without it
// (host/image/image_encode.h).
//
// The module is $CLSHADE_OIIO_MODULE (a file) when that is set; else it is looked for in
// the folder of the running executable (/proc/self/exe), then in the build folder it was
// built in.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "host/gbuffer/gbuffer.h"

namespace clshade {

// An image file's pixels, interleaved, top row first, straight (unassociated) alpha as
// stored.
struct ImageFile {
    int width = 0, height = 0, channels = 0;
    bool eight_bit = false;     // the file stores 8-bit unsigned channels
    std::vector<uint8_t> bytes; // when read as bytes
    std::vector<float> floats;  // when read as floats
};

enum class ReadAs { Float, Bytes, Native }; // Native: bytes for 8-bit files, else floats

struct ImageReadResult {
    enum Status { Ok, OpenFailed, ReadFailed } status = Ok;
    std::string error; // OpenImageIO's message when not Ok (may be empty)
};

// The module's entry points. Every function may throw InputError.
struct OiioModule {
    static constexpr int kAbi = 2; // bumped when this struct changes
    int abi = kAbi;
    // Opens `file`, calls `check` with its width, height, channel count and 8-bitness
    // (which may throw to refuse it before its pixels are allocated), then reads it.
    ImageReadResult (*read_image)(const std::string& file, ReadAs as,
                                  const std::function<void(const ImageFile&)>& check, ImageFile& out);
    // host/gbuffer.h: the G-buffer EXR, written to `temporary` (renamed by the caller;
    // messages name `file`), and read.
    void (*write_gbuffer_exr)(const GBuffer& gbuffer, const std::filesystem::path& temporary,
                              const std::filesystem::path& file);
    GBuffer (*read_gbuffer_exr)(const std::filesystem::path& file, size_t max_bytes);
};

// The loaded module (loaded once, on the first call; thread-safe). Throws InputError
// naming what was being done (`why`) when the module cannot be found or loaded.
const OiioModule& oiio_module(const std::string& why);

} // namespace clshade
