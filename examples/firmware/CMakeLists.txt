# The reference firmware of the sensor board (ATmega328P, docs/board-protocol.md), built with
# Debian's gcc-avr and avr-libc into pamctl_board.elf (what the tests run under simavr) and
# pamctl_board.hex (what a user flashes). Skipped, with a message, without the toolchain.
find_program(PAMCTL_AVR_GCC avr-gcc)
find_program(PAMCTL_AVR_OBJCOPY avr-objcopy)
if(NOT PAMCTL_AVR_GCC OR NOT PAMCTL_AVR_OBJCOPY)
  message(STATUS "pamctl: board firmware skipped (no avr-gcc / avr-objcopy; Debian: gcc-avr "
                 "avr-libc)")
  return()
endif()
set(_fw_src ${CMAKE_CURRENT_SOURCE_DIR}/pamctl_board.c)
set(_fw_elf ${PROJECT_BINARY_DIR}/firmware/pamctl_board.elf)
set(_fw_hex ${PROJECT_BINARY_DIR}/firmware/pamctl_board.hex)
add_custom_command(
  OUTPUT ${_fw_elf} ${_fw_hex}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${PROJECT_BINARY_DIR}/firmware
  COMMAND ${PAMCTL_AVR_GCC} -mmcu=atmega328p -DF_CPU=16000000UL -Os -std=c99 -Wall -Wextra
          -Wpedantic -Werror -I${PROJECT_SOURCE_DIR}/include ${_fw_src} -o ${_fw_elf}
  COMMAND ${PAMCTL_AVR_OBJCOPY} -O ihex -R .eeprom ${_fw_elf} ${_fw_hex}
  DEPENDS ${_fw_src} ${PROJECT_SOURCE_DIR}/include/pamctl/board/wire.h
  COMMENT "Building the board firmware (avr-gcc, ATmega328P)"
  VERBATIM)
add_custom_target(pamctl_firmware ALL DEPENDS ${_fw_elf} ${_fw_hex})
set(PAMCTL_FIRMWARE_ELF ${_fw_elf} CACHE INTERNAL "the board firmware's ELF")
