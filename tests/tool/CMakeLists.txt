# The `pamctl` tool as a user runs it: bad input, options and output paths (docs/errors.md).
pamctl_add_test(test_tool_bad_input SOURCES test_tool_bad_input.cpp
                LIBS pamctl_controllers pamctl_core nlohmann_json::nlohmann_json)
add_dependencies(test_tool_bad_input pamctl_tool)

# Every settings struct's validate() on out-of-range and contradictory values.
pamctl_add_test(test_options_errors SOURCES test_options_errors.cpp
                LIBS pamctl_controllers pamctl_estimators pamctl_transport pamctl_sim)

# Sensor faults and controller failures in the closed loop, with a real estimator.
pamctl_add_test(test_runtime_faults SOURCES test_runtime_faults.cpp
                LIBS pamctl_loop pamctl_controllers pamctl_estimators pamctl_sim)

# SIGINT/SIGTERM at any moment for `pamctl track` and `pamctl node` (spawns the tool).
pamctl_add_test(test_signals SOURCES test_signals.cpp LIBS pamctl_core)
add_dependencies(test_signals pamctl_tool)
if(TARGET pamctl_transport_fastdds)
  target_compile_definitions(test_signals PRIVATE PAMCTL_TEST_FASTDDS=1)
endif()

# `pamctl track` with a trained model whose sensor checks trip (range, frozen) and their options.
pamctl_add_test(test_track_checks SOURCES test_track_checks.cpp
                LIBS pamctl_estimators pamctl_sim nlohmann_json::nlohmann_json)
add_dependencies(test_track_checks pamctl_tool)

# Data safety: outputs that are inputs, special files, symlinks, hard links, `-`, missing folders
# and signals during every long command (docs/errors.md, "Data safety").
pamctl_add_test(test_data_safety SOURCES test_data_safety.cpp
                LIBS pamctl_core nlohmann_json::nlohmann_json)
add_dependencies(test_data_safety pamctl_tool)
if(TARGET pamctl_transport_fastdds)
  target_compile_definitions(test_data_safety PRIVATE PAMCTL_TEST_FASTDDS=1)
endif()

# Provenance in every output, `pamctl info`, `train --init` and the data-size / range warnings.
pamctl_add_test(test_provenance SOURCES test_provenance.cpp
                LIBS pamctl_core nlohmann_json::nlohmann_json)
add_dependencies(test_provenance pamctl_tool)
target_compile_definitions(test_provenance PRIVATE PAMCTL_VERSION="${PROJECT_VERSION}")

# Every option value checked before any work, and messages that help: names, nearest names,
# one wording for a missing file, reference range, column typos, separators (spawns the tool).
pamctl_add_test(test_input_checks SOURCES test_input_checks.cpp
                LIBS pamctl_core nlohmann_json::nlohmann_json)
add_dependencies(test_input_checks pamctl_tool)
if(TARGET pamctl_transport_fastdds)
  target_compile_definitions(test_input_checks PRIVATE PAMCTL_TEST_FASTDDS=1)
endif()

# `pamctl rig calibrate` on synthetic recordings with an exact answer: fits, refusals, --out rules.
pamctl_add_test(test_rig_calibrate SOURCES test_rig_calibrate.cpp
                LIBS pamctl_board nlohmann_json::nlohmann_json)
add_dependencies(test_rig_calibrate pamctl_tool)

# The options that set settings fields come from the field lists (src/tool/field_options.hpp):
# help, unit, range, default, and errors named by option; each one in --help with its unit.
find_package(CLI11 REQUIRED)
pamctl_add_test(test_field_options SOURCES test_field_options.cpp
                LIBS pamctl_loop pamctl_controllers pamctl_estimators pamctl_sim pamctl_transport
                     CLI11::CLI11)
target_include_directories(test_field_options PRIVATE ${PROJECT_SOURCE_DIR}/src/tool)
add_dependencies(test_field_options pamctl_tool)

# One timing convention for command_kpa: track logs identify to the simulator's dead time in
# either convention (metadata, --command-shift), the note and warning on misaligned logs, and
# the tracking of loops built on those models (spawns the tool).
pamctl_add_test(test_command_timing SOURCES test_command_timing.cpp
                LIBS pamctl_controllers pamctl_sim pamctl_core nlohmann_json::nlohmann_json)
add_dependencies(test_command_timing pamctl_tool)
pamctl_add_test(test_tune_pid_tool SOURCES test_tune_pid_tool.cpp
                LIBS pamctl_loop pamctl_controllers pamctl_core nlohmann_json::nlohmann_json)
add_dependencies(test_tune_pid_tool pamctl_tool)

# `pamctl track --rig joint`: the antagonistic joint's loop from the command line.
pamctl_add_test(test_track_joint SOURCES test_track_joint.cpp
                LIBS pamctl_estimators pamctl_sim nlohmann_json::nlohmann_json)
add_dependencies(test_track_joint pamctl_tool)
