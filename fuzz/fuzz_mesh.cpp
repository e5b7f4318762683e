// A mesh loader on arbitrary bytes: the input is written to a file with the extension
// CLSHADE_FUZZ_EXTENSION (.obj, .ply, .off or .stl) and loaded with load_mesh, which must
// return a mesh that passes validate_mesh or throw InputError. A header that claims more
// than the file holds must not make it allocate (libFuzzer's -malloc_limit_mb reports it).
#include <cstdint>

#include "fuzz/fuzz_support.h"
#include "host/common/errors.h"
#include "host/mesh/mesh.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size)
{
    const std::filesystem::path file = clshade::fuzz::input_file(data, size, CLSHADE_FUZZ_EXTENSION);
    try {
        clshade::Mesh mesh = clshade::load_mesh(file, clshade::fuzz::kMaxBytes);
        clshade::validate_mesh(mesh, file.string()); // load_mesh's promise, checked again
    } catch (const clshade::InputError&) {
    }
    return 0;
}
