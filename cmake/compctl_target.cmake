# compctl_library(NAME folder): one library per top-level folder, sources found by glob (sub-folders too, such
# as tasks/controllers/) so that adding a concept means adding its .hpp/.cpp pair and nothing else. Headers
# install under include/compctl/<folder>/ at their path in the folder (detail/ holds internal ones).

# The flags of compctl's own code (libraries, tests, examples, the program), never of a project that uses the
# installed package: warnings, and the same build gives the same bytes (no FMA contraction, never -ffast-math).
function(compctl_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -ffp-contract=off)
  if(COMPCTL_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
  if(COMPCTL_NATIVE)
    target_compile_options(${target} PRIVATE -march=native)
  endif()
  # Eigen must not start threads of its own inside our OpenMP regions.
  target_compile_definitions(${target} PRIVATE EIGEN_DONT_PARALLELIZE)
  if(COMPCTL_WITH_MPI)
    target_compile_definitions(${target} PRIVATE COMPCTL_HAVE_MPI=1)
  endif()
endfunction()

# compctl_test_code(target): a test program (a GoogleTest suite, a fuzz replay) compiles at -O1 in a Release build.
# The libraries it tests keep -O3; its own code is fixtures and assertions, and -O1 compiles it in two thirds of
# the time (bench_tests' second batch: 24.0 s at -O3, 15.4 s at -O1). The bits are the same: without FMA contraction
# and -ffast-math no optimisation level reorders floating-point arithmetic.
function(compctl_test_code target)
  target_compile_options(${target} PRIVATE $<$<CONFIG:Release>:-O1>)
endfunction()

# compctl_precompile(target [headers...]): precompiled headers of the third-party headers nearly every source
# includes (<nlohmann/json.hpp> alone costs each compile about 2 s of parsing). Not for the installed package's users.
function(compctl_precompile target)
  if(COMPCTL_PCH)
    target_precompile_headers(${target} PRIVATE <nlohmann/json.hpp> <Eigen/Core> <algorithm> <cmath> <filesystem>
                                                <functional> <memory> <optional> <string> <vector> ${ARGN})
  endif()
endfunction()

include(${CMAKE_CURRENT_LIST_DIR}/compctl_dependencies.cmake)

# compctl_library(name folder [USES folders its sources may include...] [INTERNAL headers not installed...])
function(compctl_library name folder)
  cmake_parse_arguments(PARSE_ARGV 2 arg "" "" "USES;INTERNAL")
  file(GLOB_RECURSE sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
  file(GLOB_RECURSE headers CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.hpp)
  foreach(internal ${arg_INTERNAL})
    list(REMOVE_ITEM headers ${CMAKE_CURRENT_SOURCE_DIR}/${internal})
  endforeach()
  add_library(${name} ${sources})
  add_library(compctl::${folder} ALIAS ${name})
  # Our headers use C++20, so every user of them compiles as C++20 too.
  target_compile_features(${name} PUBLIC cxx_std_20)
  set_target_properties(${name} PROPERTIES EXPORT_NAME ${folder})
  # Headers are included as <compctl/core/task.hpp>; the build tree maps the project root to that prefix.
  target_include_directories(${name} PUBLIC $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/include>
                                            $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  file(MAKE_DIRECTORY ${PROJECT_BINARY_DIR}/include/compctl)
  file(CREATE_LINK ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_BINARY_DIR}/include/compctl/${folder} SYMBOLIC)
  compctl_warnings(${name})
  if(NOT folder STREQUAL "sims")
    compctl_precompile(${name})
  endif()
  foreach(header ${headers})
    file(RELATIVE_PATH relative ${CMAKE_CURRENT_SOURCE_DIR} ${header})
    get_filename_component(subfolder ${relative} DIRECTORY)
    install(FILES ${header} DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/compctl/${folder}/${subfolder})
  endforeach()
  compctl_install_component(${name} ${folder})
  compctl_check_includes(${folder} ${arg_USES})
endfunction()

# compctl_install_component(target component): the target and its own targets file, which the package's
# config loads only when the component is asked for (so that a user of core never needs Box2D).
function(compctl_install_component target component)
  install(TARGETS ${target} EXPORT compctl_${component}_targets
          ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
          LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
          INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
  install(EXPORT compctl_${component}_targets NAMESPACE compctl:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/compctl)
endfunction()
