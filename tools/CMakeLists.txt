# Tools: make_edge_gbuffer writes the stress suite's edge cases as G-buffer EXR files and
# scenes for `clshade shade` (README, "Accuracy").
add_executable(make_edge_gbuffer make_edge_gbuffer.cpp)
target_link_libraries(make_edge_gbuffer PRIVATE clshade_testing clshade_warnings)

# make_mapping_assets writes the generated surface-mapping assets (host/testing/mapping_assets.h):
# the panels of README's mapping picture (tools/mapping_picture.sh) and meshes/bricks_mtl.*.
add_executable(make_mapping_assets make_mapping_assets.cpp)
target_link_libraries(make_mapping_assets PRIVATE clshade_testing_images clshade_warnings)
