compctl_library(compctl_tasks tasks USES core sims INTERNAL snake_settings_json.hpp)
# Not optimizers: the incremental learner finds optimisers by name in core's registry.
target_link_libraries(compctl_tasks PUBLIC compctl_core compctl_sims PRIVATE OpenMP::OpenMP_CXX)
