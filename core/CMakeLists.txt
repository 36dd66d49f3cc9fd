# The engine: data types, declarations, graph, JSON, validation, executor. Knows no concrete node.
add_library(plasmaflow_core STATIC
  atomic_file.cpp cache.cpp communicator.cpp slabs.cpp data_request.cpp data_types.cpp errors.cpp executor.cpp graph.cpp memory_plan.cpp graph_json.cpp
  sample_memory.cpp
  node_decl.cpp node_type.cpp problems.cpp provenance.cpp sha256.cpp subgraph.cpp validate.cpp value.cpp
  former_keys.cpp settings.cpp unit_dimension.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/version.cpp)
target_include_directories(plasmaflow_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(plasmaflow_core PUBLIC TBB::tbb PRIVATE OpenSSL::Crypto nlohmann_json::nlohmann_json plasmaflow_warnings)

# The version and git commit, regenerated at every build (the file changes only with the commit).
add_custom_target(plasmaflow_version_info
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DVERSION=${PROJECT_VERSION}
          -DOUT=${CMAKE_CURRENT_BINARY_DIR}/version.cpp -P ${PROJECT_SOURCE_DIR}/cmake/version_info.cmake
  BYPRODUCTS ${CMAKE_CURRENT_BINARY_DIR}/version.cpp
  COMMENT "" VERBATIM)
add_dependencies(plasmaflow_core plasmaflow_version_info)
if(PLASMAFLOW_MPI)
  target_sources(plasmaflow_core PRIVATE mpi_communicator.cpp)
  target_link_libraries(plasmaflow_core PUBLIC MPI::MPI_CXX)
  target_compile_definitions(plasmaflow_core PUBLIC PLASMAFLOW_MPI=1)
endif()

if(PLASMAFLOW_SANITIZE)
  # oneTBB 2021.8 releases a flow-graph task by running the base destructor and then casting `this`
  # to the derived task type (_flow_graph_impl.h, destruct_and_deallocate), which UBSan's vptr
  # check reports. A suppression by type name still let the report through under load (CI, two
  # cores, about one run in twenty), so the one file that instantiates TBB's flow-graph templates is
  # built without the vptr check; every other check, and vptr everywhere else, stays on.
  set_source_files_properties(executor.cpp PROPERTIES COMPILE_OPTIONS -fno-sanitize=vptr)
endif()
