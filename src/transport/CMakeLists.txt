# The transport component.
#  - pamctl_transport (pamctl::transport): the Transport / Publisher / Subscription interfaces,
#    the in-process transport, topic naming and the rig and control nodes. No Fast DDS.
#  - pamctl_transport_fastdds (pamctl::transport_fastdds): the Fast DDS implementation, built
#    per PAMCTL_WITH_FASTDDS (AUTO: when found; ON: required; OFF: skipped). Fast DDS stays
#    PRIVATE: no public header includes it.
pamctl_add_library(pamctl_transport transport SOURCES
  ${CMAKE_CURRENT_SOURCE_DIR}/transport.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/in_process.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/nodes.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/remote_plant.cpp)
target_link_libraries(pamctl_transport PUBLIC pamctl_core pamctl_estimators pamctl_controllers
                                       PRIVATE Threads::Threads)
# include/pamctl/transport/, and transport.hpp's old path (before 0.2), which forwards to it.
pamctl_install_headers(pamctl_transport DIRECTORY transport FILES transport.hpp)

# The wire contract, installed for other DDS programs (fastddsgen, ROS 2 users).
set(PAMCTL_MSGS_IDL ${CMAKE_CURRENT_SOURCE_DIR}/idl/pamctl_msgs.idl CACHE INTERNAL "")
install(FILES ${PAMCTL_MSGS_IDL} DESTINATION ${CMAKE_INSTALL_DATADIR}/pamctl/idl)

# Fast DDS detection. 2.x ships the CMake package `fastrtps`, 3.x renamed it `fastdds`; both are
# tried so that a port to 3.x only touches fastdds_transport.cpp.
set(PAMCTL_HAVE_FASTDDS OFF CACHE INTERNAL "")
if(PAMCTL_WITH_FASTDDS STREQUAL "OFF")
  message(STATUS "pamctl: Fast DDS transport disabled (PAMCTL_WITH_FASTDDS=OFF)")
else()
  if(NOT PAMCTL_WITH_FASTDDS MATCHES "^(AUTO|ON)$")
    message(FATAL_ERROR "PAMCTL_WITH_FASTDDS must be AUTO, ON or OFF, not '${PAMCTL_WITH_FASTDDS}'")
  endif()
  find_package(fastcdr QUIET)
  find_package(fastrtps 2 QUIET)
  set(_pamctl_dds_target "")
  if(fastrtps_FOUND AND TARGET fastrtps)
    set(_pamctl_dds_target fastrtps)
    set(_pamctl_dds_version ${fastrtps_VERSION})
  else()
    find_package(fastdds 3 QUIET)
    if(fastdds_FOUND AND TARGET fastdds)
      set(_pamctl_dds_target fastdds)
      set(_pamctl_dds_version ${fastdds_VERSION})
    endif()
  endif()
  if(_pamctl_dds_target AND TARGET fastcdr)
    message(STATUS "pamctl: Fast DDS transport enabled (${_pamctl_dds_target} ${_pamctl_dds_version})")
    set(PAMCTL_HAVE_FASTDDS ON CACHE INTERNAL "")
  elseif(PAMCTL_WITH_FASTDDS STREQUAL "ON")
    message(FATAL_ERROR
      "PAMCTL_WITH_FASTDDS=ON but Fast DDS was not found: neither the CMake package 'fastrtps' "
      "(Fast DDS 2.x) nor 'fastdds' (3.x) together with 'fastcdr'. Install them (Debian: "
      "libfastrtps-dev libfastcdr-dev), point CMAKE_PREFIX_PATH at them, or configure with "
      "-DPAMCTL_WITH_FASTDDS=OFF.")
  else()
    message(STATUS "pamctl: Fast DDS not found, the DDS transport is not built "
                   "(PAMCTL_WITH_FASTDDS=AUTO)")
  endif()
endif()

if(PAMCTL_HAVE_FASTDDS)
  pamctl_add_library(pamctl_transport_fastdds transport_fastdds SOURCES
    ${CMAKE_CURRENT_SOURCE_DIR}/fastdds_transport.cpp
    ${CMAKE_CURRENT_SOURCE_DIR}/fastdds_types.cpp)
  target_link_libraries(pamctl_transport_fastdds PUBLIC pamctl_transport
                                                 PRIVATE ${_pamctl_dds_target} fastcdr)
  if(_pamctl_dds_target STREQUAL "fastdds")
    target_compile_definitions(pamctl_transport_fastdds PRIVATE PAMCTL_FASTDDS_3=1)
  endif()
endif()
