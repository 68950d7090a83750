# Tests of the neural-network engine (estimators/src/nn). The gradient tests use the internal
# double-precision kernels, hence the private include of estimators/src.
pamctl_add_test(test_nn SOURCES test_nn_network.cpp
                LIBS pamctl_estimators Eigen3::Eigen)
target_include_directories(test_nn PRIVATE ${PROJECT_SOURCE_DIR}/estimators/src)
