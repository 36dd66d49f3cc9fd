# The MPI tests (scripts/build.sh mpi): one gtest binary run by mpirun on 1, 2, 3 and 4 ranks (this
# machine has 2 cores: --oversubscribe), and the CLI on the example graphs under mpirun
# (run_graphs.sh). Every test has a timeout, so a rank that hangs fails the test.
file(GLOB mpi_test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(APPEND mpi_test_sources ${PROJECT_SOURCE_DIR}/tests/support/node_harness.cpp)
add_executable(plasmaflow_mpi_tests ${mpi_test_sources})
target_link_libraries(plasmaflow_mpi_tests PRIVATE plasmaflow_nodes plasmaflow_core plasmaflow_fftw HDF5::HDF5
  nlohmann_json::nlohmann_json GTest::gtest plasmaflow_warnings)
target_compile_definitions(plasmaflow_mpi_tests PRIVATE PLASMAFLOW_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  PLASMAFLOW_CLI_EXE="$<TARGET_FILE:plasmaflow>")
add_dependencies(plasmaflow_mpi_tests plasmaflow)
set(mpirun ${MPIEXEC_EXECUTABLE} --allow-run-as-root --oversubscribe --mca btl self,vader --mca btl_vader_single_copy_mechanism none)
foreach(n 1 2 3 4)
  add_test(NAME mpi_tests_np${n} COMMAND ${mpirun} ${MPIEXEC_NUMPROC_FLAG} ${n} $<TARGET_FILE:plasmaflow_mpi_tests>)
  set_tests_properties(mpi_tests_np${n} PROPERTIES TIMEOUT 300 ENVIRONMENT "OMPI_MCA_rmaps_base_oversubscribe=1")
endforeach()
foreach(mode ranks killed interrupted)
  add_test(NAME mpi_cli_${mode} COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_graphs.sh $<TARGET_FILE:plasmaflow>
           $<TARGET_FILE:plasmaflow_mpi_tests> ${mode})
  set_tests_properties(mpi_cli_${mode} PROPERTIES TIMEOUT 600 RUN_SERIAL TRUE)
endforeach()
