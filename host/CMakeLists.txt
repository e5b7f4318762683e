# The clshade library (everything but main) and the clshade executable.
add_library(clshade_core STATIC
  batch.cpp
  batch_shard.cpp
  batch_status.cpp
  coverage.cpp
  exr_header.cpp
  gbuffer.cpp
  image.cpp
  image_compare.cpp
  image_diff.cpp
  kernel_sources.cpp
  mesh.cpp
  mesh_header.cpp
  opencl_runtime.cpp
  progress.cpp
  rasterizer.cpp
  reference.cpp
  renderer.cpp
  scene.cpp
  shading.cpp
  stress.cpp
  texture.cpp
  vertex_render.cpp
  vertex_shading.cpp)
target_include_directories(clshade_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(clshade_core
  PUBLIC OpenCL::OpenCL glm::glm nlohmann_json::nlohmann_json Threads::Threads
  PRIVATE clshade_kernels OpenMeshCore OpenImageIO::OpenImageIO clshade_warnings)
target_compile_definitions(clshade_core PUBLIC GLM_FORCE_XYZW_ONLY)

add_executable(clshade main.cpp)
target_link_libraries(clshade PRIVATE clshade_core CLI11::CLI11 clshade_warnings)
