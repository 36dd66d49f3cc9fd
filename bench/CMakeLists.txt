find_package(benchmark REQUIRED)

add_executable(bench_engine engine_overhead.cpp)
target_link_libraries(bench_engine PRIVATE plasmaflow_core benchmark::benchmark plasmaflow_warnings)

# Gradient node on the full 241 x 401 x 401 grid vs numpy.gradient (bench/numpy_gradient.py, same run).
add_executable(bench_gradient gradient.cpp)
target_link_libraries(bench_gradient PRIVATE plasmaflow_nodes plasmaflow_core benchmark::benchmark plasmaflow_warnings)
target_compile_definitions(bench_gradient PRIVATE PLASMAFLOW_BENCH_DIR="${CMAKE_CURRENT_SOURCE_DIR}")

# Running a case in its own process and reading the reference scripts' JSON (several benches).
add_library(bench_process STATIC bench_process.cpp)
target_include_directories(bench_process PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(bench_process PRIVATE plasmaflow_warnings)

add_executable(bench_potential potential.cpp)
target_link_libraries(bench_potential PRIVATE bench_process plasmaflow_nodes plasmaflow_core plasmaflow_warnings)
target_compile_definitions(bench_potential PRIVATE PLASMAFLOW_BENCH_DIR="${CMAKE_CURRENT_SOURCE_DIR}")

# ReadOpenPMDMesh (C order, F order, unitSI scaling) vs ReadHDF5 on the same samples, same run.
add_executable(bench_openpmd_read openpmd_read.cpp)
target_link_libraries(bench_openpmd_read PRIVATE plasmaflow_nodes plasmaflow_core HDF5::HDF5 plasmaflow_warnings)

# Surface distance (CGAL AABB tree) shared by the surface benchmarks; CGAL stays in these files.
add_library(bench_surface_support STATIC surface_distance.cpp alpha_reference.cpp)
target_link_libraries(bench_surface_support PUBLIC plasmaflow_core PRIVATE CGAL::CGAL plasmaflow_warnings)
target_include_directories(bench_surface_support PUBLIC ${PROJECT_SOURCE_DIR})

# AlphaShape on 100k / 1M wakefield electrons vs CGAL's textbook Alpha_shape_3 (same run).
add_executable(bench_alpha_shape alpha_shape.cpp)
target_link_libraries(bench_alpha_shape PRIVATE bench_process bench_surface_support plasmaflow_nodes plasmaflow_core plasmaflow_warnings)

# Isosurface on the built-in wakefield vs VTK flying edges and scikit-image (bench/iso_reference.py, same run).
add_executable(bench_isosurface isosurface.cpp)
target_link_libraries(bench_isosurface PRIVATE bench_process bench_surface_support plasmaflow_nodes plasmaflow_core plasmaflow_warnings)
target_compile_definitions(bench_isosurface PRIVATE PLASMAFLOW_BENCH_DIR="${CMAKE_CURRENT_SOURCE_DIR}")

# Volume rendering: GL slicing and the CPU ray caster on the full wakefield vs a 2048-slice reference,
# with ParaView (bench/paraview_volume.py) and VTK (bench/vtk_volume.py) side by side.
if(TARGET plasmaflow_render_gl)
  add_executable(bench_volume_render volume_render.cpp)
  target_link_libraries(bench_volume_render PRIVATE plasmaflow_nodes plasmaflow_render_gl plasmaflow_render plasmaflow_core plasmaflow_warnings)
  target_compile_definitions(bench_volume_render PRIVATE PLASMAFLOW_BENCH_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
  # First image, then a second of the same field with another camera: the render thread's kept texture.
  add_executable(bench_gl_second_image gl_second_image.cpp)
  target_link_libraries(bench_gl_second_image PRIVATE bench_process plasmaflow_nodes plasmaflow_render_gl plasmaflow_render plasmaflow_core plasmaflow_warnings)
endif()

# CPU ray caster alone on the full wakefield: time and error against a 2048-slice reference per slices/texture.
add_executable(bench_raycast raycast.cpp)
target_link_libraries(bench_raycast PRIVATE plasmaflow_nodes plasmaflow_render plasmaflow_core plasmaflow_warnings)

# What provenance costs: ReadHDF5 of 155 MB with and without hashing the file (same run).
add_executable(bench_provenance provenance_hash.cpp)
target_link_libraries(bench_provenance PRIVATE plasmaflow_nodes plasmaflow_core HDF5::HDF5 plasmaflow_warnings)

# Data requests: Slice, VolumeRender previews and Crop -> Isosurface with and without the request
# pass, on one 241 x 401 x 401 file, same run (bench/README.md "Data requests").
add_executable(bench_requests requests.cpp)
target_link_libraries(bench_requests PRIVATE plasmaflow_nodes plasmaflow_core plasmaflow_warnings)

# The OpenCL backend (PoCL here, any GPU elsewhere) vs the CPU path: the potential at the paper's
# Table 3 sizes and the full grid, with and without transfers, and potential + gradient (same run).
add_executable(bench_opencl opencl.cpp ${PROJECT_SOURCE_DIR}/tests/support/node_harness.cpp)
target_link_libraries(bench_opencl PRIVATE plasmaflow_nodes plasmaflow_core plasmaflow_warnings)

# The HDF5 crash guard: ReadHDF5 of 155 MB in-process vs through plasmaflow-hdf5-reader (same run).
add_executable(bench_isolated_read bench_isolated_read.cpp)
target_link_libraries(bench_isolated_read PRIVATE plasmaflow_nodes plasmaflow_core HDF5::HDF5 plasmaflow_warnings)
