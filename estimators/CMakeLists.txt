# The estimators component. The neural-network kernels list their sources in src/nn/sources.cmake.
set(PAMCTL_ESTIMATORS_SOURCES
  ${CMAKE_CURRENT_SOURCE_DIR}/src/truth_estimator.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/model_estimator.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/model_file.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/training_data.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/linear_estimator.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/neural_estimator.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/load_estimator.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/training.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/evaluation.cpp
)
include(src/nn/sources.cmake)
pamctl_add_library(pamctl_estimators estimators SOURCES ${PAMCTL_ESTIMATORS_SOURCES})
target_include_directories(pamctl_estimators PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(pamctl_estimators PUBLIC pamctl_core
                                        PRIVATE nlohmann_json::nlohmann_json Threads::Threads
                                                $<BUILD_INTERFACE:pamctl_internal>)
install(DIRECTORY include/pamctl DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
