pamctl_add_test(test_core SOURCES test_dataset.cpp test_rig_log.cpp LIBS pamctl_core)
# The rig-log tests read the example in docs/rig-log.md, so the documented example stays valid.
target_compile_definitions(test_core PRIVATE PAMCTL_DOCS_DIR="${PROJECT_SOURCE_DIR}/docs")
