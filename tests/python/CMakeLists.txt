# The Python tests: one ctest entry per tests/python/test_*.py, run by pytest with the
# interpreter the bindings were built for and the build-tree package on PYTHONPATH.
if(NOT TARGET pamctl_python)
  message(STATUS "pamctl: Python tests skipped (bindings not built)")
  return()
endif()
execute_process(COMMAND ${Python3_EXECUTABLE} -c "import pytest, numpy"
                RESULT_VARIABLE _pytest_rc OUTPUT_QUIET ERROR_QUIET)
if(NOT _pytest_rc EQUAL 0)
  message(STATUS "pamctl: Python tests skipped (${Python3_EXECUTABLE} lacks pytest or numpy; "
                 "Debian: python3-pytest python3-numpy)")
  return()
endif()

file(GLOB _py_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.py)
foreach(t ${_py_tests})
  get_filename_component(_stem ${t} NAME_WE)
  add_test(NAME python_${_stem}
           COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${t}
           WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(python_${_stem} PROPERTIES
    # pytest exits 5 when every test of a file was deselected: report "skipped", not "failed".
    SKIP_RETURN_CODE 5
    TIMEOUT 300
    ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/bindings/python;MPLBACKEND=Agg;PYTHONDONTWRITEBYTECODE=1;PAMCTL_TOOL=$<TARGET_FILE:pamctl_tool>;PAMCTL_TEST_DATA_DIR=${PROJECT_SOURCE_DIR}/tests/data")
endforeach()

# The installed package imports from outside the build tree.
add_test(NAME python_install
  COMMAND ${CMAKE_COMMAND} -DPAMCTL_BINARY_DIR=${PROJECT_BINARY_DIR}
    -DPREFIX=${CMAKE_CURRENT_BINARY_DIR}/install-prefix -DPY_DIR=${PAMCTL_PYTHON_INSTALL_DIR}
    -DPYTHON=${Python3_EXECUTABLE} -P ${CMAKE_CURRENT_SOURCE_DIR}/install_check.cmake)
set_tests_properties(python_install PROPERTIES TIMEOUT 300)
