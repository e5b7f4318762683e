# The clshade library (everything but main) and the clshade executable.
add_library(clshade_core STATIC
  batch.cpp
  coverage.cpp
  driver_cache.cpp
  exr_header.cpp
  gbuffer.cpp
  image.cpp
  image_compare.cpp
  image_diff.cpp
  image_encode.cpp
  kernel_sources.cpp
  mesh.cpp
  mesh_header.cpp
  oiio_module_loader.cpp
  opencl_runtime.cpp
  process_clock.cpp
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
  PRIVATE clshade_kernels OpenMeshCore OpenEXR::OpenEXR PkgConfig::libdeflate ${CMAKE_DL_LIBS}
          clshade_warnings)
target_compile_definitions(clshade_core PUBLIC GLM_FORCE_XYZW_ONLY)

# What needs OpenImageIO (texture files, images read back, G-buffer EXR files) is a module
# that clshade_core loads with dlopen() on first use (host/oiio_module.h): linking
# OpenImageIO costs every process ~0.3 s of library loading before main(). It is built
# next to the clshade executable, where the loader looks first; the loader also knows
# this build path, for the tests and benchmarks in other folders.
add_library(clshade_oiio MODULE oiio_module.cpp exr_header.cpp gbuffer.cpp)
target_include_directories(clshade_oiio PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(clshade_oiio PRIVATE OpenImageIO::OpenImageIO glm::glm clshade_warnings)
target_compile_definitions(clshade_oiio PRIVATE GLM_FORCE_XYZW_ONLY)
set_target_properties(clshade_oiio PROPERTIES PREFIX "lib" CXX_VISIBILITY_PRESET hidden
                                              VISIBILITY_INLINES_HIDDEN ON)
set_source_files_properties(oiio_module_loader.cpp PROPERTIES COMPILE_DEFINITIONS
  "CLSHADE_OIIO_MODULE_BUILD_PATH=\"$<TARGET_FILE:clshade_oiio>\"")
add_dependencies(clshade_core clshade_oiio)

add_executable(clshade main.cpp)
target_link_libraries(clshade PRIVATE clshade_core CLI11::CLI11 clshade_warnings)
