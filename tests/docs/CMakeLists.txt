# The documentation's examples run as written (test_docs_run.py): the C++ ones are built
# against the build tree's package, exported here as an installed one would be found.
if(NOT TARGET pamctl_python OR PAMCTL_SANITIZE)
  message(STATUS "pamctl: docs examples test skipped (needs the Python module, no sanitizer)")
  return()
endif()
execute_process(COMMAND ${Python3_EXECUTABLE} -c "import pytest, numpy, matplotlib"
                RESULT_VARIABLE _docs_py_rc OUTPUT_QUIET ERROR_QUIET)
if(NOT _docs_py_rc EQUAL 0)
  message(STATUS "pamctl: docs examples test skipped (${Python3_EXECUTABLE} lacks pytest, "
                 "numpy or matplotlib)")
  return()
endif()

# find_package(pamctl) on the build tree: the install's export set and config file, with the
# targets pointing at the build tree's libraries and headers.
set(_pkg ${CMAKE_CURRENT_BINARY_DIR}/package)
export(EXPORT pamctlTargets NAMESPACE pamctl:: FILE ${_pkg}/pamctlTargets.cmake)
include(CMakePackageConfigHelpers)
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/pamctlConfig.cmake.in
  ${_pkg}/pamctlConfig.cmake INSTALL_DESTINATION ${_pkg} INSTALL_PREFIX ${_pkg})

if(PAMCTL_HAVE_FASTDDS)
  set(_dds 1)
else()
  set(_dds 0)
endif()
add_test(NAME docs_examples_run
         COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider
                 ${CMAKE_CURRENT_SOURCE_DIR}/test_docs_run.py
         WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(docs_examples_run PROPERTIES
  TIMEOUT 900
  ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/bindings/python;MPLBACKEND=Agg;PYTHONDONTWRITEBYTECODE=1;PAMCTL_SOURCE_DIR=${PROJECT_SOURCE_DIR};PAMCTL_TOOL=$<TARGET_FILE:pamctl_tool>;PAMCTL_DOCS_PACKAGE_DIR=${_pkg};PAMCTL_CMAKE=${CMAKE_COMMAND};PAMCTL_CXX=${CMAKE_CXX_COMPILER};PAMCTL_CMAKE_GENERATOR=${CMAKE_GENERATOR};PAMCTL_HAVE_FASTDDS=${_dds}")
