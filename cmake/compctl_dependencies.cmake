# Dependencies one way: optimizers -> core; sims -> nothing of ours; tasks -> core, sims. A source of a library
# folder that includes a compctl header of another folder not allowed for it stops the configure step, as
# sims/ refuses a header that includes Box2D. Also run as a script (cmake -DFOLDER_DIR=... -DFOLDER=tasks
# -DALLOWED=core,sims -P this file) by the test include_directions_refused, which sees it refuse a planted
# wrong-way include.
if(CMAKE_SCRIPT_MODE_FILE)
  cmake_minimum_required(VERSION 3.25)
endif()

# compctl_check_includes(folder [allowed folders...]) for the folder of the calling CMakeLists.txt.
function(compctl_check_includes folder)
  file(GLOB_RECURSE files CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.hpp ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
  compctl_check_include_files("${folder}" "${ARGN}" ${files})
endfunction()

# compctl_check_include_files(folder "allowed;folders" files...): FATAL_ERROR naming the file and the include.
function(compctl_check_include_files folder allowed)
  foreach(file ${ARGN})
    # <compctl/X/...> and "../X/..." both name folder X.
    file(STRINGS ${file} includes REGEX "^[ \t]*#[ \t]*include[ \t]*[<\"](compctl/|\\.\\./)[a-z_]+/")
    foreach(line ${includes})
      string(REGEX REPLACE "^[ \t]*#[ \t]*include[ \t]*[<\"](compctl/|\\.\\./)([a-z_]+)/.*" "\\2" target "${line}")
      if(NOT target STREQUAL folder AND NOT target IN_LIST allowed)
        if(allowed)
          string(REPLACE ";" ", " allowed_text "${allowed}")
        else()
          set(allowed_text "nothing else of compctl")
        endif()
        message(FATAL_ERROR "${file}: '${line}' points the wrong way: ${folder}/ may include ${allowed_text} "
                            "(dependencies one way: optimizers -> core; tasks -> core, sims; sims -> nothing of ours)")
      endif()
    endforeach()
  endforeach()
endfunction()

if(CMAKE_SCRIPT_MODE_FILE AND FOLDER_DIR)
  file(GLOB_RECURSE files ${FOLDER_DIR}/*.hpp ${FOLDER_DIR}/*.cpp)
  string(REPLACE "," ";" allowed "${ALLOWED}")
  compctl_check_include_files("${FOLDER}" "${allowed}" ${files})
endif()
