# Transport tests. The in-process transport is tested everywhere; the Fast DDS tests run real
# participants in separate processes over 127.0.0.1 (loopback profile), each on its own domain
# id so that parallel ctest runs do not cross-talk.
pamctl_add_test(test_transport_core SOURCES test_transport_core.cpp LIBS pamctl_transport)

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
