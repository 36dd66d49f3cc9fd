find_package(GTest REQUIRED)
include(GoogleTest)

# A sanitizer report fails the test even when the process still exited 0 (a report from a worker
# thread cut off by the main thread's exit).
set(sanitizer_report "ERROR: AddressSanitizer;ERROR: LeakSanitizer;WARNING: ThreadSanitizer;SUMMARY: UndefinedBehaviorSanitizer")

# The test binaries build as unity builds: CMake concatenates their files in batches, so gtest's
# and the engine's headers are parsed once per batch instead of once per file (CI builds the tests
# twice, Release and Debug+ASan, on two cores). Every test file keeps its file-local helpers in a
# namespace of its own (namespace { namespace <file>_test {) and #undefs its macros at the end, so
# files concatenate in any order; helpers that several files share live in tests/support/.
# OFF builds one translation unit per file (to find a file that no longer compiles on its own).
# Measured (CPU seconds to compile the 65 files of plasmaflow_tests, Release / Debug+ASan, 2 cores):
# one translation unit per file 555 / 597 against 247 / 232 in batches of 8 (interleaved runs);
# batches of 8, 12 and 16 in one run 265 / 238, 230 / 211 and 222 / 190. 12 keeps most of the gain
# while an edited test file recompiles at most 11 others (the largest batch: about 50 s, 1.3 GB).
option(PLASMAFLOW_UNITY_TESTS "Build the test binaries as unity builds (batches of test files)" ON)
set(PLASMAFLOW_UNITY_TESTS_BATCH_SIZE 12 CACHE STRING "Test files per unity translation unit")
function(plasmaflow_unity_tests target)
  if(PLASMAFLOW_UNITY_TESTS)
    set_target_properties(${target} PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE ${PLASMAFLOW_UNITY_TESTS_BATCH_SIZE})
  endif()
endfunction()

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
  plasmaflow_unity_tests(plasmaflow_tsan_tests)
  target_link_libraries(plasmaflow_tsan_tests PRIVATE plasmaflow_editor_model plasmaflow_nodes plasmaflow_core plasmaflow_sanitizer_options
    nlohmann_json::nlohmann_json GTest::gtest GTest::gtest_main plasmaflow_warnings)
  target_compile_definitions(plasmaflow_tsan_tests PRIVATE
    PLASMAFLOW_SOURCE_DIR="${PROJECT_SOURCE_DIR}" PLASMAFLOW_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared")
  gtest_discover_tests(plasmaflow_tsan_tests DISCOVERY_MODE PRE_TEST
    PROPERTIES TIMEOUT 300 FAIL_REGULAR_EXPRESSION "${sanitizer_report}")
  return()
endif()

# One test binary; its folders mirror the source tree: core, io (one file per format), kernels,
# backends, nodes (one file per node), render, viewer, cli. tests/support/ holds the helpers.
file(GLOB test_sources CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/core/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/io/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/kernels/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/backends/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/nodes/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/render/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/render_gl/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/viewer/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/support/*.cpp)
add_executable(plasmaflow_tests ${test_sources})
plasmaflow_unity_tests(plasmaflow_tests)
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

# The layers (docs/architecture.md): which folder may include which, checked on the source tree;
# and the check itself, which must fail on each kind of break.
add_test(NAME architecture_layers COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/architecture/check_layers.sh ${PROJECT_SOURCE_DIR})
add_test(NAME architecture_layers_catch_breaks COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/architecture/check_layers_test.sh)
