# clshade's host code in three layers, each a library that may use only the ones below it:
#
#   clshade_model   scene, mesh, texture, raster, gbuffer, image, model, reference:
#                   everything that runs on the host alone; no OpenCL
#   clshade_engine  opencl, shade, render, batch: the kernels and the pipeline around them
#   clshade         cli: the executable
#
# and clshade_testing (the stress generator, image comparison, test shapes), which only
# the tests, benchmarks, tools and fuzzers link. The model layer compiles against a folder
# of guard headers that shadows <CL/...>, and every engine header refuses the model
# layer, so an OpenCL include there fails the build (the LayerGuard tests prove it).

add_library(clshade_model STATIC
  gbuffer/exr_header.cpp
  gbuffer/gbuffer.cpp
  image/image.cpp
  image/image_diff.cpp
  mesh/mesh.cpp
  mesh/mesh_header.cpp
  model/kernel_variant.cpp
  model/shading_inputs.cpp
  raster/coverage.cpp
  raster/rasterizer.cpp
  reference/reference.cpp
  scene/scene.cpp
  texture/sampling.cpp
  texture/texture.cpp
  texture/uv_generation.cpp)
target_include_directories(clshade_model PUBLIC ${PROJECT_SOURCE_DIR})
target_include_directories(clshade_model BEFORE PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/common/no_opencl)
target_compile_definitions(clshade_model PUBLIC GLM_FORCE_XYZW_ONLY PRIVATE CLSHADE_MODEL_LAYER)
target_link_libraries(clshade_model
  PUBLIC glm::glm nlohmann_json::nlohmann_json Threads::Threads
  PRIVATE OpenMeshCore OpenImageIO::OpenImageIO clshade_warnings)

add_library(clshade_engine STATIC
  batch/batch.cpp
  batch/progress.cpp
  opencl/kernel_sources.cpp
  opencl/opencl_runtime.cpp
  opencl/shade_pixels_launch.cpp
  render/memory_budget.cpp
  render/renderer.cpp
  render/vertex_render.cpp
  shade/pixel_shader.cpp
  shade/vertex_shader.cpp)
target_link_libraries(clshade_engine
  PUBLIC clshade_model OpenCL::OpenCL
  PRIVATE clshade_kernels clshade_warnings)

add_library(clshade_testing STATIC
  testing/image_compare.cpp
  testing/shapes.cpp
  testing/stress.cpp)
target_link_libraries(clshade_testing PUBLIC clshade_engine PRIVATE OpenImageIO::OpenImageIO clshade_warnings)

add_executable(clshade cli/main.cpp)
target_link_libraries(clshade PRIVATE clshade_engine CLI11::CLI11 clshade_warnings)
