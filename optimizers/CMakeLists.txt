compctl_library(compctl_optimizers optimizers USES core INTERNAL nlopt_run.hpp fiber.hpp)
target_link_libraries(compctl_optimizers PUBLIC compctl_core PRIVATE NLopt::nlopt)
# fiber.cpp undefines _FORTIFY_SOURCE before its first include (see there): no header may come before it.
set_source_files_properties(fiber.cpp PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON SKIP_PRECOMPILE_HEADERS ON)
