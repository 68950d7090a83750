pamctl_add_test(test_core SOURCES test_dataset.cpp test_names.cpp test_rig_log.cpp test_provenance.cpp
                test_command_timing.cpp
                LIBS pamctl_core)
# The rig-log tests read the example in docs/rig-log.md, so the documented example stays valid.
target_compile_definitions(test_core PRIVATE PAMCTL_DOCS_DIR="${PROJECT_SOURCE_DIR}/docs")

# What the `pamctl` tool shows for output errors (exit code 2, one line, nothing lost).
pamctl_add_test(test_core_tool SOURCES test_tool_errors.cpp)
add_dependencies(test_core_tool pamctl_tool)

# Stop signals during an atomic write (forks writers and signals them).
pamctl_add_test(test_write_signals SOURCES test_write_signals.cpp LIBS pamctl_core)

# The settings structs' field lists against their validate() (include/pamctl/fields.hpp). The
# structs live in the components above core, so this test links them.
pamctl_add_test(test_fields SOURCES test_fields.cpp
                LIBS pamctl_controllers pamctl_estimators pamctl_transport pamctl_sim pamctl_board)

# The one writer and reader of a field list's JSON keys (src/core/internal/pamctl/json_fields.hpp).
pamctl_add_test(test_json_fields SOURCES test_json_fields.cpp LIBS pamctl_internal)
