# The sensor-board wire protocol (docs/board-protocol.md): framing, checks and typed frames on
# the PC side; the bytes are framed by include/pamctl/board/wire.h, which the firmware shares.
list(APPEND PAMCTL_CORE_SOURCES
  ${CMAKE_CURRENT_LIST_DIR}/protocol.cpp
  ${CMAKE_CURRENT_LIST_DIR}/board_plant.cpp
)
