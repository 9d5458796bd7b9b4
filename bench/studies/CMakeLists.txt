# The studies as library calls (compare, fit, snake, paper, bbob, and writing results: output, gnuplot); the
# compctl program and the Python module are thin layers over them.
compctl_library(compctl_studies studies USES core optimizers sims tasks)
# OpenMP: bbob runs its problems in parallel (-fopenmp stays on our own sources).
target_link_libraries(compctl_studies PUBLIC compctl_core compctl_optimizers compctl_tasks PRIVATE OpenMP::OpenMP_CXX)
# build_info() (bench/studies/output.cpp) records these next to every result.
target_compile_definitions(compctl_studies PRIVATE COMPCTL_VERSION="${PROJECT_VERSION}" COMPCTL_BUILD_TYPE="${CMAKE_BUILD_TYPE}")
