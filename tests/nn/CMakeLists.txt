# Tests of the neural-network engine (estimators/src/nn). The gradient and golden tests use the
# internal double-precision kernels, hence the private include of estimators/src.
pamctl_add_test(test_nn SOURCES test_nn_network.cpp test_nn_gradients.cpp test_nn_golden.cpp
                                test_nn_train.cpp
                LIBS pamctl_estimators Eigen3::Eigen nlohmann_json::nlohmann_json)
target_include_directories(test_nn PRIVATE ${PROJECT_SOURCE_DIR}/estimators/src)
# Its own executable: it replaces malloc and operator new to count allocations.
pamctl_add_test(test_nn_alloc SOURCES test_nn_alloc.cpp LIBS pamctl_estimators)
