compctl_library(compctl_tasks tasks)
# The incremental learner builds optimisers by registry name, hence tasks -> optimizers.
target_link_libraries(compctl_tasks PUBLIC compctl_core compctl_sims compctl_optimizers)
