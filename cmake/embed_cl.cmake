# OpenCL C kernels live in .cl files beside the host code that runs them, and are embedded at build
# time as a string constant (the program is built by the OpenCL driver at run time, as
# opencl::Device::program does).
#
# plasmaflow_embed_cl(TARGET FILE.cl NAME): generates <build>/generated/<dir of FILE>/<stem>.cl.hpp
# with `inline constexpr const char NAME[]` holding the file's text, regenerated when the file
# changes, and makes <build>/generated an include directory of TARGET. Include it as
# "backends/opencl/<stem>.cl.hpp".
if(CMAKE_SCRIPT_MODE_FILE)  # cmake -DIN=... -DOUT=... -DNAME=... -P embed_cl.cmake
  file(READ "${IN}" text)
  if(text MATCHES "\\)CLC\"")
    message(FATAL_ERROR "${IN} contains )CLC\", which would end the embedded string")
  endif()
  get_filename_component(in_name "${IN}" NAME)
  file(WRITE "${OUT}.tmp" "// Generated from ${in_name} by cmake/embed_cl.cmake; do not edit.\n#pragma once\n\nnamespace pf::opencl::cl_source {\ninline constexpr const char ${NAME}[] = R\"CLC(${text})CLC\";\n}  // namespace pf::opencl::cl_source\n")
  file(COPY_FILE "${OUT}.tmp" "${OUT}" ONLY_IF_DIFFERENT)
  file(REMOVE "${OUT}.tmp")
  return()
endif()

function(plasmaflow_embed_cl target cl_file name)
  get_filename_component(abs "${cl_file}" ABSOLUTE)
  file(RELATIVE_PATH rel "${PROJECT_SOURCE_DIR}" "${abs}")
  get_filename_component(rel_dir "${rel}" DIRECTORY)
  get_filename_component(stem "${rel}" NAME_WE)
  set(out "${PROJECT_BINARY_DIR}/generated/${rel_dir}/${stem}.cl.hpp")
  add_custom_command(OUTPUT "${out}"
    COMMAND ${CMAKE_COMMAND} -DIN=${abs} -DOUT=${out} -DNAME=${name} -P ${PROJECT_SOURCE_DIR}/cmake/embed_cl.cmake
    DEPENDS "${abs}" ${PROJECT_SOURCE_DIR}/cmake/embed_cl.cmake
    COMMENT "" VERBATIM)
  target_sources(${target} PRIVATE "${out}")
  target_include_directories(${target} PRIVATE "${PROJECT_BINARY_DIR}/generated")
endfunction()
