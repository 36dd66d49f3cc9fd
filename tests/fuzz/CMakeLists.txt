# libFuzzer targets over the engine's core (see fuzz_graph_json.cpp). Run by scripts/test.sh for
# PLASMAFLOW_FUZZ_SECONDS each, seeded with graphs/*.json.
add_executable(fuzz_graph_json fuzz_graph_json.cpp ${PROJECT_SOURCE_DIR}/tests/support/test_nodes.cpp)
target_include_directories(fuzz_graph_json PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(fuzz_graph_json PRIVATE plasmaflow_core plasmaflow_warnings)
target_link_options(fuzz_graph_json PRIVATE -fsanitize=fuzzer,address,undefined)

# The PLY/OBJ/OFF readers (our own parsers): nodes/support/mesh_io.cpp and the core only, seeded
# with meshes the release build writes (tests/fuzz/seed_meshes.json, scripts/test.sh).
add_executable(fuzz_mesh_read fuzz_mesh_read.cpp ${PROJECT_SOURCE_DIR}/nodes/support/mesh_io.cpp)
target_include_directories(fuzz_mesh_read PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(fuzz_mesh_read PRIVATE plasmaflow_core plasmaflow_warnings)
target_link_options(fuzz_mesh_read PRIVATE -fsanitize=fuzzer,address,undefined)
