# compctl_cli_readers: the program's flag, settings, problem and checkpoint readers, a library of their own so that
# the program and the fuzz targets (tests/fuzz/) link one compile of them. Included by bench/ and, in a build
# without the program (the libFuzzer build), by tests/fuzz/.
set(compctl_cli_reader_sources ${PROJECT_SOURCE_DIR}/bench/flags.cpp ${PROJECT_SOURCE_DIR}/bench/settings.cpp
                               ${PROJECT_SOURCE_DIR}/bench/problem.cpp ${PROJECT_SOURCE_DIR}/bench/checkpointing.cpp)
add_library(compctl_cli_readers STATIC ${compctl_cli_reader_sources})
target_link_libraries(compctl_cli_readers PUBLIC compctl::compctl CLI11::CLI11)
compctl_warnings(compctl_cli_readers)
