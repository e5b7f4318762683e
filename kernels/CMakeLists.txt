# Embeds the OpenCL sources into the binary, so that clshade runs from any folder.
# Each file becomes one string; host/opencl/kernel_sources.cpp replaces a kernel's #include "x.h"
# lines by the header's text between #line markers, so that PoCL's diagnostics name
# kernels/FILE:LINE.
set(CLSHADE_KERNEL_FILES shade_pixels.cl shade_vertices.cl copy_gbuffer.cl)
set(CLSHADE_KERNEL_HEADERS diagnostics.h layout.h shading_model.h texture_sampling.h surface_mapping.h chunk_prefetch.h)
set(generated ${CMAKE_CURRENT_BINARY_DIR}/kernel_sources.cpp)
string(REPLACE ";" "," embedded "${CLSHADE_KERNEL_FILES};${CLSHADE_KERNEL_HEADERS}")
add_custom_command(
  OUTPUT ${generated}
  COMMAND ${CMAKE_COMMAND} -DKERNEL_DIR=${CMAKE_CURRENT_SOURCE_DIR}
          -DKERNELS=${embedded} -DOUTPUT=${generated}
          -P ${PROJECT_SOURCE_DIR}/cmake/EmbedKernels.cmake
  DEPENDS ${CLSHADE_KERNEL_FILES} ${CLSHADE_KERNEL_HEADERS} ${PROJECT_SOURCE_DIR}/cmake/EmbedKernels.cmake
  COMMENT "Embedding OpenCL kernels"
  VERBATIM)
add_library(clshade_kernels STATIC ${generated})
target_include_directories(clshade_kernels PUBLIC ${PROJECT_SOURCE_DIR})
