# The rig simulator component (pamctl::sim): the digital twin of the paper's rig (a Plant) and
# the paper's pressure protocols. Builds on the core only.
pamctl_add_library(pamctl_sim sim SOURCES
  ${CMAKE_CURRENT_SOURCE_DIR}/joint.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/joint_protocols.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/rig_parts.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/simulator.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/protocols.cpp
)
target_link_libraries(pamctl_sim PUBLIC pamctl_core)
# include/pamctl/sim/, and the two headers' old paths (before 0.2), which forward to it.
pamctl_install_headers(pamctl_sim DIRECTORY sim FILES simulator.hpp protocols.hpp)
