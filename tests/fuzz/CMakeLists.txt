# libFuzzer targets over the engine's core (see fuzz_graph_json.cpp). Run by scripts/test.sh for
# PLASMAFLOW_FUZZ_SECONDS each, seeded with graphs/*.json.
add_executable(fuzz_graph_json fuzz_graph_json.cpp ${PROJECT_SOURCE_DIR}/tests/support/test_nodes.cpp)
target_include_directories(fuzz_graph_json PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(fuzz_graph_json PRIVATE plasmaflow_core plasmaflow_warnings)
target_link_options(fuzz_graph_json PRIVATE -fsanitize=fuzzer,address,undefined)

# The PLY/OBJ/OFF readers (our own parsers): io/mesh/ and the core only, seeded
# with meshes the release build writes (tests/fuzz/seed_meshes.json, scripts/test.sh).
file(GLOB fuzz_mesh_sources CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/io/mesh/*.cpp)
add_executable(fuzz_mesh_read fuzz_mesh_read.cpp ${fuzz_mesh_sources})
target_include_directories(fuzz_mesh_read PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(fuzz_mesh_read PRIVATE plasmaflow_core plasmaflow_warnings)
target_link_options(fuzz_mesh_read PRIVATE -fsanitize=fuzzer,address,undefined)

# The HDF5 readers and the openPMD layer, on mutated files: the nodes' HDF5 code and the helper
# process that checks each file first (io/hdf5/hdf5_isolated.hpp), built here uninstrumented
# (it is the sandbox a libhdf5 crash stays in). Seeded with files the release build writes
# (tests/fuzz/seed_hdf5.json, scripts/test.sh).
add_executable(fuzz_hdf5_reader_helper ${PROJECT_SOURCE_DIR}/io/hdf5/hdf5_reader_main.cpp)
include(${PROJECT_SOURCE_DIR}/cmake/hdf5_reader.cmake)
plasmaflow_link_hdf5_reader(fuzz_hdf5_reader_helper)
set(fuzz_hdf5_sources ${PROJECT_SOURCE_DIR}/io/hdf5/hdf5_file.cpp ${PROJECT_SOURCE_DIR}/io/hdf5/hdf5_isolated.cpp)
set_property(SOURCE ${PROJECT_SOURCE_DIR}/io/hdf5/hdf5_isolated.cpp APPEND PROPERTY COMPILE_DEFINITIONS
  PLASMAFLOW_HDF5_READER_PATH="$<TARGET_FILE:fuzz_hdf5_reader_helper>")

add_executable(fuzz_hdf5_read fuzz_hdf5_read.cpp ${fuzz_hdf5_sources} ${PROJECT_SOURCE_DIR}/nodes/ReadHDF5.cpp
  ${PROJECT_SOURCE_DIR}/nodes/ReadHDF5Particles.cpp ${PROJECT_SOURCE_DIR}/kernels/synthetic/synthetic_wakefield.cpp)
target_include_directories(fuzz_hdf5_read PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(fuzz_hdf5_read PRIVATE plasmaflow_core HDF5::HDF5 plasmaflow_warnings)
target_link_options(fuzz_hdf5_read PRIVATE -fsanitize=fuzzer,address,undefined)
add_dependencies(fuzz_hdf5_read fuzz_hdf5_reader_helper)

add_executable(fuzz_openpmd fuzz_openpmd.cpp ${fuzz_hdf5_sources} ${PROJECT_SOURCE_DIR}/io/openpmd/openpmd_series.cpp
  ${PROJECT_SOURCE_DIR}/io/openpmd/openpmd_mesh.cpp ${PROJECT_SOURCE_DIR}/io/openpmd/openpmd_particles.cpp)
target_include_directories(fuzz_openpmd PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(fuzz_openpmd PRIVATE plasmaflow_core HDF5::HDF5 plasmaflow_warnings)
target_link_options(fuzz_openpmd PRIVATE -fsanitize=fuzzer,address,undefined)
add_dependencies(fuzz_openpmd fuzz_hdf5_reader_helper)
