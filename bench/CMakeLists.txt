# Benchmarks. One block per executable, each named after its source file; shared helpers
# live in clshade_bench_support.

# Helpers of clshade-bench (synthetic G-buffers and lights, timing, child processes).
add_library(clshade_bench_support STATIC bench_support.cpp)
target_link_libraries(clshade_bench_support PUBLIC clshade_testing PRIVATE clshade_warnings)

# The performance benchmark: `clshade-bench --out bench/results`.
add_executable(clshade-bench clshade_bench.cpp)
target_link_libraries(clshade-bench PRIVATE clshade_bench_support clshade_warnings)
target_compile_definitions(clshade-bench PRIVATE CLSHADE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
if(TARGET clshade-glref)
  # llvmpipe's time on the same scene, measured in the same run.
  target_compile_definitions(clshade-bench PRIVATE CLSHADE_GLREF_BINARY="$<TARGET_FILE:clshade-glref>")
  add_dependencies(clshade-bench clshade-glref)
endif()

# The accuracy benchmarks: the stress suite at full size, and precision modes
# against double at 1080p.
add_executable(stress_bench stress_bench.cpp)
target_link_libraries(stress_bench PRIVATE clshade_testing clshade_warnings)
add_executable(precision_bench precision_bench.cpp)
target_link_libraries(precision_bench PRIVATE clshade_testing clshade_warnings)

# Per-vertex against per-pixel shading: the tessellation sweep and the mesh rows,
# `clshade-bench-vertex OUTDIR [--scene SCENE.json]...`.
add_executable(clshade-bench-vertex vertex_sweep.cpp)
target_link_libraries(clshade-bench-vertex PRIVATE clshade_bench_support CLI11::CLI11 clshade_warnings)

# Batch throughput and memory: `cmake --build BUILD --target batch_bench` runs
# bench/batch_bench.sh (100 bunny lighting variations at 1080p as one batch against 100
# renders, and peak RSS of 1000 small jobs against 10).
add_custom_target(batch_bench
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/batch_bench.sh $<TARGET_FILE:clshade>
  DEPENDS clshade USES_TERMINAL VERBATIM)

# Mesh loading throughput: `clshade-bench-mesh [--runs N] FILE...` (best of N, MB/s).
add_executable(clshade-bench-mesh mesh_bench.cpp)
target_link_libraries(clshade-bench-mesh PRIVATE clshade_testing clshade_warnings)
