compctl_library(compctl_optimizers optimizers USES core INTERNAL nlopt_run.hpp)
target_link_libraries(compctl_optimizers PUBLIC compctl_core PRIVATE NLopt::nlopt)
