# Rig simulator sources. Included by src/CMakeLists.txt.
list(APPEND PAMCTL_CORE_SOURCES
)
