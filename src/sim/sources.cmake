# Rig simulator sources. Included by src/CMakeLists.txt.
list(APPEND PAMCTL_CORE_SOURCES
  ${CMAKE_CURRENT_LIST_DIR}/simulator.cpp
  ${CMAKE_CURRENT_LIST_DIR}/protocols.cpp
)
