# plasmaflow_link_hdf5_reader(TARGET): links the HDF5 reader helper (io/hdf5/hdf5_reader_main.cpp)
# with HDF5's static library where there is one (Debian's libhdf5-dev has it). The shared one
# pulls in libcurl and ~30 more libraries for its S3 driver, and loading them was most of the
# helper's 20 ms start (5 ms static; bench/README.md "HDF5 crash guard"): every file's check pays it.
# Never instrumented, also in the sanitizer builds: it is the sandbox, and a libhdf5 crash in it
# must end it by the signal (ASan's handler would turn a SEGV into exit code 1 and a report).
function(plasmaflow_link_hdf5_reader target)
  # The warnings of plasmaflow_warnings (CMakeLists.txt), without its sanitizer flags.
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic $<$<CXX_COMPILER_ID:GNU>:-Wshadow=local -Wno-restrict>
                         $<$<BOOL:${PLASMAFLOW_WERROR}>:-Werror>)
  set(hdf5_static "")
  foreach(lib IN LISTS HDF5_C_LIBRARIES)
    if(lib MATCHES "/libhdf5\\.so$")
      string(REGEX REPLACE "\\.so$" ".a" candidate "${lib}")
      if(EXISTS "${candidate}")
        set(hdf5_static "${candidate}")
      endif()
    endif()
  endforeach()
  find_library(PLASMAFLOW_LIBSZ sz)
  find_library(PLASMAFLOW_LIBZ z)
  target_include_directories(${target} PRIVATE ${PROJECT_SOURCE_DIR})
  # The MPI flavour's HDF5 is the parallel one, whose static library needs MPI's: the shared one then.
  if(hdf5_static AND PLASMAFLOW_LIBSZ AND PLASMAFLOW_LIBZ AND NOT PLASMAFLOW_MPI)
    target_include_directories(${target} PRIVATE ${HDF5_C_INCLUDE_DIRS} ${HDF5_INCLUDE_DIRS})
    target_compile_definitions(${target} PRIVATE ${HDF5_DEFINITIONS})
    target_link_libraries(${target} PRIVATE "${hdf5_static}" ${PLASMAFLOW_LIBSZ} ${PLASMAFLOW_LIBZ} ${CMAKE_DL_LIBS} m
      pthread)
    target_link_options(${target} PRIVATE -static-libstdc++ -static-libgcc)
  else()
    target_link_libraries(${target} PRIVATE HDF5::HDF5)
  endif()
endfunction()
