#include "host/opencl/device_options.h"

#include <cstdlib>

#include "host/common/errors.h"

namespace clshade {

bool is_oclgrind(const std::string& platform) { return platform == "Oclgrind"; }

DeviceOptions device_options(const std::string& platform)
{
    DeviceOptions o;
    if (is_oclgrind(platform)) {
        o.build += " -DCLS_NO_VECTOR_REDUCE";
        o.copy_inputs = true;
    }
    const char* warnings = std::getenv("CLSHADE_KERNEL_WARNINGS");
    const std::string level = warnings != nullptr ? warnings : "";
    if (level == "strict")
        o.build += " -Werror -DCLS_STRICT_WARNINGS";
    else if (!level.empty())
        throw input_error("CLSHADE_KERNEL_WARNINGS: got \"", level, "\", expected \"strict\" or nothing");
    return o;
}

} // namespace clshade
