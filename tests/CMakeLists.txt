find_package(GTest REQUIRED)
include(GoogleTest)

# One test binary: core tests, one file per node in tests/nodes/, CLI tests.
file(GLOB test_sources CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/core/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/nodes/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/render/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/render_gl/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/support/*.cpp)
add_executable(plasmaflow_tests ${test_sources})
target_link_libraries(plasmaflow_tests PRIVATE plasmaflow_cli plasmaflow_nodes plasmaflow_core
  HDF5::HDF5 plasmaflow_fftw nlohmann_json::nlohmann_json GTest::gtest GTest::gtest_main plasmaflow_warnings)
target_compile_definitions(plasmaflow_tests PRIVATE
  PLASMAFLOW_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  PLASMAFLOW_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared")
if(PLASMAFLOW_SANITIZE)
  target_sources(plasmaflow_tests PRIVATE sanitizer/default_options.cpp)
  target_compile_definitions(plasmaflow_tests PRIVATE
    PLASMAFLOW_UBSAN_SUPPRESSIONS="${CMAKE_CURRENT_SOURCE_DIR}/ubsan.supp")
endif()
# Every test gets a timeout so a deadlock fails fast instead of hanging CI.
gtest_discover_tests(plasmaflow_tests DISCOVERY_MODE PRE_TEST PROPERTIES TIMEOUT 300)
