add_library(plasmaflow_cli STATIC cli.cpp node_docs.cpp progress.cpp volume.cpp)
target_include_directories(plasmaflow_cli PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(plasmaflow_cli PUBLIC plasmaflow_nodes plasmaflow_core PRIVATE plasmaflow_warnings)
target_link_libraries(plasmaflow_cli PRIVATE HDF5::HDF5)  # volume: lists a file's datasets

add_executable(plasmaflow main.cpp)
target_link_libraries(plasmaflow PRIVATE plasmaflow_cli plasmaflow_warnings)
