# The fuzz targets (tests/fuzz/<name>_fuzzer.cpp, docs/fuzzing.md). With COMPCTL_FUZZ (clang): libFuzzer programs
# fuzz_<name>, run by the CI stage in .ci/sanitizers. Otherwise, in every build with tests: fuzz_replay_<name>, the
# same function under a plain main, a ctest test that replays the seed corpus and the inputs that once crashed.
set(fuzz_targets settings controller checkpoint flags)

# The program's flag, settings and checkpoint readers: the program's library, or in a build without the program
# (the libFuzzer build) the same library made here.
if(NOT TARGET compctl_cli_readers)
  include(${PROJECT_SOURCE_DIR}/bench/readers.cmake)
endif()

foreach(name ${fuzz_targets})
  if(COMPCTL_FUZZ)
    set(target fuzz_${name})
    add_executable(${target} ${name}_fuzzer.cpp)
    target_link_options(${target} PRIVATE -fsanitize=fuzzer)
  else()
    set(target fuzz_replay_${name})
    add_executable(${target} ${name}_fuzzer.cpp replay_main.cpp)
    add_test(NAME ${target} COMMAND ${target} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name}
                                              ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${name})
    set_tests_properties(${target} PROPERTIES LABELS fuzz TIMEOUT 120)
  endif()
  target_link_libraries(${target} PRIVATE compctl_cli_readers)
  compctl_warnings(${target})
  compctl_test_code(${target})
endforeach()
