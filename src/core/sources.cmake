# Core sources (data types, rig-log I/O). Included by src/CMakeLists.txt.
list(APPEND PAMCTL_CORE_SOURCES
  ${CMAKE_CURRENT_LIST_DIR}/error.cpp
  ${CMAKE_CURRENT_LIST_DIR}/names.cpp
  ${CMAKE_CURRENT_LIST_DIR}/dataset.cpp
  ${CMAKE_CURRENT_LIST_DIR}/plant.cpp
  ${CMAKE_CURRENT_LIST_DIR}/provenance.cpp
  ${CMAKE_CURRENT_LIST_DIR}/rig_log.cpp
  ${CMAKE_CURRENT_LIST_DIR}/file_io.cpp
)
