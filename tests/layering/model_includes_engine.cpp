// Must not compile as part of the model library: an engine header (above the model).
#include "host/shade/pixel_shader.h"
