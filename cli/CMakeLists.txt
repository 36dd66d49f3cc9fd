add_library(plasmaflow_cli STATIC cli.cpp edit.cpp node_docs.cpp progress.cpp provenance_cmd.cpp volume.cpp)
target_include_directories(plasmaflow_cli PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(plasmaflow_cli PUBLIC plasmaflow_nodes plasmaflow_core PRIVATE plasmaflow_viewer plasmaflow_warnings)
target_link_libraries(plasmaflow_cli PRIVATE HDF5::HDF5)  # volume: lists a file's datasets
target_link_libraries(plasmaflow_cli PRIVATE nlohmann_json::nlohmann_json)

# Sanitizer run-time options for every executable of a sanitizer build (sanitizer_options.cpp).
add_library(plasmaflow_sanitizer_options INTERFACE)
if(PLASMAFLOW_SANITIZE OR PLASMAFLOW_TSAN)
  add_library(plasmaflow_sanitizer_options_obj OBJECT sanitizer_options.cpp)
  target_compile_definitions(plasmaflow_sanitizer_options_obj PRIVATE
    $<$<BOOL:${PLASMAFLOW_SANITIZE}>:PLASMAFLOW_ASAN>
    $<$<BOOL:${PLASMAFLOW_TSAN}>:PLASMAFLOW_TSAN>
    PLASMAFLOW_TSAN_SUPPRESSIONS="${PROJECT_SOURCE_DIR}/tests/tsan.supp")
  target_link_libraries(plasmaflow_sanitizer_options_obj PRIVATE plasmaflow_warnings)
  target_sources(plasmaflow_sanitizer_options INTERFACE $<TARGET_OBJECTS:plasmaflow_sanitizer_options_obj>)
endif()

add_executable(plasmaflow main.cpp)
target_link_libraries(plasmaflow PRIVATE plasmaflow_cli plasmaflow_sanitizer_options plasmaflow_warnings)
