# The studies as library calls (compare); the compctl program is a thin layer over them.
compctl_library(compctl_studies studies USES core optimizers sims tasks)
target_link_libraries(compctl_studies PUBLIC compctl_core compctl_optimizers compctl_tasks)
