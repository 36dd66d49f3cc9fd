# The Python module `plasmaflow` (pybind11): python/plasmaflow/__init__.py over the compiled
# _plasmaflow. From the build tree: PYTHONPATH=build/python; installed: cmake --install puts both
# under PLASMAFLOW_PYTHON_INSTALL_DIR (default: the interpreter's site-packages under the prefix).
#
# Debian's numpy, pytest and pybind11 belong to /usr/bin/python3; an interpreter found first on
# PATH (pyenv, conda) would build a module those packages cannot load, so /usr/bin/python3 is the
# default when it exists (-DPython_EXECUTABLE=... chooses another).
if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python_EXECUTABLE /usr/bin/python3)
endif()
find_package(Python 3.9 COMPONENTS Interpreter Development.Module)
set(PYBIND11_FINDPYTHON ON)
find_package(pybind11 2.6 CONFIG QUIET)
if(NOT Python_FOUND OR NOT pybind11_FOUND)
  message(STATUS "plasmaflow: Python module not built (needs python3-dev and pybind11-dev)")
  return()
endif()

# NO_EXTRAS: no LTO (linking the whole engine with LTO on 2 cores takes minutes, for nothing the
# kernels need: they are in the static libraries, compiled without it).
pybind11_add_module(_plasmaflow NO_EXTRAS module.cpp convert.cpp graph_binding.cpp)
target_link_libraries(_plasmaflow PRIVATE plasmaflow_nodes plasmaflow_core nlohmann_json::nlohmann_json plasmaflow_warnings)
set(package_dir ${CMAKE_CURRENT_BINARY_DIR}/plasmaflow)
set_target_properties(_plasmaflow PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${package_dir})
# The pure-Python part, copied next to the compiled module so the build tree is importable.
add_custom_command(TARGET _plasmaflow POST_BUILD
  COMMAND ${CMAKE_COMMAND} -E copy_if_different ${CMAKE_CURRENT_SOURCE_DIR}/plasmaflow/__init__.py ${package_dir}/__init__.py)

# lib/python3.X/site-packages under the prefix (the posix_prefix scheme: with --prefix ~/.local
# that is the user's site folder, found without PYTHONPATH).
execute_process(COMMAND ${Python_EXECUTABLE} -c "import sysconfig; print(sysconfig.get_path('purelib', 'posix_prefix', vars={'base': '', 'platbase': ''}).lstrip('/'))"
                OUTPUT_VARIABLE site OUTPUT_STRIP_TRAILING_WHITESPACE)
set(PLASMAFLOW_PYTHON_INSTALL_DIR ${site} CACHE PATH "Where `cmake --install` puts the Python package (relative to the prefix)")
install(TARGETS _plasmaflow LIBRARY DESTINATION ${PLASMAFLOW_PYTHON_INSTALL_DIR}/plasmaflow)
install(FILES plasmaflow/__init__.py DESTINATION ${PLASMAFLOW_PYTHON_INSTALL_DIR}/plasmaflow)

if(PLASMAFLOW_BUILD_TESTS)
  execute_process(COMMAND ${Python_EXECUTABLE} -c "import numpy, pytest" RESULT_VARIABLE no_pytest OUTPUT_QUIET ERROR_QUIET)
  if(no_pytest)
    message(STATUS "plasmaflow: Python tests not registered (needs python3-numpy and python3-pytest)")
  else()
    file(GLOB python_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tests/test_*.py)
    # The package imports from an install prefix too (nothing from the build tree on the path).
    set(prefix ${CMAKE_CURRENT_BINARY_DIR}/install-test)
    add_test(NAME python.installed_package_imports
      COMMAND sh -c "rm -rf '${prefix}' && '${CMAKE_COMMAND}' --install '${PROJECT_BINARY_DIR}' --prefix '${prefix}' >/dev/null && cd / && PYTHONPATH='${prefix}/${PLASMAFLOW_PYTHON_INSTALL_DIR}' '${Python_EXECUTABLE}' -c 'import plasmaflow as pf; assert pf.__file__.startswith(\"${prefix}\"), pf.__file__; assert len(pf.nodes()) >= 23; print(pf.__file__)'")
    foreach(t IN LISTS python_tests)
      get_filename_component(name ${t} NAME_WE)
      add_test(NAME python.${name} COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider ${t})
      set_tests_properties(python.${name} PROPERTIES TIMEOUT 600
        ENVIRONMENT "PYTHONPATH=${CMAKE_CURRENT_BINARY_DIR};PLASMAFLOW_CLI_EXE=$<TARGET_FILE:plasmaflow>;PLASMAFLOW_SOURCE_DIR=${PROJECT_SOURCE_DIR};PYTHONDONTWRITEBYTECODE=1")
    endforeach()
  endif()
endif()
