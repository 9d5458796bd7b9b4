compctl_library(compctl_optimizers optimizers USES core INTERNAL nlopt_run.hpp fiber.hpp)
target_link_libraries(compctl_optimizers PUBLIC compctl_core PRIVATE NLopt::nlopt)
# fiber.cpp undefines _FORTIFY_SOURCE before its first include (see there): no header may come before it.
set_source_files_properties(fiber.cpp PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON SKIP_PRECOMPILE_HEADERS ON)
# rbm_samplers.cpp's vector sqrt is one instruction only without errno (the results are the same), and its
# vector types need -Wpsabi off (see there): both stay in that file.
set_source_files_properties(rbm_samplers.cpp PROPERTIES COMPILE_OPTIONS -fno-math-errno SKIP_UNITY_BUILD_INCLUSION ON)
