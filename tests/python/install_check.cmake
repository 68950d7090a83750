# Installs the build tree into PREFIX, then imports the installed pamctl package from a folder
# outside the build tree with only the install location on PYTHONPATH: the extension must find
# pamctl's shared libraries through its install RPATH and the pure-Python modules must be there.
file(REMOVE_RECURSE ${PREFIX})
execute_process(COMMAND ${CMAKE_COMMAND} --install ${PAMCTL_BINARY_DIR} --prefix ${PREFIX}
                RESULT_VARIABLE rc OUTPUT_QUIET)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "cmake --install failed (${rc})")
endif()
set(code "import os, pamctl, pamctl.plot, pamctl.report
assert os.path.realpath(pamctl.__file__).startswith(os.path.realpath('${PREFIX}')), pamctl.__file__
d = pamctl.Dataset({'time_s': [0.0, 0.1], 'pressure_kpa': [1.0, 2.0], 'fiber': [1.0, 1.0]})
assert len(d) == 2
print('installed pamctl OK:', pamctl.__file__)")
execute_process(COMMAND ${CMAKE_COMMAND} -E env PYTHONPATH=${PREFIX}/${PY_DIR} PYTHONDONTWRITEBYTECODE=1
                        ${PYTHON} -c "${code}"
                WORKING_DIRECTORY ${PREFIX} RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "the installed pamctl package does not import (${rc})")
endif()
