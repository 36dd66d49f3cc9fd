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

# Volume rendering: GL slicing and the CPU ray caster on the full wakefield vs a 2048-slice reference,
# with ParaView (bench/paraview_volume.py) and VTK (bench/vtk_volume.py) side by side.
if(TARGET plasmaflow_render_gl)
  add_executable(bench_volume_render volume_render.cpp)
  target_link_libraries(bench_volume_render PRIVATE plasmaflow_nodes plasmaflow_render_gl plasmaflow_render plasmaflow_core plasmaflow_warnings)
  target_compile_definitions(bench_volume_render PRIVATE PLASMAFLOW_BENCH_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
endif()

# CPU ray caster alone on the full wakefield: time and error against a 2048-slice reference per slices/texture.
add_executable(bench_raycast raycast.cpp)
target_link_libraries(bench_raycast PRIVATE plasmaflow_nodes plasmaflow_render plasmaflow_core plasmaflow_warnings)
