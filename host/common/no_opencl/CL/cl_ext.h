// Shadows <CL/cl_ext.h> for the model library (host/CMakeLists.txt): the model layer must not
// use OpenCL.
#error "<CL/cl_ext.h> included from the model library (clshade_model), which must not use OpenCL"
