# The controllers component: PID, MPC (Ipopt, private), the closed loop.
add_library(pamctl_controllers INTERFACE)
add_library(pamctl::controllers ALIAS pamctl_controllers)
set_target_properties(pamctl_controllers PROPERTIES EXPORT_NAME controllers)
target_include_directories(pamctl_controllers INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(pamctl_controllers INTERFACE pamctl_estimators)
install(TARGETS pamctl_controllers EXPORT pamctlTargets)
install(DIRECTORY include/pamctl DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
