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
  # 16 muscles on one domain as 8 processes (issue 21): no cross-talk, no lost sample.
  pamctl_add_test(test_many_muscles SOURCES test_many_muscles.cpp LIBS pamctl_core)
  add_dependencies(test_many_muscles pamctl_tool)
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
                  LIBS pamctl_loop pamctl_controllers pamctl_estimators pamctl_sim
                       nlohmann_json::nlohmann_json)
  add_dependencies(test_tracking_fastdds pamctl_tool)
endif()

# Sensor faults at the control node and its log (issue 7).
pamctl_add_test(test_node_faults SOURCES test_node_faults.cpp LIBS pamctl_transport pamctl_core)

# Interoperability with another DDS implementation: a C program on Eclipse Cyclone DDS whose
# types idlc generates from the installed IDL (and from the same file rewritten to the ROS 2
# type names, ros2_idl.cmake), no pamctl code. Built when Cyclone DDS is found (Debian:
# cyclonedds-dev cyclonedds-tools, which scripts/install-deps.sh installs, so CI runs it).
find_package(CycloneDDS QUIET)
if(TARGET pamctl_transport_fastdds AND TARGET CycloneDDS::ddsc AND COMMAND idlc_generate)
  enable_language(C)
  set(_ros2_idl ${CMAKE_CURRENT_BINARY_DIR}/pamctl_msgs_dds_.idl)
  add_custom_command(OUTPUT ${_ros2_idl}
    COMMAND ${CMAKE_COMMAND} -DIN=${PAMCTL_MSGS_IDL} -DOUT=${_ros2_idl}
            -P ${CMAKE_CURRENT_SOURCE_DIR}/ros2_idl.cmake
    DEPENDS ${PAMCTL_MSGS_IDL} ${CMAKE_CURRENT_SOURCE_DIR}/ros2_idl.cmake
    COMMENT "pamctl_msgs.idl with ROS 2 type names (Cyclone interoperability test)")
  # final: XCDR1 with no headers, the layout of pamctl's own type support (and idlc's default).
  idlc_generate(TARGET pamctl_msgs_cyclone FILES ${PAMCTL_MSGS_IDL} DEFAULT_EXTENSIBILITY final)
  idlc_generate(TARGET pamctl_msgs_cyclone_ros2 FILES ${_ros2_idl} DEFAULT_EXTENSIBILITY final)
  foreach(_naming native ros2)
    set(_peer cyclone_peer_${_naming})
    add_executable(${_peer} cyclone_peer.c)
    if(_naming STREQUAL "ros2")
      target_link_libraries(${_peer} PRIVATE pamctl_msgs_cyclone_ros2 CycloneDDS::ddsc m)
      target_compile_definitions(${_peer} PRIVATE PAMCTL_PEER_ROS2)
    else()
      target_link_libraries(${_peer} PRIVATE pamctl_msgs_cyclone CycloneDDS::ddsc m)
    endif()
    set_target_properties(${_peer} PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON
                                              C_EXTENSIONS OFF)
    pamctl_configure_target(${_peer})
  endforeach()

  pamctl_add_test(test_cyclone_interop SOURCES test_cyclone_interop.cpp
                  LIBS pamctl_transport_fastdds)
  target_compile_definitions(test_cyclone_interop PRIVATE
    PAMCTL_CYCLONE_PEER_NATIVE="$<TARGET_FILE:cyclone_peer_native>"
    PAMCTL_CYCLONE_PEER_ROS2="$<TARGET_FILE:cyclone_peer_ros2>")
  add_dependencies(test_cyclone_interop cyclone_peer_native cyclone_peer_ros2 pamctl_tool)
else()
  message(STATUS "pamctl: Cyclone DDS interoperability test skipped (needs the Fast DDS "
                 "transport and Cyclone DDS: cyclonedds-dev cyclonedds-tools)")
endif()

# One control step: ClosedLoop and the control node give the same log for the same seed.
pamctl_add_test(test_node_matches_loop SOURCES test_node_matches_loop.cpp
                LIBS pamctl_transport pamctl_sim)
