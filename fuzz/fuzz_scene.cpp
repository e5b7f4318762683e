// The scene parser on arbitrary bytes read as JSON: parse_scene must accept the scene or
// throw InputError; nothing else (no crash, no other exception, no undefined behaviour).
#include <cstdint>

#include <nlohmann/json.hpp>

#include "host/common/errors.h"
#include "host/scene/scene.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size)
{
    const nlohmann::json doc = nlohmann::json::parse(data, data + size, nullptr, false);
    if (doc.is_discarded())
        return 0; // not JSON: load_scene reports that before parse_scene
    try {
        clshade::parse_scene(doc, "fuzz.json", "/nonexistent");
    } catch (const clshade::InputError&) {
    }
    return 0;
}
