// The G-buffer reader on arbitrary bytes written as a .exr file: read_gbuffer_exr must
// return a G-buffer of the size it claims or throw InputError.
#include <cstdint>

#include "fuzz/fuzz_support.h"
#include "host/common/errors.h"
#include "host/gbuffer/gbuffer.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size)
{
    const std::filesystem::path file = clshade::fuzz::input_file(data, size, ".exr");
    try {
        clshade::GBuffer g = clshade::read_gbuffer_exr(file, clshade::fuzz::kMaxBytes);
        if (g.width <= 0 || g.height <= 0 || g.material.size() != g.plane_size())
            __builtin_trap();
    } catch (const clshade::InputError&) {
    }
    return 0;
}
