# compctl_library(NAME folder): one library per top-level folder, sources found by glob so that adding a
# concept means adding its .hpp/.cpp pair and nothing else. Headers install under include/compctl/<folder>/.
function(compctl_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic)
  if(COMPCTL_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()

function(compctl_library name folder)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
  file(GLOB headers CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.hpp)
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
  # Same build, same bytes: no FMA contraction, never -ffast-math.
  target_compile_options(${name} PUBLIC -ffp-contract=off)
  if(COMPCTL_NATIVE)
    target_compile_options(${name} PUBLIC -march=native)
  endif()
  compctl_warnings(${name})
  install(FILES ${headers} DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/compctl/${folder})
endfunction()
