# Transport benchmarks (bench preset only; run on demand, never in CI): docs/transport.md.
#   bench_transport latency  -- sensor -> command through `pamctl node control` vs a raw Fast
#                               DDS ping-pong of the same sample, in the same run
#   bench_transport stream   -- rig + control at a rate for a duration: lost samples, missed
#                               deadlines
#   bench_transport muscles  -- 16 muscles on one domain against 1 muscle, same run:
#                               sensor -> command p99 latency and lost samples
find_program(PAMCTL_FASTDDSGEN_BENCH fastddsgen)
if(TARGET pamctl_transport_fastdds AND PAMCTL_FASTDDSGEN_BENCH)
  find_package(fastrtps 2 REQUIRED)
  find_package(fastcdr REQUIRED)
  set(_gen ${CMAKE_CURRENT_BINARY_DIR}/idl_gen)
  set(_gen_files ${_gen}/pamctl_msgs.cxx ${_gen}/pamctl_msgs.h ${_gen}/pamctl_msgsPubSubTypes.cxx
                 ${_gen}/pamctl_msgsPubSubTypes.h)
  add_custom_command(OUTPUT ${_gen_files}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${_gen}
    COMMAND ${PAMCTL_FASTDDSGEN_BENCH} -replace -d ${_gen} ${PAMCTL_MSGS_IDL}
    DEPENDS ${PAMCTL_MSGS_IDL})
  add_executable(bench_transport bench_transport.cpp ${_gen}/pamctl_msgs.cxx
                                 ${_gen}/pamctl_msgsPubSubTypes.cxx)
  target_include_directories(bench_transport PRIVATE ${_gen} ${PROJECT_SOURCE_DIR}/tests/transport)
  target_link_libraries(bench_transport PRIVATE fastrtps fastcdr Threads::Threads)
  target_compile_definitions(bench_transport PRIVATE PAMCTL_TOOL_PATH="$<TARGET_FILE:pamctl_tool>")
  add_dependencies(bench_transport pamctl_tool)
endif()
