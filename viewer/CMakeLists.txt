# The editing model and the live evaluation: no GUI dependency, unit-tested on their own (tests/viewer/).
add_library(plasmaflow_editor_model STATIC model/graph_document.cpp model/autosave.cpp model/evaluator.cpp)
target_include_directories(plasmaflow_editor_model PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(plasmaflow_editor_model PUBLIC plasmaflow_core PRIVATE plasmaflow_warnings)

# The window: GLFW 3 + Dear ImGui 1.86 (Debian's libimgui.a, with its GLFW and OpenGL3 backends).
find_package(glfw3 3.3 REQUIRED)
pkg_check_modules(IMGUI REQUIRED IMPORTED_TARGET imgui)
find_package(OpenGL REQUIRED COMPONENTS OpenGL)
add_library(plasmaflow_viewer STATIC
  platform/window.cpp
  app/editor.cpp app/canvas.cpp app/parameter_panel.cpp app/output_view.cpp app/event_script.cpp)
target_include_directories(plasmaflow_viewer PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(plasmaflow_viewer
  PUBLIC plasmaflow_editor_model plasmaflow_core
  PRIVATE plasmaflow_render plasmaflow_io plasmaflow_glad PkgConfig::IMGUI glfw OpenGL::GL ${CMAKE_DL_LIBS}
          nlohmann_json::nlohmann_json plasmaflow_warnings)
