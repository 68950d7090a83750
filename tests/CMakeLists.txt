find_package(GTest REQUIRED)
include(GoogleTest)

# pamctl_add_test(<name> SOURCES ... [LIBS ...]): one GoogleTest executable, its tests
# registered with ctest. Tests find their data through PAMCTL_TEST_DATA_DIR.
function(pamctl_add_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main Threads::Threads)
  target_compile_definitions(${name} PRIVATE
    PAMCTL_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/data"
    PAMCTL_TOOL_PATH="$<TARGET_FILE:pamctl_tool>")
  pamctl_configure_target(${name})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endfunction()

foreach(dir core sim board nn estimators controllers transport examples python docs tool fuzz)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()

# The install/consumer test: install pamctl into a scratch prefix, then configure, build and
# run tests/consumer against it with find_package(pamctl).
set(_prefix ${CMAKE_CURRENT_BINARY_DIR}/consumer-prefix)
add_test(NAME install_consumer
  COMMAND ${CMAKE_COMMAND}
    -DPAMCTL_BINARY_DIR=${PROJECT_BINARY_DIR}
    -DPAMCTL_SOURCE_DIR=${PROJECT_SOURCE_DIR}
    -DPREFIX=${_prefix}
    -DCONSUMER_SOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/consumer
    -DCONSUMER_BINARY_DIR=${CMAKE_CURRENT_BINARY_DIR}/consumer-build
    -DREADME=${PROJECT_SOURCE_DIR}/README.md
    "-DSANITIZE=${PAMCTL_SANITIZE}"
    -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run_consumer_test.cmake)
set_tests_properties(install_consumer PROPERTIES TIMEOUT 900 RUN_SERIAL TRUE)
