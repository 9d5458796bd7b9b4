include(GoogleTest)
# One test binary per source folder, mirroring it: tests/core/evaluator_test.cpp tests core/evaluator.*.
foreach(folder core optimizers tasks sims bench)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${folder}/*_test.cpp)
  if(NOT sources)
    continue()
  endif()
  add_executable(${folder}_tests ${sources})
  target_link_libraries(${folder}_tests PRIVATE compctl::compctl GTest::gtest_main GTest::gmock)
  compctl_warnings(${folder}_tests)
  if(TARGET compctl_cli)
    target_compile_definitions(${folder}_tests PRIVATE COMPCTL_BINARY="$<TARGET_FILE:compctl_cli>")
    add_dependencies(${folder}_tests compctl_cli)
  endif()
  gtest_discover_tests(${folder}_tests DISCOVERY_TIMEOUT 120 PROPERTIES LABELS ${folder})
endforeach()

# The installed package works for a separate project (find_package(compctl)).
add_test(NAME consumer_project
         COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${PROJECT_BINARY_DIR} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
                 -DWORK_DIR=${PROJECT_BINARY_DIR}/consumer_test -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer_project.cmake)
set_tests_properties(consumer_project PROPERTIES LABELS install TIMEOUT 600)

# The examples run and reach what they promise (their exit code says so).
foreach(example custom_task custom_optimizer)
  if(TARGET example_${example})
    add_test(NAME example_${example} COMMAND example_${example})
    set_tests_properties(example_${example} PROPERTIES LABELS examples)
  endif()
endforeach()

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
