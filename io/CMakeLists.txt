# plasmaflow_io: the file formats, one folder each (hdf5, openpmd, mesh, xdmf, png, provenance).
# A format reads and writes plain data and throws UserErrors that name the file; it never
# includes core/node_type.hpp or nodes/ (tests/architecture). It may use kernels/ (image
# differences for output comparison).
file(GLOB io_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*/*.cpp)
# The HDF5 reader helper is an executable of its own (below), not part of the library.
list(REMOVE_ITEM io_sources ${CMAKE_CURRENT_SOURCE_DIR}/hdf5/hdf5_reader_main.cpp)
# The parallel HDF5 writer exists in the MPI flavour only (serial HDF5 has no MPI-IO driver).
list(REMOVE_ITEM io_sources ${CMAKE_CURRENT_SOURCE_DIR}/hdf5/hdf5_parallel.cpp)

add_library(plasmaflow_io STATIC ${io_sources})
target_include_directories(plasmaflow_io PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(plasmaflow_io PUBLIC plasmaflow_core plasmaflow_kernels HDF5::HDF5
  PRIVATE PNG::PNG nlohmann_json::nlohmann_json plasmaflow_warnings)
if(PLASMAFLOW_MPI)
  target_sources(plasmaflow_io PRIVATE hdf5/hdf5_parallel.cpp)
endif()

# plasmaflow-hdf5-reader: the HDF5 calls a damaged file can crash, in a process of its own
# (hdf5/hdf5_isolated.hpp). HDF5 only, so it starts fast; built with the library so every
# executable linking it (CLI, tests, benchmarks) has it, found at run time beside the executable,
# in ../io/ of it, or at the path compiled into hdf5_isolated.cpp.
add_executable(plasmaflow-hdf5-reader hdf5/hdf5_reader_main.cpp)
include(${PROJECT_SOURCE_DIR}/cmake/hdf5_reader.cmake)
plasmaflow_link_hdf5_reader(plasmaflow-hdf5-reader)
add_dependencies(plasmaflow_io plasmaflow-hdf5-reader)
set_property(SOURCE hdf5/hdf5_isolated.cpp APPEND PROPERTY COMPILE_DEFINITIONS
  PLASMAFLOW_HDF5_READER_PATH="$<TARGET_FILE:plasmaflow-hdf5-reader>")
