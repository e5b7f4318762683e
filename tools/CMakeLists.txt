# Tools: make_edge_gbuffer writes the stress suite's edge cases as G-buffer EXR files and
# scenes for `clshade shade` (README, "Accuracy").
add_executable(make_edge_gbuffer make_edge_gbuffer.cpp)
target_link_libraries(make_edge_gbuffer PRIVATE clshade_testing clshade_warnings)
