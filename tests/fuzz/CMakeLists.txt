# libFuzzer targets over the engine's core (see fuzz_graph_json.cpp). Run by scripts/test.sh for
# PLASMAFLOW_FUZZ_SECONDS each, seeded with graphs/*.json.
add_executable(fuzz_graph_json fuzz_graph_json.cpp ${PROJECT_SOURCE_DIR}/tests/support/test_nodes.cpp)
target_include_directories(fuzz_graph_json PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(fuzz_graph_json PRIVATE plasmaflow_core plasmaflow_warnings)
target_link_options(fuzz_graph_json PRIVATE -fsanitize=fuzzer,address,undefined)
