cmake_minimum_required(VERSION 3.25)
project(plasmaflow VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(PLASMAFLOW_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(PLASMAFLOW_WERROR "Treat warnings in plasmaflow's own code as errors" OFF)
option(PLASMAFLOW_BUILD_TESTS "Build the test suite" ON)
option(PLASMAFLOW_BUILD_BENCH "Build the benchmarks" ON)
option(PLASMAFLOW_BUILD_PYTHON "Build the Python module (python/, pybind11) when pybind11 is installed" ON)
# The MPI flavour (scripts/build.sh mpi): OpenMPI, FFTW-MPI and parallel HDF5 from Debian; the
# same graphs run on several ranks (core/communicator.hpp, docs/mpi.md). Off: the serial build.
option(PLASMAFLOW_MPI "Build the MPI flavour" OFF)
# The Python module links every static library into one shared object, so all of them are
# position independent. -fno-semantic-interposition keeps GCC inlining and calling our own
# functions directly, as without -fPIC (with plain -fPIC the executor's per-node overhead doubled:
# bench_engine, 8.7 -> 16.4 us); nothing of ours is meant to be interposed.
if(NOT DEFINED CMAKE_POSITION_INDEPENDENT_CODE AND PLASMAFLOW_BUILD_PYTHON AND NOT PLASMAFLOW_SANITIZE
   AND NOT PLASMAFLOW_TSAN)
  set(CMAKE_POSITION_INDEPENDENT_CODE ON)
endif()
add_compile_options($<$<COMPILE_LANG_AND_ID:CXX,GNU>:-fno-semantic-interposition>
                    $<$<COMPILE_LANG_AND_ID:C,GNU>:-fno-semantic-interposition>)

find_package(PkgConfig REQUIRED)
find_package(TBB REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
if(PLASMAFLOW_MPI)
  find_package(MPI REQUIRED COMPONENTS C CXX)
  set(HDF5_PREFER_PARALLEL TRUE)  # libhdf5-openmpi-dev beside the serial one: take the parallel
endif()
find_package(HDF5 REQUIRED COMPONENTS C)
if(PLASMAFLOW_MPI)
  if(NOT HDF5_IS_PARALLEL)
    message(FATAL_ERROR "PLASMAFLOW_MPI needs parallel HDF5 (Debian: libhdf5-openmpi-dev); found a serial one")
  endif()
  # Parallel HDF5's headers include mpi.h, which its imported target does not say.
  set_property(TARGET HDF5::HDF5 APPEND PROPERTY INTERFACE_LINK_LIBRARIES MPI::MPI_C)
endif()
find_package(OpenSSL REQUIRED COMPONENTS Crypto)  # SHA-256 of input files (provenance)
find_package(PNG REQUIRED)
find_package(OpenCL REQUIRED)  # the opencl backend (PoCL on CPUs, any GPU driver); VkFFT for its FFTs
# CGAL (header-only, with GMP/MPFR for exact fallbacks) for alpha shapes; TBB for Parallel_tag.
find_package(CGAL REQUIRED)
include(CGAL_TBB_support)
# FFTW ships no CMake config; pkg-config leaves out the threads libraries, found by hand.
pkg_check_modules(FFTW3F REQUIRED IMPORTED_TARGET fftw3f)
pkg_check_modules(FFTW3 REQUIRED IMPORTED_TARGET fftw3)
find_library(FFTW3F_THREADS_LIBRARY fftw3f_threads REQUIRED)
find_library(FFTW3_THREADS_LIBRARY fftw3_threads REQUIRED)
add_library(plasmaflow_fftw INTERFACE)
if(PLASMAFLOW_MPI)  # FFTW-MPI (libfftw3-mpi-dev): also no CMake config or pkg-config file
  find_library(FFTW3F_MPI_LIBRARY fftw3f_mpi REQUIRED)
  find_library(FFTW3_MPI_LIBRARY fftw3_mpi REQUIRED)
  target_link_libraries(plasmaflow_fftw INTERFACE ${FFTW3F_MPI_LIBRARY} ${FFTW3_MPI_LIBRARY} MPI::MPI_C)
endif()
target_link_libraries(plasmaflow_fftw INTERFACE ${FFTW3F_THREADS_LIBRARY} ${FFTW3_THREADS_LIBRARY}
                      PkgConfig::FFTW3F PkgConfig::FFTW3)

# Warnings and sanitizers for our own targets only (system headers stay quiet).
add_library(plasmaflow_warnings INTERFACE)
# -Wno-restrict: GCC 12 reports false -Wrestrict positives inside std::string concatenation at -O3
# (GCC bug 105329); our code has no restrict-qualified pointers.
target_compile_options(plasmaflow_warnings INTERFACE -Wall -Wextra -Wpedantic
                       $<$<CXX_COMPILER_ID:GNU>:-Wshadow=local -Wno-restrict> $<$<BOOL:${PLASMAFLOW_WERROR}>:-Werror>)
option(PLASMAFLOW_TSAN "Build with ThreadSanitizer (the executor, cache and render tests: scripts/build.sh tsan)" OFF)
if(PLASMAFLOW_SANITIZE AND PLASMAFLOW_TSAN)
  message(FATAL_ERROR "PLASMAFLOW_SANITIZE (ASan+UBSan) and PLASMAFLOW_TSAN cannot be combined")
endif()
if(PLASMAFLOW_TSAN)
  target_compile_options(plasmaflow_warnings INTERFACE -fsanitize=thread -fno-omit-frame-pointer)
  target_link_options(plasmaflow_warnings INTERFACE -fsanitize=thread)
endif()
if(PLASMAFLOW_SANITIZE)
  # halt_on_error=1 (cli/sanitizer_options.cpp) stops at the first report; core/CMakeLists.txt
  # says why the executor alone is built without UBSan's vptr check.
  target_compile_options(plasmaflow_warnings INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer)
  target_link_options(plasmaflow_warnings INTERFACE -fsanitize=address,undefined)
endif()

# libFuzzer targets (tests/fuzz/, clang only: scripts/build.sh fuzz): the engine's core, the fuzz
# targets and the node sources they read files with (tests/fuzz/CMakeLists.txt), under ASan + UBSan.
option(PLASMAFLOW_FUZZ "Build only the core and its libFuzzer targets (clang)" OFF)
if(PLASMAFLOW_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "PLASMAFLOW_FUZZ needs clang (libFuzzer): CC=clang CXX=clang++")
  endif()
  target_compile_options(plasmaflow_warnings INTERFACE -fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer)
  add_subdirectory(core)
  add_subdirectory(tests/fuzz)
  return()
endif()

if(PLASMAFLOW_BUILD_TESTS)
  enable_testing()  # before python/, which registers its pytest files
endif()
add_subdirectory(core)
add_subdirectory(render)
add_subdirectory(kernels)
add_subdirectory(io)
add_subdirectory(backends)
add_subdirectory(nodes)
add_subdirectory(viewer)
add_subdirectory(cli)
# Not in sanitizer builds: an instrumented module cannot load into an uninstrumented interpreter.
if(PLASMAFLOW_BUILD_PYTHON AND NOT PLASMAFLOW_SANITIZE AND NOT PLASMAFLOW_TSAN)
  add_subdirectory(python)
endif()

if(PLASMAFLOW_BUILD_TESTS)
  add_subdirectory(tests)
endif()
if(PLASMAFLOW_BUILD_BENCH)
  add_subdirectory(bench)
endif()
