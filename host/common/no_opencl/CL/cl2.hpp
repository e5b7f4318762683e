// Shadows <CL/cl2.hpp> for the model library (host/CMakeLists.txt): the model layer must not
// use OpenCL.
#error "<CL/cl2.hpp> included from the model library (clshade_model), which must not use OpenCL"
