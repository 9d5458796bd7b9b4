# A research project that uses an installed compctl: the whole of its build setup.
cmake_minimum_required(VERSION 3.25)
project(compctl_consumer LANGUAGES CXX)
find_package(compctl REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE compctl::compctl)
