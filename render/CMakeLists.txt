# The rendering library shared by nodes and the viewer, so a headless run and the viewer draw the
# same picture: camera, transfer functions, colormaps, the CPU ray caster, overlays. Drawing only:
# the PNG format is io/png, image comparison kernels/image.
# render/gl/ (when present) adds the OpenGL slicing renderer as plasmaflow_render_gl.
file(GLOB render_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(plasmaflow_render STATIC ${render_sources})
target_include_directories(plasmaflow_render PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(plasmaflow_render PUBLIC plasmaflow_core TBB::tbb PRIVATE plasmaflow_warnings)

option(PLASMAFLOW_RENDER_GL "Build the OpenGL slicing renderer in render/gl when present" ON)
if(PLASMAFLOW_RENDER_GL AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/gl/CMakeLists.txt)
  add_subdirectory(gl)
endif()
