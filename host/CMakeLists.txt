# The clshade library (everything but main) and the clshade executable.
add_library(clshade_core STATIC
  gbuffer.cpp
  image.cpp
  kernel_sources.cpp
  mesh.cpp
  opencl_runtime.cpp
  rasterizer.cpp
  reference.cpp
  renderer.cpp
  scene.cpp
  shading.cpp)
target_include_directories(clshade_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(clshade_core
  PUBLIC OpenCL::OpenCL glm::glm nlohmann_json::nlohmann_json Threads::Threads
  PRIVATE clshade_kernels OpenMeshCore OpenImageIO::OpenImageIO clshade_warnings)
target_compile_definitions(clshade_core PUBLIC GLM_FORCE_XYZW_ONLY)

add_executable(clshade main.cpp)
target_link_libraries(clshade PRIVATE clshade_core CLI11::CLI11 clshade_warnings)
