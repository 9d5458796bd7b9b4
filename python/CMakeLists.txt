# The Python module compctl: build/python/compctl (the pybind11 extension _compctl and the pure-Python layer),
# so that PYTHONPATH=build/python python3 -c "import compctl" works; `cmake --install` puts it into the
# prefix's site-packages (COMPCTL_PYTHON_INSTALL_DIR; `--component python` installs only the module).
pybind11_add_module(compctl_python MODULE NO_EXTRAS module.cpp tasks.cpp controllers.cpp compare.cpp)
set(compctl_python_package ${PROJECT_BINARY_DIR}/python/compctl)
set_target_properties(compctl_python PROPERTIES OUTPUT_NAME _compctl LIBRARY_OUTPUT_DIRECTORY ${compctl_python_package})
# compctl.compare needs the studies library, built with the program; without the program (COMPCTL_BUILD_BENCH off)
# the module builds it itself.
if(NOT TARGET compctl_studies)
  add_subdirectory(${PROJECT_SOURCE_DIR}/bench/studies ${PROJECT_BINARY_DIR}/bench/studies)
endif()
target_link_libraries(compctl_python PRIVATE compctl::compctl compctl_studies)
compctl_warnings(compctl_python)

# The pure-Python files are copied at configure time (CMake re-runs when one changes).
file(GLOB python_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/compctl/*.py)
foreach(source ${python_sources})
  get_filename_component(file_name ${source} NAME)
  configure_file(${source} ${compctl_python_package}/${file_name} COPYONLY)
endforeach()

set(COMPCTL_PYTHON_INSTALL_DIR "lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/site-packages"
    CACHE STRING "Where `cmake --install` puts the Python package, relative to the prefix")
install(TARGETS compctl_python LIBRARY DESTINATION ${COMPCTL_PYTHON_INSTALL_DIR}/compctl COMPONENT python)
install(FILES ${python_sources} DESTINATION ${COMPCTL_PYTHON_INSTALL_DIR}/compctl COMPONENT python)
