find_package(benchmark REQUIRED)

add_executable(bench_engine engine_overhead.cpp)
target_link_libraries(bench_engine PRIVATE plasmaflow_core benchmark::benchmark plasmaflow_warnings)
