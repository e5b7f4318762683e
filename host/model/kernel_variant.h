// Which variant of the shading kernel a scene needs: the terms it can skip.
#pragma once

#include <string>

#include "host/model/shading_inputs.h"

namespace clshade {

// The OpenCL build options of the kernel variant for these inputs, e.g.
// "-DCLS_NO_SPECULAR -DCLS_SINGLE_MATERIAL". Exposed for tests and benchmarks.
std::string variant_options(const ShadingInputs& inputs, bool float_output, bool light_lists);

} // namespace clshade
