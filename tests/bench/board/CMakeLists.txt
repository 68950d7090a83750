# Benchmarks of the sensor-board link (bench preset only; run on demand, never in CI):
# docs/board-protocol.md, "Measured".
#   bench_frames  -- corrupted frames fed to the decoders: how many are acted on (must be 0)
#   bench_bridge  -- sensor -> command latency through the serial bridge (the firmware in
#                    simavr behind a pty) vs the same loop on the simulator driver, same run;
#                    --over-dds: the same over `pamctl node rig` + `pamctl node control`
find_package(PkgConfig QUIET)
if(PkgConfig_FOUND)
  pkg_check_modules(SIMAVR_BENCH QUIET IMPORTED_TARGET simavr)
endif()
if(TARGET pamctl_firmware AND SIMAVR_BENCH_FOUND)
  add_executable(bench_bridge bench_bridge.cpp over_dds.cpp
                              ${PROJECT_SOURCE_DIR}/tests/board/board_sim.cpp)
  target_include_directories(bench_bridge PRIVATE ${PROJECT_SOURCE_DIR}/tests/board
                                                  ${PROJECT_SOURCE_DIR}/tests/transport)
  target_link_libraries(bench_bridge PRIVATE pamctl_board pamctl_sim pamctl_loop
                                             pamctl_estimators pamctl_controllers
                                             PkgConfig::SIMAVR_BENCH Threads::Threads)
  target_compile_definitions(bench_bridge PRIVATE PAMCTL_FIRMWARE_ELF="${PAMCTL_FIRMWARE_ELF}"
                                                 PAMCTL_TOOL_PATH="$<TARGET_FILE:pamctl_tool>")
  pamctl_configure_target(bench_bridge)
  # --over-dds runs `pamctl node rig|control`
  add_dependencies(bench_bridge pamctl_firmware pamctl_tool)
else()
  message(STATUS "pamctl: bench_bridge skipped (needs the firmware built and simavr)")
endif()
# The corruption sweep: the decoder and the C99 build of wire.h (the firmware's check).
enable_language(C)
add_library(bench_wire_c STATIC ${PROJECT_SOURCE_DIR}/tests/board/wire_c.c)
target_include_directories(bench_wire_c PRIVATE ${PROJECT_SOURCE_DIR}/include)
set_target_properties(bench_wire_c PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON
                                              C_EXTENSIONS OFF)
target_compile_options(bench_wire_c PRIVATE -Wall -Wextra -Wpedantic -Werror)
add_executable(bench_frames bench_frames.cpp ${PROJECT_SOURCE_DIR}/tests/board/frame_corruption.cpp)
target_include_directories(bench_frames PRIVATE ${PROJECT_SOURCE_DIR}/tests/board)
target_link_libraries(bench_frames PRIVATE pamctl_board bench_wire_c)
pamctl_configure_target(bench_frames)
