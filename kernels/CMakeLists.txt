# plasmaflow_kernels: the numerics, one folder per area (fft, poisson, isosurface, statistics,
# field_lines, alpha_shape, synthetic, volume, image). A kernel takes plain data and options and
# returns plain data: it never includes core/node_type.hpp, nodes/ or io/ (tests/architecture).
file(GLOB kernel_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*/*.cpp)
# The distributed potential (FFTW-MPI) exists in the MPI flavour only (added below).
list(REMOVE_ITEM kernel_sources ${CMAKE_CURRENT_SOURCE_DIR}/poisson/poisson_mpi.cpp)

# CGAL code lives in alpha_shape/cgal/ (not globbed above): its own library, so that its compile
# options (-frounding-math) and its compile cost stay in those few files.
file(GLOB cgal_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/alpha_shape/cgal/*.cpp)
add_library(plasmaflow_cgal STATIC ${cgal_sources})
target_include_directories(plasmaflow_cgal PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(plasmaflow_cgal PUBLIC plasmaflow_core PRIVATE CGAL::CGAL CGAL::TBB_support plasmaflow_warnings)

add_library(plasmaflow_kernels STATIC ${kernel_sources})
target_include_directories(plasmaflow_kernels PUBLIC ${PROJECT_SOURCE_DIR})
# kernels/volume works on render's value types (DataSummary, TransferFunction).
target_link_libraries(plasmaflow_kernels PUBLIC plasmaflow_core plasmaflow_render TBB::tbb
  PRIVATE plasmaflow_cgal plasmaflow_fftw plasmaflow_warnings)
if(PLASMAFLOW_MPI)
  target_sources(plasmaflow_kernels PRIVATE poisson/poisson_mpi.cpp)
endif()
