# Neural-network kernels (LSTM, MLP, BatchNorm, PReLU, dense; training). Included by
# estimators/CMakeLists.txt.
list(APPEND PAMCTL_ESTIMATORS_SOURCES
  ${CMAKE_CURRENT_LIST_DIR}/network.cpp
  ${CMAKE_CURRENT_LIST_DIR}/backprop.cpp
  ${CMAKE_CURRENT_LIST_DIR}/train.cpp
)
