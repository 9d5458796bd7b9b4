# The studies as library calls (compare, and writing results: output, gnuplot); the compctl program and the Python
# module are thin layers over them.
compctl_library(compctl_studies studies USES core optimizers sims tasks)
target_link_libraries(compctl_studies PUBLIC compctl_core compctl_optimizers compctl_tasks)
# build_info() (bench/studies/output.cpp) records these next to every result.
target_compile_definitions(compctl_studies PRIVATE COMPCTL_VERSION="${PROJECT_VERSION}" COMPCTL_BUILD_TYPE="${CMAKE_BUILD_TYPE}")
