// Shadows <CL/opencl.hpp> for the model library (host/CMakeLists.txt): the model layer must not
// use OpenCL.
#error "<CL/opencl.hpp> included from the model library (clshade_model), which must not use OpenCL"
