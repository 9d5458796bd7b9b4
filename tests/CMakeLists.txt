include(GoogleTest)
# One test binary per source folder, mirroring it: tests/core/evaluator_test.cpp tests core/evaluator.*.
foreach(folder core optimizers tasks sims bench)
  file(GLOB_RECURSE sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${folder}/*_test.cpp)
  if(NOT sources)
    continue()
  endif()
  add_executable(${folder}_tests ${sources} builtin_optimizers.cpp)
  target_link_libraries(${folder}_tests PRIVATE compctl::compctl GTest::gtest_main GTest::gmock)
  compctl_warnings(${folder}_tests)
  compctl_test_code(${folder}_tests)
  compctl_precompile(${folder}_tests <gtest/gtest.h>)
  target_compile_definitions(${folder}_tests PRIVATE COMPCTL_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")
  if(folder STREQUAL "bench" AND TARGET compctl_studies)
    target_link_libraries(${folder}_tests PRIVATE compctl_studies)
  endif()
  # Only the program's tests run the program, so only they wait for it to be built.
  if(folder STREQUAL "bench" AND TARGET compctl_cli)
    target_compile_definitions(${folder}_tests PRIVATE COMPCTL_BINARY="$<TARGET_FILE:compctl_cli>")
    add_dependencies(${folder}_tests compctl_cli)
  endif()
  gtest_discover_tests(${folder}_tests DISCOVERY_TIMEOUT 120 PROPERTIES LABELS ${folder})
endforeach()

# The batched RNN's tanh probe once more, in a process where glibc is told to ignore FMA and AVX2 and so runs its
# SSE2 expm1: no kernel may then be chosen (tests/tasks/controllers/rnn_batch_test.cpp).
add_test(NAME TanhKernel.FollowsGlibcsChoiceOfExpm1.WithoutFma
         COMMAND tasks_tests --gtest_filter=TanhKernel.*:RecurrentNetwork.RespondBatch*:RecurrentNetwork.BatchSize*)
set_tests_properties(TanhKernel.FollowsGlibcsChoiceOfExpm1.WithoutFma PROPERTIES LABELS tasks
                     ENVIRONMENT "GLIBC_TUNABLES=glibc.cpu.hwcaps=-AVX2,-FMA;COMPCTL_EXPECT_LIBM_TANH=1")

# The fuzz targets' inputs replayed without libFuzzer (tests/fuzz/; with COMPCTL_FUZZ the folder builds the
# fuzzers instead).
if(TARGET CLI11::CLI11 AND NOT COMPCTL_FUZZ)
  add_subdirectory(fuzz)
endif()

# The MPI evaluator: its own tests run as one job of 3 ranks (rank 0 runs GoogleTest, ranks 1 and 2 evaluate),
# oversubscribed on machines with fewer cores and allowed as root (CI containers); the program's MPI tests
# (tests/bench/compctl_mpi_test.cpp) launch mpiexec themselves, the same way.
if(COMPCTL_WITH_MPI)
  execute_process(COMMAND ${MPIEXEC_EXECUTABLE} --version OUTPUT_VARIABLE mpiexec_version ERROR_QUIET)
  if(mpiexec_version MATCHES "Open MPI|OpenRTE")
    set(default_mpiexec_flags --oversubscribe)
  endif()
  set(COMPCTL_MPIEXEC_FLAGS "${default_mpiexec_flags}" CACHE STRING "Flags of mpiexec before -n in the MPI tests")
  # Open MPI's shared-memory single copy (process_vm_readv) is blocked in most containers; copy-in/out works
  # everywhere and is all these small jobs need.
  set(mpi_test_environment OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
                           OMPI_MCA_btl_vader_single_copy_mechanism=none)

  add_executable(core_mpi_tests core/mpi_evaluator_mpi.cpp builtin_optimizers.cpp)
  target_link_libraries(core_mpi_tests PRIVATE compctl::compctl GTest::gtest)
  compctl_warnings(core_mpi_tests)
  compctl_test_code(core_mpi_tests)
  add_test(NAME core_mpi_tests
           COMMAND ${MPIEXEC_EXECUTABLE} ${COMPCTL_MPIEXEC_FLAGS} ${MPIEXEC_NUMPROC_FLAG} 3 $<TARGET_FILE:core_mpi_tests>)
  set_tests_properties(core_mpi_tests PROPERTIES ENVIRONMENT "${mpi_test_environment}" TIMEOUT 300 LABELS "core;mpi")

  if(TARGET bench_tests)
    string(REPLACE ";" " " mpiexec_flags_text "${COMPCTL_MPIEXEC_FLAGS}")
    target_compile_definitions(bench_tests PRIVATE COMPCTL_MPIEXEC="${MPIEXEC_EXECUTABLE} ${mpiexec_flags_text} ${MPIEXEC_NUMPROC_FLAG}"
                                                   COMPCTL_MPI_TEST_PROGRAM="$<TARGET_FILE:core_mpi_tests>")
    add_dependencies(bench_tests core_mpi_tests)
  endif()
endif()

# The installed package works for a separate project (find_package(compctl)).
add_test(NAME consumer_project
         COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${PROJECT_BINARY_DIR} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
                 -DWORK_DIR=${PROJECT_BINARY_DIR}/consumer_test -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer_project.cmake)
set_tests_properties(consumer_project PROPERTIES LABELS install TIMEOUT 600)

# Dependencies one way: the configure step checks every library folder (cmake/compctl_dependencies.cmake); this
# test plants a wrong-way include (tasks/ including optimizers/) and sees the same check refuse it.
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/wrong_way/tasks/learner.cpp "#include <compctl/optimizers/cmaes.hpp>\n")
add_test(NAME include_directions_refused
         COMMAND ${CMAKE_COMMAND} -DFOLDER_DIR=${CMAKE_CURRENT_BINARY_DIR}/wrong_way/tasks -DFOLDER=tasks
                 -DALLOWED=core,sims -P ${PROJECT_SOURCE_DIR}/cmake/compctl_dependencies.cmake)
set_tests_properties(include_directions_refused PROPERTIES LABELS install PASS_REGULAR_EXPRESSION "points the wrong way")
add_test(NAME include_directions_accepted
         COMMAND ${CMAKE_COMMAND} -DFOLDER_DIR=${PROJECT_SOURCE_DIR}/tasks -DFOLDER=tasks
                 -DALLOWED=core,sims -P ${PROJECT_SOURCE_DIR}/cmake/compctl_dependencies.cmake)
set_tests_properties(include_directions_accepted PROPERTIES LABELS install)

# The include order of .clang-format holds in every source (tools/include_order.sh; CI installs clang-format).
find_program(COMPCTL_CLANG_FORMAT NAMES clang-format clang-format-14)
if(COMPCTL_CLANG_FORMAT)
  add_test(NAME include_order COMMAND bash ${PROJECT_SOURCE_DIR}/tools/include_order.sh ${COMPCTL_CLANG_FORMAT})
  set_tests_properties(include_order PROPERTIES LABELS install)
endif()

# The examples run and reach what they promise (their exit code says so).
foreach(example custom_task custom_optimizer compare_from_code)
  if(TARGET example_${example})
    add_test(NAME example_${example} COMMAND example_${example})
    set_tests_properties(example_${example} PROPERTIES LABELS examples)
  endif()
endforeach()
if(TARGET example_compositional_controller AND TARGET example_reuse_controller)
  set(repertoire ${CMAKE_CURRENT_BINARY_DIR}/example_rhythms_controller.json)
  add_test(NAME example_compositional_controller COMMAND example_compositional_controller ${repertoire})
  add_test(NAME example_reuse_controller COMMAND example_reuse_controller ${repertoire})
  set_tests_properties(example_compositional_controller PROPERTIES LABELS examples FIXTURES_SETUP repertoire)
  set_tests_properties(example_reuse_controller PROPERTIES LABELS examples FIXTURES_REQUIRED repertoire)
endif()

# The snake replay page in a real browser (headless Chromium, Debian's chromium package), only where it is
# installed: the page draws the snake and it moves between two screenshots.
find_program(COMPCTL_CHROMIUM NAMES chromium chromium-browser)
find_package(Python3 COMPONENTS Interpreter QUIET)
if(COMPCTL_CHROMIUM AND Python3_Interpreter_FOUND AND TARGET compctl_cli)
  add_test(NAME snake_replay_browser
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/bench/snake_replay_browser.py
                   $<TARGET_FILE:compctl_cli> ${COMPCTL_CHROMIUM} ${PROJECT_BINARY_DIR}/snake_replay_browser)
  set_tests_properties(snake_replay_browser PROPERTIES LABELS browser TIMEOUT 300)
endif()

# The Python module: its pytest files and its examples, run against the module in build/python.
if(TARGET compctl_python)
  set(python_test_environment "PYTHONPATH=${PROJECT_BINARY_DIR}/python" "COMPCTL_BUILD_DIR=${PROJECT_BINARY_DIR}")
  file(GLOB python_tests CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/python/tests/test_*.py)
  foreach(test_file ${python_tests})
    get_filename_component(stem ${test_file} NAME_WE)
    add_test(NAME python_${stem} COMMAND ${Python3_EXECUTABLE} -m pytest -q -s -p no:cacheprovider ${test_file})
    set_tests_properties(python_${stem} PROPERTIES ENVIRONMENT "${python_test_environment}" LABELS python TIMEOUT 600)
  endforeach()
  file(GLOB python_examples CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/examples/python/*.py)
  foreach(example ${python_examples})
    get_filename_component(stem ${example} NAME_WE)
    add_test(NAME example_python_${stem} COMMAND ${Python3_EXECUTABLE} ${example}
             WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
    set_tests_properties(example_python_${stem} PROPERTIES ENVIRONMENT "${python_test_environment}"
                                                           LABELS "python;examples" TIMEOUT 600)
  endforeach()
endif()
