# A project that uses an installed pamctl exactly as a robot application would.
cmake_minimum_required(VERSION 3.16)
project(pamctl_consumer LANGUAGES CXX)
find_package(pamctl 0.2 REQUIRED)
add_executable(consumer consumer.cpp)
target_link_libraries(consumer PRIVATE pamctl::pamctl)
add_executable(readme_example ${README_EXAMPLE})
target_link_libraries(readme_example PRIVATE pamctl::pamctl)
