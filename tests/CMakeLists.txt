find_package(GTest REQUIRED)
include(GoogleTest)

# A sanitizer report fails the test even when the process still exited 0 (a report from a worker
# thread cut off by the main thread's exit).
set(sanitizer_report "ERROR: AddressSanitizer;ERROR: LeakSanitizer;WARNING: ThreadSanitizer;SUMMARY: UndefinedBehaviorSanitizer")

if(PLASMAFLOW_MPI)
  # The MPI flavour runs the MPI tests only (the serial suite runs in the other flavours).
  add_subdirectory(mpi)
  return()
endif()

if(PLASMAFLOW_TSAN)
  # The ThreadSanitizer flavour tests what runs on several threads: the executor and its cache (and
  # the input-file hashing threads of provenance),
  # the ray caster, the GL render thread, the VolumeRender node and the editor's live evaluation
  # (scripts/build.sh tsan).
  file(GLOB tsan_sources CONFIGURE_DEPENDS
    ${CMAKE_CURRENT_SOURCE_DIR}/core/executor_test.cpp
    ${CMAKE_CURRENT_SOURCE_DIR}/core/provenance_test.cpp
    ${CMAKE_CURRENT_SOURCE_DIR}/render/*.cpp
    ${CMAKE_CURRENT_SOURCE_DIR}/render_gl/*.cpp
    ${CMAKE_CURRENT_SOURCE_DIR}/nodes/VolumeRender_test.cpp
    ${CMAKE_CURRENT_SOURCE_DIR}/viewer/evaluator_test.cpp
    ${CMAKE_CURRENT_SOURCE_DIR}/support/*.cpp)
  add_executable(plasmaflow_tsan_tests ${tsan_sources})
  target_link_libraries(plasmaflow_tsan_tests PRIVATE plasmaflow_editor_model plasmaflow_nodes plasmaflow_core plasmaflow_sanitizer_options
    nlohmann_json::nlohmann_json GTest::gtest GTest::gtest_main plasmaflow_warnings)
  target_compile_definitions(plasmaflow_tsan_tests PRIVATE
    PLASMAFLOW_SOURCE_DIR="${PROJECT_SOURCE_DIR}" PLASMAFLOW_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared")
  gtest_discover_tests(plasmaflow_tsan_tests DISCOVERY_MODE PRE_TEST
    PROPERTIES TIMEOUT 300 FAIL_REGULAR_EXPRESSION "${sanitizer_report}")
  return()
endif()

# One test binary: core tests, one file per node in tests/nodes/, CLI tests.
file(GLOB test_sources CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/core/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/nodes/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/render/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/render_gl/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/viewer/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/support/*.cpp)
add_executable(plasmaflow_tests ${test_sources})
target_link_libraries(plasmaflow_tests PRIVATE plasmaflow_cli plasmaflow_editor_model plasmaflow_nodes plasmaflow_core
  HDF5::HDF5 plasmaflow_fftw nlohmann_json::nlohmann_json GTest::gtest GTest::gtest_main plasmaflow_warnings)
target_compile_definitions(plasmaflow_tests PRIVATE
  PLASMAFLOW_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  PLASMAFLOW_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared")
target_link_libraries(plasmaflow_tests PRIVATE plasmaflow_sanitizer_options)
# The CLI stress test (tests/cli/render_stress_test.cpp) runs the built executable.
add_dependencies(plasmaflow_tests plasmaflow)
target_compile_definitions(plasmaflow_tests PRIVATE PLASMAFLOW_CLI_EXE="$<TARGET_FILE:plasmaflow>")
# Every test gets a timeout so a deadlock fails fast instead of hanging CI.
gtest_discover_tests(plasmaflow_tests DISCOVERY_MODE PRE_TEST
  PROPERTIES TIMEOUT 300 FAIL_REGULAR_EXPRESSION "${sanitizer_report}")
