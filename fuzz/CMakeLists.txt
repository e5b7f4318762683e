# libFuzzer targets (CLSHADE_FUZZ=ON, clang only): a separate build, see run_fuzzers.sh.
#
# Every clshade target is compiled with coverage instrumentation and AddressSanitizer +
# UndefinedBehaviorSanitizer (through clshade_warnings, which they all link); each fuzz_*
# executable links libFuzzer's main. System libraries (OpenMesh, OpenImageIO, OpenEXR) are
# not instrumented: the fuzzers find what their inputs do to clshade's code, and crashes,
# leaks and huge allocations wherever they happen.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "CLSHADE_FUZZ needs clang: configure with -DCMAKE_CXX_COMPILER=clang++")
endif()
target_compile_options(clshade_warnings INTERFACE -fsanitize=fuzzer-no-link,address,undefined
                                                  -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
target_link_options(clshade_warnings INTERFACE -fsanitize=address,undefined)

function(clshade_fuzzer name source)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE clshade_testing clshade_warnings)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  target_compile_definitions(${name} PRIVATE ${ARGN})
endfunction()

clshade_fuzzer(fuzz_scene fuzz_scene.cpp)
clshade_fuzzer(fuzz_job_file fuzz_job_file.cpp)
clshade_fuzzer(fuzz_mesh_obj fuzz_mesh.cpp CLSHADE_FUZZ_EXTENSION=".obj")
clshade_fuzzer(fuzz_mesh_ply fuzz_mesh.cpp CLSHADE_FUZZ_EXTENSION=".ply")
clshade_fuzzer(fuzz_mesh_off fuzz_mesh.cpp CLSHADE_FUZZ_EXTENSION=".off")
clshade_fuzzer(fuzz_mesh_stl fuzz_mesh.cpp CLSHADE_FUZZ_EXTENSION=".stl")
clshade_fuzzer(fuzz_gbuffer_exr fuzz_gbuffer.cpp)
add_custom_target(fuzzers DEPENDS fuzz_scene fuzz_job_file fuzz_mesh_obj fuzz_mesh_ply fuzz_mesh_off
                                  fuzz_mesh_stl fuzz_gbuffer_exr)
