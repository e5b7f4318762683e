# One GoogleTest executable per tier, each a set of *_test.cpp files found by pattern so
# that adding a test file needs no edit here:
#   host_*_test.cpp    host code only (math, parser, rasterizer, files)
#   kernel_*_test.cpp  OpenCL kernels on the default device against the C++ reference
#   cli_*_test.cpp     the clshade executable end to end (cli_*_glref_test.cpp: against
#                      the OpenGL renderer, built only with CLSHADE_GLREF=ON)
find_package(GTest REQUIRED)

# How the test files themselves are compiled (appended to the build's flags). The
# sanitizer build (CMakePresets.json) compiles them at -O0, still instrumented: -O0 halves
# clang's time on a test file under ASan + UBSan, and the code under test keeps -O2.
set(CLSHADE_TEST_CODE_FLAGS "-O1" CACHE STRING "Compiler flags for the test files (not the code under test)")
separate_arguments(test_code_flags UNIX_COMMAND "${CLSHADE_TEST_CODE_FLAGS}")
include(GoogleTest)

add_library(clshade_test_support STATIC test_support.cpp mapping_assets.cpp)
# The tests write and read their own image files with OpenImageIO (the clshade libraries
# reach it through its module only).
target_link_libraries(clshade_test_support PUBLIC clshade_testing clshade_testing_images GTest::gtest OpenImageIO::OpenImageIO clshade_warnings)
target_compile_definitions(clshade_test_support PUBLIC
  CLSHADE_BINARY="$<TARGET_FILE:clshade>"
  CLSHADE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  CLSHADE_GLREF_BINARY="$<$<TARGET_EXISTS:clshade-glref>:$<TARGET_FILE:clshade-glref>>")

# The tiers built; the sanitizer build (CMakePresets.json) leaves out the kernel tier: its
# kernels run as PoCL's compiled code, which the sanitizers do not instrument, and the host
# code around them (launches, textures, the double reference) runs under the sanitizers
# in the CLI tests' renders.
set(CLSHADE_TEST_TIERS "host;kernel;cli" CACHE STRING "The test tiers to build (host, kernel, cli)")

foreach(tier ${CLSHADE_TEST_TIERS})
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${tier}_*_test.cpp)
  if(NOT TARGET clshade-glref)
    list(FILTER sources EXCLUDE REGEX "_glref_test\\.cpp$") # the OpenGL agreement tests need it
  endif()
  if(sources)
    add_executable(${tier}_tests ${sources})
    target_link_libraries(${tier}_tests PRIVATE clshade_test_support GTest::gtest_main clshade_warnings)
    # Compile time, which CI pays twice (release and sanitizer builds): the headers every
    # test file includes are parsed once per executable (a precompiled header), the files
    # of a tier are compiled eight to a translation unit (the unity build of the top
    # CMakeLists.txt: a helper's name is unique in its tier, and a helper two files need
    # lives in test_support.h), and the tests' own code, which checks results rather than
    # setting speed, is compiled with CLSHADE_TEST_CODE_FLAGS (the code under test keeps
    # the build's own flags).
    target_precompile_headers(${tier}_tests PRIVATE <gtest/gtest.h> <nlohmann/json.hpp> <filesystem>
                              <string> <vector> <map> <fstream> <sstream> <cmath>)
    target_compile_options(${tier}_tests PRIVATE ${test_code_flags})
    if(tier STREQUAL "cli")
      add_dependencies(${tier}_tests clshade)
      if(TARGET clshade-glref)
        add_dependencies(${tier}_tests clshade-glref)
      endif()
    endif()
    # The tests share PoCL's kernel cache and clshade's program cache with every other
    # run of this user with the same CLSHADE_KERNEL_WARNINGS (both keyed by everything a program depends on), so the sanitizer
    # build's tests find the programs the release build's tests kept.
    if(tier STREQUAL "kernel")
      # The kernel tests run as two processes, GoogleTest's shards of the whole tier, not
      # as a process per test: the first program a process builds costs PoCL 1.3 s more
      # than the next (it loads its 9 MB kernel library), and with empty caches the tier
      # took 304 s of CPU as 63 processes against 227 s as one. A failure names its test
      # in the output; `build/tests/kernel_tests --gtest_filter=NAME` runs one test. The
      # shards start first (COST): they are the longest.
      foreach(shard 0 1)
        add_test(NAME KernelTier.Shard${shard}Of2 COMMAND kernel_tests)
        set_tests_properties(KernelTier.Shard${shard}Of2 PROPERTIES LABELS kernel COST 1000
                             ENVIRONMENT "GTEST_TOTAL_SHARDS=2;GTEST_SHARD_INDEX=${shard};CLSHADE_KERNEL_WARNINGS=strict")
      endforeach()
    else()
      # Every kernel the tests build is built with -Werror and Clang's warning groups
      # (host/opencl/device_options.h).
      gtest_discover_tests(${tier}_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS ${tier}
                           ENVIRONMENT CLSHADE_KERNEL_WARNINGS=strict)
    endif()
  endif()
endforeach()

# A test file whose own code does heavy work (a reference rasterizer walking every pixel)
# is optimised in every build, without the precompiled header (whose flags differ).
set_source_files_properties(host_raster_paths_test.cpp PROPERTIES SKIP_PRECOMPILE_HEADERS ON COMPILE_OPTIONS -O1)

# cli_independent_test.cpp reads the images and the G-buffer with OpenImageIO directly,
# not through clshade's own readers.
if(TARGET cli_tests)
  target_link_libraries(cli_tests PRIVATE OpenImageIO::OpenImageIO)
  # cli_readme_test.cpp runs the documents' commands with `build` linked to this build,
  # and installs it (cmake --install) to a temporary prefix.
  target_compile_definitions(cli_tests PRIVATE CLSHADE_BUILD_DIR="${PROJECT_BINARY_DIR}")
endif()

# The layering (host/CMakeLists.txt): a model-library file that includes OpenCL or an
# engine header fails to compile, and every model header compiles on its own terms.
set(model_flags -std=c++17 -fsyntax-only -DCLSHADE_MODEL_LAYER -DGLM_FORCE_XYZW_ONLY
                -I${PROJECT_SOURCE_DIR}/host/common/no_opencl -I${PROJECT_SOURCE_DIR})
add_test(NAME LayerGuard.ModelHeadersCompile
         COMMAND ${CMAKE_CXX_COMPILER} ${model_flags} ${CMAKE_CURRENT_SOURCE_DIR}/layering/model_headers.cpp)
add_test(NAME LayerGuard.ModelCannotIncludeOpenCL
         COMMAND ${CMAKE_CXX_COMPILER} ${model_flags} ${CMAKE_CURRENT_SOURCE_DIR}/layering/model_includes_opencl.cpp)
set_tests_properties(LayerGuard.ModelCannotIncludeOpenCL PROPERTIES
                     PASS_REGULAR_EXPRESSION "included from the model library \\(clshade_model\\), which must not use OpenCL")
add_test(NAME LayerGuard.ModelCannotIncludeTheEngine
         COMMAND ${CMAKE_CXX_COMPILER} ${model_flags} ${CMAKE_CURRENT_SOURCE_DIR}/layering/model_includes_engine.cpp)
set_tests_properties(LayerGuard.ModelCannotIncludeTheEngine PROPERTIES
                     PASS_REGULAR_EXPRESSION "an engine header .* included from the model library")
set_tests_properties(LayerGuard.ModelHeadersCompile LayerGuard.ModelCannotIncludeOpenCL
                     LayerGuard.ModelCannotIncludeTheEngine PROPERTIES LABELS host)
