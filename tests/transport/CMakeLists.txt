# Transport tests. The in-process transport is tested everywhere; the Fast DDS tests run real
# participants in separate processes over 127.0.0.1 (loopback profile), each on its own domain
# id so that parallel ctest runs do not cross-talk.
pamctl_add_test(test_transport_core SOURCES test_transport_core.cpp LIBS pamctl_transport)
pamctl_add_test(test_nodes SOURCES test_nodes.cpp LIBS pamctl_transport pamctl_sim)
pamctl_add_test(test_remote_plant SOURCES test_remote_plant.cpp LIBS pamctl_transport pamctl_sim)

if(TARGET pamctl_transport_fastdds)
  add_executable(transport_peer transport_peer.cpp)
  target_link_libraries(transport_peer PRIVATE pamctl_transport_fastdds)
  pamctl_configure_target(transport_peer)

  pamctl_add_test(test_transport_fastdds SOURCES test_transport_fastdds.cpp
                  LIBS pamctl_transport_fastdds)
  target_compile_definitions(test_transport_fastdds PRIVATE
    PAMCTL_PEER_PATH="$<TARGET_FILE:transport_peer>")
  add_dependencies(test_transport_fastdds transport_peer)
endif()

if(TARGET pamctl_transport_fastdds)
  pamctl_add_test(test_nodes_fastdds SOURCES test_nodes_fastdds.cpp LIBS pamctl_transport_fastdds)
  add_dependencies(test_nodes_fastdds pamctl_tool)
  # `pamctl node list` and `pamctl node echo` against real node processes.
  pamctl_add_test(test_node_inspect SOURCES test_node_inspect.cpp LIBS nlohmann_json::nlohmann_json)
  add_dependencies(test_node_inspect pamctl_tool)
endif()

# Interoperability: a subscriber whose type support fastddsgen generates from the IDL file that
# is installed to share/pamctl/idl/ (this very file), built without any pamctl code.
find_program(PAMCTL_FASTDDSGEN fastddsgen)
if(TARGET pamctl_transport_fastdds AND PAMCTL_FASTDDSGEN)
  find_package(fastrtps 2 REQUIRED)
  find_package(fastcdr REQUIRED)
  set(_gen ${CMAKE_CURRENT_BINARY_DIR}/idl_gen)
  set(_gen_files ${_gen}/pamctl_msgs.cxx ${_gen}/pamctl_msgs.h ${_gen}/pamctl_msgsPubSubTypes.cxx
                 ${_gen}/pamctl_msgsPubSubTypes.h)
  add_custom_command(OUTPUT ${_gen_files}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${_gen}
    COMMAND ${PAMCTL_FASTDDSGEN} -replace -d ${_gen} ${PAMCTL_MSGS_IDL}
    DEPENDS ${PAMCTL_MSGS_IDL}
    COMMENT "fastddsgen pamctl_msgs.idl (interoperability test)")
  add_executable(idl_peer idl_peer.cpp ${_gen}/pamctl_msgs.cxx ${_gen}/pamctl_msgsPubSubTypes.cxx)
  target_include_directories(idl_peer PRIVATE ${_gen})
  target_link_libraries(idl_peer PRIVATE fastrtps fastcdr)

  pamctl_add_test(test_idl_interop SOURCES test_idl_interop.cpp LIBS pamctl_transport_fastdds)
  target_compile_definitions(test_idl_interop PRIVATE PAMCTL_IDL_PEER_PATH="$<TARGET_FILE:idl_peer>")
  add_dependencies(test_idl_interop idl_peer pamctl_tool)
endif()

if(TARGET pamctl_transport_fastdds)
  pamctl_add_test(test_tracking_fastdds SOURCES test_tracking_fastdds.cpp
                  LIBS pamctl_controllers pamctl_estimators pamctl_sim)
  add_dependencies(test_tracking_fastdds pamctl_tool)
endif()

# Sensor faults at the control node and its log (issue 7).
pamctl_add_test(test_node_faults SOURCES test_node_faults.cpp LIBS pamctl_transport pamctl_core)
