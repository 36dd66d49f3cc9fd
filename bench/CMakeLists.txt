find_package(benchmark REQUIRED)

add_executable(bench_engine engine_overhead.cpp)
target_link_libraries(bench_engine PRIVATE plasmaflow_core benchmark::benchmark plasmaflow_warnings)

# Gradient node on the full 241 x 401 x 401 grid vs numpy.gradient (bench/numpy_gradient.py, same run).
add_executable(bench_gradient gradient.cpp)
target_link_libraries(bench_gradient PRIVATE plasmaflow_nodes plasmaflow_core benchmark::benchmark plasmaflow_warnings)
target_compile_definitions(bench_gradient PRIVATE PLASMAFLOW_BENCH_DIR="${CMAKE_CURRENT_SOURCE_DIR}")

add_executable(bench_potential potential.cpp)
target_link_libraries(bench_potential PRIVATE plasmaflow_nodes plasmaflow_core plasmaflow_warnings)
target_compile_definitions(bench_potential PRIVATE PLASMAFLOW_BENCH_DIR="${CMAKE_CURRENT_SOURCE_DIR}")

# ReadOpenPMDMesh (C order, F order, unitSI scaling) vs ReadHDF5 on the same samples, same run.
add_executable(bench_openpmd_read openpmd_read.cpp)
target_link_libraries(bench_openpmd_read PRIVATE plasmaflow_nodes plasmaflow_core HDF5::HDF5 plasmaflow_warnings)
