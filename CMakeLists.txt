cmake_minimum_required(VERSION 3.25)
project(compctl VERSION 0.1.0 LANGUAGES CXX)

# Tests, benchmarks and examples are for people working on compctl itself; a project that embeds us
# through add_subdirectory() does not build them unless it asks.
if(CMAKE_SOURCE_DIR STREQUAL PROJECT_SOURCE_DIR)
  set(compctl_top_level ON)
else()
  set(compctl_top_level OFF)
endif()
option(COMPCTL_BUILD_TESTS "Build the GoogleTest suite" ${compctl_top_level})
option(COMPCTL_BUILD_BENCH "Build the compctl program and the Google Benchmarks" ${compctl_top_level})
option(COMPCTL_BUILD_EXAMPLES "Build the examples" ${compctl_top_level})
option(COMPCTL_NATIVE "Compile with -march=native (faster, but bytes differ from a portable build)" OFF)
option(COMPCTL_WERROR "Treat warnings as errors" OFF)
# Precompiled headers (json, Eigen, the standard library; GoogleTest in the tests) in the libraries, the program and
# the tests. Off by default: in .ci/run on 2 cores they did not shorten the Release build, and the AddressSanitizer
# build took 38 min 29 s with them against 20 min 47 s the run before without them (README).
option(COMPCTL_PCH "Precompile the heavy third-party headers" OFF)
# Unity build: each target's sources compiled in batches of 16, so that the headers nearly every source includes
# (json, Eigen, GoogleTest) are parsed, and their inline code generated, once per batch rather than once per
# source. On by default because the first build and CI are where the time goes; for edit-compile cycles on one
# file, -DCOMPCTL_UNITY_BUILD=OFF recompiles that file alone. Our targets only: a project embedding us keeps its own.
option(COMPCTL_UNITY_BUILD "Compile each of compctl's targets in batches of sources (unity build)" ON)
set(CMAKE_UNITY_BUILD ${COMPCTL_UNITY_BUILD})
set(CMAKE_UNITY_BUILD_BATCH_SIZE 16)
option(COMPCTL_BUILD_MICROBENCH "With COMPCTL_BUILD_BENCH, build the Google Benchmarks too (ctest runs none)" ON)
# Sanitizers for CI and debugging, e.g. -DCOMPCTL_SANITIZE=address,undefined or =thread: every target of this
# project (libraries, tests, examples, the compctl program) is compiled and linked with them, and any report
# ends the program (no recovery), so a test with a finding fails.
set(COMPCTL_SANITIZE "" CACHE STRING "Comma-separated -fsanitize= list (address,undefined or thread); empty for none")
# The libFuzzer programs of tests/fuzz/ (clang only): every library compiled for coverage under ASan and UBSan.
# Build their targets only (fuzz_settings, fuzz_controller, fuzz_checkpoint, fuzz_flags); see docs/fuzzing.md.
option(COMPCTL_FUZZ "Build the libFuzzer targets of tests/fuzz (clang; ASan and UBSan)" OFF)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(NLopt REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(box2d REQUIRED)
# Distributed evaluation (MpiEvaluator, `compctl ... --evaluator mpi` under mpiexec or srun): on when an MPI
# is found. Without it core holds no MPI code and needs no MPI.
find_package(MPI COMPONENTS CXX QUIET)
option(COMPCTL_WITH_MPI "Build the MPI evaluator (needs an MPI, e.g. Debian's libopenmpi-dev)" ${MPI_CXX_FOUND})
if(COMPCTL_WITH_MPI AND NOT MPI_CXX_FOUND)
  find_package(MPI COMPONENTS CXX REQUIRED)
endif()

if(COMPCTL_SANITIZE)
  add_compile_options(-fsanitize=${COMPCTL_SANITIZE} -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=${COMPCTL_SANITIZE})
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND COMPCTL_SANITIZE MATCHES "address")
    # GCC 12 to 14 with -fsanitize=address warn falsely inside libstdc++'s <regex> (GCC bug 105616).
    add_compile_options(-Wno-maybe-uninitialized)
  endif()
endif()

if(COMPCTL_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "COMPCTL_FUZZ needs clang (libFuzzer): -DCMAKE_CXX_COMPILER=clang++")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()

include(GNUInstallDirs)
include(cmake/compctl_target.cmake)

add_subdirectory(core)
add_subdirectory(optimizers)
add_subdirectory(sims)
add_subdirectory(tasks)

add_library(compctl INTERFACE)
add_library(compctl::compctl ALIAS compctl)
target_link_libraries(compctl INTERFACE compctl_core compctl_optimizers compctl_sims compctl_tasks)
if(COMPCTL_WITH_MPI)
  target_link_libraries(compctl INTERFACE compctl_mpi)
endif()
set_target_properties(compctl PROPERTIES EXPORT_NAME compctl)

if(COMPCTL_BUILD_BENCH)
  find_package(CLI11 REQUIRED)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
if(COMPCTL_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()
# The Python module (python/): on when Python 3's headers and Debian's pybind11 are found.
# Debian's python3-* packages (numpy, pytest, pybind11) belong to /usr/bin/python3; another python3 first on
# PATH (pyenv, conda) would get a module that its own interpreter cannot test. -DPython3_EXECUTABLE=... overrides.
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python interpreter of the bindings and their tests")
endif()
find_package(Python3 COMPONENTS Interpreter Development.Module QUIET)
find_package(pybind11 CONFIG QUIET)
if(Python3_FOUND AND pybind11_FOUND)
  set(compctl_python_default ON)
else()
  set(compctl_python_default OFF)
endif()
option(COMPCTL_PYTHON "Build the Python module compctl (needs pybind11-dev, python3-dev, python3-numpy)" ${compctl_python_default})
if(COMPCTL_PYTHON)
  find_package(Python3 COMPONENTS Interpreter Development.Module REQUIRED)
  find_package(pybind11 CONFIG REQUIRED)
  add_subdirectory(python)
endif()
if(COMPCTL_FUZZ)
  find_package(CLI11 REQUIRED)
  add_subdirectory(tests/fuzz)
endif()
if(COMPCTL_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()

# The installed package: find_package(compctl [COMPONENTS core optimizers sims tasks mpi]) then
# target_link_libraries(app compctl::optimizers) (or compctl::compctl for all). Each component has its own
# targets file and finds only its own dependencies (cmake/compctlConfig.cmake.in).
include(CMakePackageConfigHelpers)
compctl_install_component(compctl all)
configure_package_config_file(cmake/compctlConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/compctlConfig.cmake
                              INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/compctl)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/compctlConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/compctlConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/compctlConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/compctl)
