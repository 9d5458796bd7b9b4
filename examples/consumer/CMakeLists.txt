# A research project that uses an installed compctl: the whole of its build setup. It asks for the
# optimisers only, so it needs Eigen, nlohmann-json, NLopt and OpenMP, and neither Box2D nor MPI.
cmake_minimum_required(VERSION 3.25)
project(compctl_consumer LANGUAGES CXX)
find_package(compctl REQUIRED COMPONENTS core optimizers)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE compctl::optimizers)
