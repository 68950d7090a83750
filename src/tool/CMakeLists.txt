# The pamctl tool. Each subcommand is one cmd_<name>.cpp that registers itself, so the list is
# collected here rather than written out (adding a command touches no other file).
find_package(CLI11 REQUIRED)
file(GLOB PAMCTL_TOOL_COMMANDS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cmd_*.cpp)
add_executable(pamctl_tool main.cpp invocation.cpp input_checks.cpp node_options.cpp node_inspect.cpp
                           track_joint.cpp
                           ${PAMCTL_TOOL_COMMANDS})
set_target_properties(pamctl_tool PROPERTIES OUTPUT_NAME pamctl
                                             RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
target_compile_definitions(pamctl_tool PRIVATE PAMCTL_VERSION="${PROJECT_VERSION}")
target_link_libraries(pamctl_tool PRIVATE pamctl_core pamctl_sim pamctl_board pamctl_estimators
                                          pamctl_controllers pamctl_loop pamctl_transport CLI11::CLI11
                                          nlohmann_json::nlohmann_json Threads::Threads)
if(TARGET pamctl_transport_fastdds)
  target_link_libraries(pamctl_tool PRIVATE pamctl_transport_fastdds)
  target_compile_definitions(pamctl_tool PRIVATE PAMCTL_HAVE_FASTDDS=1)
endif()
pamctl_configure_target(pamctl_tool)
install(TARGETS pamctl_tool RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
