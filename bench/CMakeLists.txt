add_subdirectory(studies)

include(readers.cmake)

# The compctl command-line program.
file(GLOB cli_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(REMOVE_ITEM cli_sources ${compctl_cli_reader_sources})
add_executable(compctl_cli ${cli_sources})
set_target_properties(compctl_cli PROPERTIES OUTPUT_NAME compctl RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
target_link_libraries(compctl_cli PRIVATE compctl_cli_readers compctl_studies)
compctl_warnings(compctl_cli)
compctl_precompile(compctl_cli <CLI/CLI.hpp>)
install(TARGETS compctl_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# Microbenchmarks: one binary per bench/micro/<name>_bench.cpp, named bench_<name>.
find_package(pagmo QUIET)
file(GLOB micro_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/micro/*_bench.cpp)
if(NOT COMPCTL_BUILD_MICROBENCH)
  set(micro_sources "")
endif()
foreach(source ${micro_sources})
  get_filename_component(stem ${source} NAME_WE)
  string(REGEX REPLACE "_bench$" "" stem ${stem})
  add_executable(bench_${stem} ${source})
  set_target_properties(bench_${stem} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bench)
  target_link_libraries(bench_${stem} PRIVATE compctl::compctl benchmark::benchmark OpenMP::OpenMP_CXX)
  compctl_warnings(bench_${stem})
  if(pagmo_FOUND)
    # Benchmarks that time pagmo next to compctl do so only where Debian's libpagmo-dev is installed.
    target_link_libraries(bench_${stem} PRIVATE Pagmo::pagmo)
    target_compile_definitions(bench_${stem} PRIVATE COMPCTL_HAVE_PAGMO=1)
  endif()
endforeach()
