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

# Each component installs its own public headers, once, and together they install all of them:
# the installed include/pamctl/ is the union of the source trees' include/pamctl/, and no file
# is in the install manifest twice (two components claiming one header).
set(source_headers "")
foreach(root include estimators/include controllers/include)
  file(GLOB_RECURSE hs RELATIVE ${PAMCTL_SOURCE_DIR}/${root} ${PAMCTL_SOURCE_DIR}/${root}/pamctl/*)
  list(APPEND source_headers ${hs})
endforeach()
file(GLOB_RECURSE installed_headers RELATIVE ${PREFIX}/include ${PREFIX}/include/pamctl/*)
list(SORT source_headers)
list(SORT installed_headers)
if(NOT source_headers STREQUAL installed_headers)
  set(missing ${source_headers})
  list(REMOVE_ITEM missing ${installed_headers})
  set(extra ${installed_headers})
  list(REMOVE_ITEM extra ${source_headers})
  message(FATAL_ERROR "installed headers differ from the source trees: not installed: "
                      "[${missing}]; installed but not in a source tree: [${extra}]")
endif()
file(STRINGS ${PAMCTL_BINARY_DIR}/install_manifest.txt manifest)
set(unique ${manifest})
list(REMOVE_DUPLICATES unique)
list(LENGTH manifest n_all)
list(LENGTH unique n_unique)
if(NOT n_all EQUAL n_unique)
  message(FATAL_ERROR "a file is installed twice (two components own it): see "
                      "${PAMCTL_BINARY_DIR}/install_manifest.txt")
endif()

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
