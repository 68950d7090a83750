pamctl_add_library(pamctl_estimators estimators SOURCES
  src/truth_estimator.cpp
)
target_include_directories(pamctl_estimators PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(pamctl_estimators PUBLIC pamctl_core PRIVATE nlohmann_json::nlohmann_json)
install(DIRECTORY include/pamctl DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
