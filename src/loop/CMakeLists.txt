# The loop component: one control step (estimator -> safety -> controller -> command shaping
# -> one TickRecord) and the closed loop on a Plant built on it. Above estimators and
# controllers, below transport, tool and bindings. Installs include/pamctl/loop/ (and only it).
pamctl_add_library(pamctl_loop loop SOURCES
  ${CMAKE_CURRENT_SOURCE_DIR}/control_step.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/tick_log.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/closed_loop.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/joint_loop.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/pid_tuning.cpp)
target_include_directories(pamctl_loop PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(pamctl_loop PUBLIC pamctl_core pamctl_estimators pamctl_controllers)
pamctl_install_headers(pamctl_loop DIRECTORY loop)
