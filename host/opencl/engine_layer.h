// Included first by every header of the engine layer (host/opencl, shade, render, batch):
// the model library below it (built with CLSHADE_MODEL_LAYER) must not depend on them.
#pragma once

#ifdef CLSHADE_MODEL_LAYER
#error "an engine header (host/opencl, shade, render or batch) included from the model library (clshade_model)"
#endif
