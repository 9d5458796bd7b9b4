# Installs compctl into a temporary prefix, then (1) loads the whole package in a probe project and checks that
# no imported target hands compile options or definitions to its users, and (2) configures, builds and runs
# examples/consumer, which asks for core and optimizers only, with Box2D and MPI made unfindable.
# Run by CTest with -DBUILD_DIR, -DSOURCE_DIR, -DWORK_DIR.
file(REMOVE_RECURSE ${WORK_DIR})
execute_process(COMMAND ${CMAKE_COMMAND} --install ${BUILD_DIR} --prefix ${WORK_DIR}/prefix RESULT_VARIABLE rc OUTPUT_QUIET)
if(rc)
  message(FATAL_ERROR "install failed: ${rc}")
endif()

# Internal headers stay out of the install.
foreach(internal optimizers/nlopt_run.hpp sims/wheel_friction.hpp tasks/snake_settings_json.hpp)
  if(EXISTS ${WORK_DIR}/prefix/include/compctl/${internal})
    message(FATAL_ERROR "the internal header ${internal} was installed")
  endif()
endforeach()

file(WRITE ${WORK_DIR}/probe/CMakeLists.txt [=[
cmake_minimum_required(VERSION 3.25)
project(compctl_probe LANGUAGES CXX)
find_package(compctl REQUIRED)
foreach(target compctl::core compctl::optimizers compctl::sims compctl::tasks compctl::compctl compctl::mpi)
  if(NOT TARGET ${target})
    if(target STREQUAL "compctl::mpi")
      continue()
    endif()
    message(FATAL_ERROR "${target} is missing")
  endif()
  foreach(property INTERFACE_COMPILE_OPTIONS INTERFACE_COMPILE_DEFINITIONS)
    get_target_property(value ${target} ${property})
    if(value)
      message(FATAL_ERROR "${target} imposes ${property} = '${value}' on its users")
    endif()
  endforeach()
endforeach()
]=])
execute_process(COMMAND ${CMAKE_COMMAND} -S ${WORK_DIR}/probe -B ${WORK_DIR}/probe-build
                        -DCMAKE_PREFIX_PATH=${WORK_DIR}/prefix RESULT_VARIABLE rc)
if(rc)
  message(FATAL_ERROR "the package probe failed: ${rc}")
endif()

execute_process(COMMAND ${CMAKE_COMMAND} -S ${SOURCE_DIR}/examples/consumer -B ${WORK_DIR}/build
                        -DCMAKE_BUILD_TYPE=Release -DCMAKE_PREFIX_PATH=${WORK_DIR}/prefix
                        -DCMAKE_DISABLE_FIND_PACKAGE_box2d=ON -DCMAKE_DISABLE_FIND_PACKAGE_MPI=ON RESULT_VARIABLE rc)
if(rc)
  message(FATAL_ERROR "configuring the consumer project failed: ${rc}")
endif()
execute_process(COMMAND ${CMAKE_COMMAND} --build ${WORK_DIR}/build -j2 RESULT_VARIABLE rc)
if(rc)
  message(FATAL_ERROR "building the consumer project failed: ${rc}")
endif()
execute_process(COMMAND ${WORK_DIR}/build/consumer cma-es RESULT_VARIABLE rc)
if(rc)
  message(FATAL_ERROR "the consumer program failed: ${rc}")
endif()
file(REMOVE_RECURSE ${WORK_DIR})
