# The sensor-board component (pamctl::board): the wire protocol on the PC side (framing, checks
# and typed frames; the bytes are framed by include/pamctl/board/wire.h, which the firmware
# shares, docs/board-protocol.md) and BoardPlant, a Plant on the board's serial port. Builds on
# the core only.
pamctl_add_library(pamctl_board board SOURCES
  ${CMAKE_CURRENT_SOURCE_DIR}/protocol.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/board_plant.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/rig_recording.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/calibration.cpp
)
target_link_libraries(pamctl_board PUBLIC pamctl_core PRIVATE nlohmann_json::nlohmann_json)
pamctl_install_headers(pamctl_board DIRECTORY board)
