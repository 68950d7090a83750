# The sensor-board wire protocol: framing, checks and the decoder's counters against hand-made
# and corrupted frames; wire.h also built as C99, as the firmware builds it.
enable_language(C)
add_library(pamctl_wire_c STATIC wire_c.c)
target_include_directories(pamctl_wire_c PRIVATE ${PROJECT_SOURCE_DIR}/include)
set_target_properties(pamctl_wire_c PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON
                                               C_EXTENSIONS OFF)
target_compile_options(pamctl_wire_c PRIVATE -Wall -Wextra -Wpedantic -Werror)
pamctl_add_test(test_board_protocol SOURCES test_protocol.cpp LIBS pamctl_core pamctl_wire_c)
