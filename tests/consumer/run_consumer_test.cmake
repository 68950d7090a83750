# Installs the build tree into PREFIX, then builds and runs the consumer project against it.
# The consumer also compiles the C++ usage example quoted in the README, so that example can
# never drift from the real API.
function(run)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc WORKING_DIRECTORY ${CONSUMER_BINARY_DIR})
  if(NOT rc EQUAL 0)
    string(REPLACE ";" " " cmd "${ARGN}")
    message(FATAL_ERROR "failed (${rc}): ${cmd}")
  endif()
endfunction()

file(REMOVE_RECURSE ${PREFIX} ${CONSUMER_BINARY_DIR})
file(MAKE_DIRECTORY ${CONSUMER_BINARY_DIR})
run(${CMAKE_COMMAND} --install ${PAMCTL_BINARY_DIR} --prefix ${PREFIX})

# Extract the first ```cpp block of the README into the consumer's build folder.
file(READ ${README} readme)
string(FIND "${readme}" "```cpp\n" start)
if(start EQUAL -1)
  message(FATAL_ERROR "README.md has no ```cpp usage example")
endif()
math(EXPR start "${start} + 7")
string(SUBSTRING "${readme}" ${start} -1 rest)
string(FIND "${rest}" "```" stop)
string(SUBSTRING "${rest}" 0 ${stop} example)
file(WRITE ${CONSUMER_BINARY_DIR}/readme_example.cpp "${example}")

# A sanitized pamctl needs a sanitized consumer (the runtime must come first).
set(flags "")
if(SANITIZE)
  set(flags "-fsanitize=${SANITIZE}")
endif()
run(${CMAKE_COMMAND} -S ${CONSUMER_SOURCE_DIR} -B ${CONSUMER_BINARY_DIR}
    -DCMAKE_PREFIX_PATH=${PREFIX} "-DCMAKE_CXX_FLAGS=${flags}" "-DCMAKE_EXE_LINKER_FLAGS=${flags}" -DREADME_EXAMPLE=${CONSUMER_BINARY_DIR}/readme_example.cpp)
run(${CMAKE_COMMAND} --build ${CONSUMER_BINARY_DIR} -j 2)
run(${CONSUMER_BINARY_DIR}/consumer)
run(${CONSUMER_BINARY_DIR}/readme_example)
