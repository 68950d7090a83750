# Neural-network kernels (LSTM, MLP, BatchNorm, PReLU, dense; training). Included by
# estimators/CMakeLists.txt.
list(APPEND PAMCTL_ESTIMATORS_SOURCES
)
