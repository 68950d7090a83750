# Python bindings (pybind11), built against Debian's /usr/bin/python3.
#   PAMCTL_BUILD_PYTHON=AUTO  build when pybind11 and the Python 3 development files are found
#   PAMCTL_BUILD_PYTHON=ON    the same, but configure fails when either is missing
#   PAMCTL_BUILD_PYTHON=OFF   skip
# The interpreter is /usr/bin/python3 unless Python3_EXECUTABLE is given: the pyenv python3
# that may come first on PATH has neither numpy nor Debian's pybind11.
string(TOUPPER "${PAMCTL_BUILD_PYTHON}" _py_mode)
if(NOT _py_mode MATCHES "^(AUTO|ON|OFF)$")
  message(FATAL_ERROR "PAMCTL_BUILD_PYTHON='${PAMCTL_BUILD_PYTHON}': expected AUTO, ON or OFF")
endif()
if(_py_mode STREQUAL "OFF")
  return()
endif()

if(NOT Python3_EXECUTABLE)
  if(PYTHON_EXECUTABLE)
    set(Python3_EXECUTABLE ${PYTHON_EXECUTABLE})
  elseif(EXISTS /usr/bin/python3)
    set(Python3_EXECUTABLE /usr/bin/python3)
  endif()
endif()
set(Python3_EXECUTABLE ${Python3_EXECUTABLE} CACHE FILEPATH "Python interpreter of the bindings")
# pybind11's config honours PYTHON_EXECUTABLE in its legacy mode; keep both the same.
set(PYTHON_EXECUTABLE ${Python3_EXECUTABLE})

find_package(Python3 3.7 COMPONENTS Interpreter Development.Module QUIET)
if(Python3_FOUND)
  find_package(pybind11 2.6 CONFIG QUIET)
endif()

if(NOT Python3_FOUND OR NOT pybind11_FOUND)
  set(_missing "")
  if(NOT Python3_FOUND)
    list(APPEND _missing "Python 3 interpreter and development files for '${Python3_EXECUTABLE}' (Debian: python3-dev)")
  endif()
  if(NOT pybind11_FOUND)
    list(APPEND _missing "pybind11 CMake config (Debian: pybind11-dev, /usr/lib/cmake/pybind11)")
  endif()
  string(REPLACE ";" " and " _missing "${_missing}")
  if(_py_mode STREQUAL "ON")
    message(FATAL_ERROR "PAMCTL_BUILD_PYTHON=ON but ${_missing} not found")
  endif()
  message(STATUS "pamctl: Python bindings skipped (${_missing} not found)")
  return()
endif()

message(STATUS "pamctl: Python bindings for ${Python3_EXECUTABLE} (${Python3_VERSION}), "
               "pybind11 ${pybind11_VERSION}")
add_subdirectory(python)
