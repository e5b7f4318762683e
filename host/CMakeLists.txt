# clshade's host code in three layers, each a library that may use only the ones below it:
#
#   clshade_model   scene, mesh, texture, raster, gbuffer, image, model, reference:
#                   everything that runs on the host alone; no OpenCL
#   clshade_engine  opencl, shade, render, batch: the kernels and the pipeline around them
#   clshade         cli: the executable
#
# and clshade_testing (the stress generator, image comparison, test shapes, mapping assets;
# clshade_testing_images writes images with OpenImageIO), which only
# the tests, benchmarks, tools and fuzzers link. The model layer compiles against a folder
# of guard headers that shadows <CL/...>, and every engine header refuses the model
# layer, so an OpenCL include there fails the build (the LayerGuard tests prove it).
#
# What needs OpenImageIO (texture files, images read back, G-buffer EXR files) is the
# module clshade_oiio, which the model library loads with dlopen() on first use
# (host/image/oiio_module.h): linking OpenImageIO costs every process ~0.3 s of library
# loading before main().

add_library(clshade_model STATIC
  common/file_cache.cpp
  common/output_files.cpp
  common/process_clock.cpp
  gbuffer/exr_header.cpp
  gbuffer/gbuffer.cpp
  image/image.cpp
  image/image_diff.cpp
  image/image_encode.cpp
  image/exr_encode.cpp
  image/zlib_stream.cpp
  image/oiio_module_loader.cpp
  mesh/mesh.cpp
  mesh/mesh_header.cpp
  mesh/mesh_obj.cpp
  mesh/mesh_off.cpp
  mesh/mesh_ply.cpp
  mesh/mesh_raw.cpp
  mesh/mesh_stl.cpp
  mesh/material_split.cpp
  mesh/tangents.cpp
  model/kernel_variant.cpp
  model/shading_inputs.cpp
  raster/coverage.cpp
  raster/rasterizer.cpp
  reference/mapping_reference.cpp
  reference/reference.cpp
  scene/mtl.cpp
  scene/scene.cpp
  scene/scene_overrides.cpp
  texture/sampling.cpp
  texture/texture.cpp
  texture/texture_cache.cpp
  texture/uv_generation.cpp)
# The files with the hot loops (mesh readers, rasterizer, encoders, texture sampling and
# conversion, the host side of the shaders, the double reference, image differences) are
# compiled each on its own, as they were measured, outside the unity build (top
# CMakeLists.txt): in a unity translation unit GCC inlines differently, and reading the
# bunny's OBJ took 28.3 ms against 23.3 ms (best of 7, clshade-bench-mesh, alternating).
set_source_files_properties(
  gbuffer/gbuffer.cpp image/image_diff.cpp image/image_encode.cpp image/exr_encode.cpp image/zlib_stream.cpp
  mesh/mesh_obj.cpp mesh/mesh_off.cpp mesh/mesh_ply.cpp mesh/mesh_raw.cpp mesh/mesh_stl.cpp mesh/tangents.cpp
  raster/coverage.cpp raster/rasterizer.cpp reference/reference.cpp reference/mapping_reference.cpp
  texture/sampling.cpp texture/texture.cpp shade/pixel_shader.cpp shade/vertex_shader.cpp
  PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
target_include_directories(clshade_model PUBLIC ${PROJECT_SOURCE_DIR})
target_include_directories(clshade_model BEFORE PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/common/no_opencl)
target_compile_definitions(clshade_model PUBLIC GLM_FORCE_XYZW_ONLY PRIVATE CLSHADE_MODEL_LAYER)
target_link_libraries(clshade_model
  PUBLIC glm::glm nlohmann_json::nlohmann_json Threads::Threads
  PRIVATE OpenEXR::OpenEXR PkgConfig::libdeflate PkgConfig::libisal ${CMAKE_DL_LIBS} clshade_warnings)

# The OpenImageIO module, built next to the clshade executable, where the loader looks
# first; then where `cmake --install` puts it, CLSHADE_INSTALL_MODULE_DIR of the prefix,
# which the loader finds relative to the executable (bin/../lib/clshade: the installed
# tree can move); then this build path, for the tests and benchmarks in other folders of
# the build (host/image/oiio_module_loader.cpp).
set(CLSHADE_INSTALL_MODULE_DIR "lib/clshade")
add_library(clshade_oiio MODULE image/oiio_module.cpp gbuffer/exr_header.cpp gbuffer/gbuffer.cpp)
target_include_directories(clshade_oiio PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(clshade_oiio PRIVATE OpenImageIO::OpenImageIO glm::glm clshade_warnings)
target_compile_definitions(clshade_oiio PRIVATE GLM_FORCE_XYZW_ONLY)
set_target_properties(clshade_oiio PROPERTIES PREFIX "lib" CXX_VISIBILITY_PRESET hidden
                                              VISIBILITY_INLINES_HIDDEN ON
                                              LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set_source_files_properties(image/oiio_module_loader.cpp PROPERTIES COMPILE_DEFINITIONS
  "CLSHADE_OIIO_MODULE_BUILD_PATH=\"$<TARGET_FILE:clshade_oiio>\";CLSHADE_BUILD_DIR=\"${PROJECT_BINARY_DIR}\";CLSHADE_OIIO_MODULE_INSTALL_DIR=\"../${CLSHADE_INSTALL_MODULE_DIR}\"")
add_dependencies(clshade_model clshade_oiio)

add_library(clshade_engine STATIC
  batch/batch.cpp
  batch/batch_shard.cpp
  batch/batch_status.cpp
  batch/progress.cpp
  opencl/device_options.cpp
  opencl/driver_cache.cpp
  opencl/kernel_sources.cpp
  opencl/opencl_runtime.cpp
  opencl/program_cache.cpp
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
  testing/mapping_assets.cpp
  testing/shapes.cpp
  testing/stress.cpp)
target_link_libraries(clshade_testing PUBLIC clshade_engine PRIVATE clshade_warnings)

# Writing the generated images as files (tests, tools): links OpenImageIO directly.
add_library(clshade_testing_images STATIC testing/image_files.cpp)
target_link_libraries(clshade_testing_images
  PUBLIC clshade_testing PRIVATE OpenImageIO::OpenImageIO clshade_warnings)

# --version's text: the project's version and the source tree's `git describe`, written at
# every build into version.cpp (rewritten only when it changes).
add_custom_target(clshade_version
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DVERSION=${PROJECT_VERSION}
          -DOUT=${CMAKE_CURRENT_BINARY_DIR}/version.cpp -P ${PROJECT_SOURCE_DIR}/cmake/version.cmake
  BYPRODUCTS ${CMAKE_CURRENT_BINARY_DIR}/version.cpp)
add_executable(clshade cli/main.cpp cli/commands.cpp cli/feedback.cpp ${CMAKE_CURRENT_BINARY_DIR}/version.cpp)
add_dependencies(clshade clshade_version)
# main.cpp (CLI11's templates) and the subcommands compile side by side, not as one unit.
set_source_files_properties(cli/commands.cpp PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
target_link_libraries(clshade PRIVATE clshade_engine CLI11::CLI11 clshade_warnings)

# `cmake --install build --prefix PREFIX`: PREFIX/bin/clshade and the module it loads,
# PREFIX/lib/clshade/libclshade_oiio.so (the kernels are inside the executable).
install(TARGETS clshade RUNTIME DESTINATION bin)
install(TARGETS clshade_oiio LIBRARY DESTINATION ${CLSHADE_INSTALL_MODULE_DIR})
