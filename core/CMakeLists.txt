# The engine: data types, declarations, graph, JSON, validation, executor. Knows no concrete node.
add_library(plasmaflow_core STATIC
  atomic_file.cpp cache.cpp data_types.cpp errors.cpp executor.cpp graph.cpp graph_json.cpp
  node_decl.cpp node_type.cpp problems.cpp validate.cpp value.cpp unit_dimension.cpp)
target_include_directories(plasmaflow_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(plasmaflow_core PUBLIC TBB::tbb PRIVATE nlohmann_json::nlohmann_json plasmaflow_warnings)
