# Benchmarks of the sensor-board link (bench preset only; run on demand, never in CI):
# docs/board-protocol.md, "Measured".
#   bench_frames  -- corrupted frames fed to the decoders: how many are acted on (must be 0)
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
