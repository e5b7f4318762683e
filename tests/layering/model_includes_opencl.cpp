// Must not compile as part of the model library: it uses OpenCL directly.
#include <CL/opencl.hpp>
