# The reference firmware of the sensor board (ATmega328P, docs/board-protocol.md), built with
# Debian's gcc-avr and avr-libc into pamctl_board.elf (what the tests run under simavr) and
# pamctl_board.hex (what a user flashes); pamctl_board_wire1.elf: the same source speaking
# wire protocol version 1 (-DPAMCTL_BOARD_WIRE_VERSION=1, the old board), for the tests that
# check the PC still drives it; and pamctl_board_laser.elf (-DPAMCTL_BOARD_CHANNELS=4: the
# laser on ADC3 as a fourth channel, for the tests that need the true length over the line).
# Skipped, with a message, without the toolchain.
find_program(PAMCTL_AVR_GCC avr-gcc)
find_program(PAMCTL_AVR_OBJCOPY avr-objcopy)
if(NOT PAMCTL_AVR_GCC OR NOT PAMCTL_AVR_OBJCOPY)
  message(STATUS "pamctl: board firmware skipped (no avr-gcc / avr-objcopy; Debian: gcc-avr "
                 "avr-libc)")
  return()
endif()
set(_fw_src ${CMAKE_CURRENT_SOURCE_DIR}/pamctl_board.c)

# pamctl_board_firmware(TARGET ELF [defines...]): one build of the firmware source.
function(pamctl_board_firmware target elf)
  add_custom_command(
    OUTPUT ${elf}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${PROJECT_BINARY_DIR}/firmware
    COMMAND ${PAMCTL_AVR_GCC} -mmcu=atmega328p -DF_CPU=16000000UL ${ARGN} -Os -std=c99 -Wall
            -Wextra -Wpedantic -Werror -I${PROJECT_SOURCE_DIR}/include ${_fw_src} -o ${elf}
    DEPENDS ${_fw_src} ${PROJECT_SOURCE_DIR}/include/pamctl/board/wire.h
    COMMENT "Building the board firmware ${target} (avr-gcc, ATmega328P)"
    VERBATIM)
  add_custom_target(${target} ALL DEPENDS ${elf})
endfunction()

set(_fw_elf ${PROJECT_BINARY_DIR}/firmware/pamctl_board.elf)
set(_fw_hex ${PROJECT_BINARY_DIR}/firmware/pamctl_board.hex)
pamctl_board_firmware(pamctl_firmware_elf ${_fw_elf})
add_custom_command(
  OUTPUT ${_fw_hex}
  COMMAND ${PAMCTL_AVR_OBJCOPY} -O ihex -R .eeprom ${_fw_elf} ${_fw_hex}
  DEPENDS ${_fw_elf} pamctl_firmware_elf
  VERBATIM)
add_custom_target(pamctl_firmware ALL DEPENDS ${_fw_elf} ${_fw_hex})
set(PAMCTL_FIRMWARE_ELF ${_fw_elf} CACHE INTERNAL "the board firmware's ELF")

set(_fw_wire1_elf ${PROJECT_BINARY_DIR}/firmware/pamctl_board_wire1.elf)
pamctl_board_firmware(pamctl_firmware_wire1 ${_fw_wire1_elf} -DPAMCTL_BOARD_WIRE_VERSION=1)
set(PAMCTL_FIRMWARE_WIRE1_ELF ${_fw_wire1_elf} CACHE INTERNAL
    "the board firmware's ELF speaking wire protocol version 1")

set(_fw_laser_elf ${PROJECT_BINARY_DIR}/firmware/pamctl_board_laser.elf)
pamctl_board_firmware(pamctl_firmware_laser ${_fw_laser_elf} -DPAMCTL_BOARD_CHANNELS=4)
set(PAMCTL_FIRMWARE_LASER_ELF ${_fw_laser_elf} CACHE INTERNAL
    "the board firmware's ELF with the laser channel (4 channels)")
