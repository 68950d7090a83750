# The sensor-board wire protocol: framing, checks and the decoder's counters against hand-made
# and corrupted frames; wire.h also built as C99, as the firmware builds it.
enable_language(C)
add_library(pamctl_wire_c STATIC wire_c.c)
target_include_directories(pamctl_wire_c PRIVATE ${PROJECT_SOURCE_DIR}/include)
set_target_properties(pamctl_wire_c PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON
                                               C_EXTENSIONS OFF)
target_compile_options(pamctl_wire_c PRIVATE -Wall -Wextra -Wpedantic -Werror)
pamctl_add_test(test_board_protocol SOURCES test_protocol.cpp frame_corruption.cpp
                LIBS pamctl_board pamctl_wire_c)

# The firmware (examples/firmware) in the AVR simulator: needs the firmware built (gcc-avr)
# and simavr (Debian: simavr libsimavr-dev libelf-dev).
find_package(PkgConfig QUIET)
if(PkgConfig_FOUND)
  pkg_check_modules(SIMAVR QUIET IMPORTED_TARGET simavr)
endif()
if(NOT TARGET pamctl_firmware)
  message(STATUS "pamctl: firmware-in-simavr tests skipped (the firmware is not built)")
elseif(NOT SIMAVR_FOUND)
  message(STATUS "pamctl: firmware-in-simavr tests skipped (no simavr; Debian: simavr "
                 "libsimavr-dev libelf-dev)")
else()
  pamctl_add_test(test_firmware_sim SOURCES test_firmware_sim.cpp board_sim.cpp
                  LIBS pamctl_board pamctl_sim PkgConfig::SIMAVR)
  add_dependencies(test_firmware_sim pamctl_firmware)
  target_compile_definitions(test_firmware_sim PRIVATE
    PAMCTL_FIRMWARE_ELF="${PAMCTL_FIRMWARE_ELF}")
  # The PC side (BoardPlant) on a pty, the firmware behind it in real time.
  pamctl_add_test(test_serial_bridge SOURCES test_serial_bridge.cpp board_sim.cpp
                  LIBS pamctl_board pamctl_sim PkgConfig::SIMAVR)
  add_dependencies(test_serial_bridge pamctl_firmware pamctl_firmware_wire1)
  target_compile_definitions(test_serial_bridge PRIVATE
    PAMCTL_FIRMWARE_ELF="${PAMCTL_FIRMWARE_ELF}"
    PAMCTL_FIRMWARE_WIRE1_ELF="${PAMCTL_FIRMWARE_WIRE1_ELF}")
  # Hardware faults: silence, a vanished device, a CRC storm, a reset; and the rig node's state.
  pamctl_add_test(test_board_faults SOURCES test_board_faults.cpp board_sim.cpp
                  LIBS pamctl_transport pamctl_board pamctl_sim PkgConfig::SIMAVR)
  add_dependencies(test_board_faults pamctl_firmware)
  target_compile_definitions(test_board_faults PRIVATE
    PAMCTL_FIRMWARE_ELF="${PAMCTL_FIRMWARE_ELF}")
  # Calibration end to end: `pamctl rig record` on the firmware, `pamctl rig calibrate` on it.
  pamctl_add_test(test_rig_record SOURCES test_rig_record.cpp board_sim.cpp
                  LIBS pamctl_board pamctl_sim PkgConfig::SIMAVR)
  add_dependencies(test_rig_record pamctl_firmware pamctl_tool)
  target_compile_definitions(test_rig_record PRIVATE
    PAMCTL_FIRMWARE_ELF="${PAMCTL_FIRMWARE_ELF}")
  # The whole chain as processes: control node, DDS, rig node on the serial line, firmware.
  if(TARGET pamctl_transport_fastdds)
    pamctl_add_test(test_serial_node SOURCES test_serial_node.cpp board_sim.cpp
                    LIBS pamctl_board pamctl_sim PkgConfig::SIMAVR)
    add_dependencies(test_serial_node pamctl_firmware pamctl_tool)
    target_compile_definitions(test_serial_node PRIVATE
      PAMCTL_FIRMWARE_ELF="${PAMCTL_FIRMWARE_ELF}")
    # Issue 19's last figure: `pamctl track` over that chain (the laser firmware, the true
    # length on the line) against `pamctl track` on the simulator, PID and MPC.
    pamctl_add_test(test_track_serial SOURCES test_track_serial.cpp board_sim.cpp
                    LIBS pamctl_board pamctl_sim nlohmann_json::nlohmann_json PkgConfig::SIMAVR)
    add_dependencies(test_track_serial pamctl_firmware_laser pamctl_tool)
    target_compile_definitions(test_track_serial PRIVATE
      PAMCTL_FIRMWARE_LASER_ELF="${PAMCTL_FIRMWARE_LASER_ELF}")
  endif()
endif()
