# OpenGL slicing renderer (plasmaflow_render_gl): headless contexts through OSMesa (always) or an
# EGL device (when a GPU driver is present, chosen at run time), one GL loader for every context:
# glad2 generated at build time from Debian's python3-glad in multi-context ("--mx") mode, so each
# context carries its own function table and nothing GL-related is global.
find_program(GLAD_EXECUTABLE glad REQUIRED DOC "glad2 generator (Debian package python3-glad)")
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)
pkg_check_modules(EGL IMPORTED_TARGET egl)

set(glad_dir ${CMAKE_CURRENT_BINARY_DIR}/glad)
# --reproducible: use the specification bundled with the package (without it glad downloads one).
# --extensions "": GL 3.3 core only, which keeps the generated loader small.
add_custom_command(
  OUTPUT ${glad_dir}/src/gl.c ${glad_dir}/include/glad/gl.h
  COMMAND ${GLAD_EXECUTABLE} --api gl:core=3.3 --extensions "" --out-path ${glad_dir} --reproducible --quiet c --mx
  COMMENT "Generating the glad2 GL 3.3 core loader"
  VERBATIM)
add_library(plasmaflow_glad STATIC ${glad_dir}/src/gl.c)
target_include_directories(plasmaflow_glad SYSTEM PUBLIC ${glad_dir}/include)
set_target_properties(plasmaflow_glad PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_link_libraries(plasmaflow_glad PRIVATE ${CMAKE_DL_LIBS})

file(GLOB render_gl_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(plasmaflow_render_gl STATIC ${render_gl_sources})
target_include_directories(plasmaflow_render_gl PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(plasmaflow_render_gl PUBLIC plasmaflow_render
  PRIVATE plasmaflow_glad PkgConfig::OSMESA TBB::tbb ${CMAKE_DL_LIBS} plasmaflow_warnings)
if(EGL_FOUND)
  target_link_libraries(plasmaflow_render_gl PRIVATE PkgConfig::EGL)
  target_compile_definitions(plasmaflow_render_gl PRIVATE PLASMAFLOW_HAVE_EGL=1)
endif()
# Code that links the renderer (nodes/VolumeRender.cpp) offers method `slicing` where this is set.
target_compile_definitions(plasmaflow_render_gl INTERFACE PLASMAFLOW_HAVE_GL_RENDERER=1)
