# tasks/ holds three kinds of things, one concept per .hpp/.cpp pair (the name prefix says the experiment):
#   controllers/  the sub-controllers and the compositional controller (<compctl/tasks/controllers/...>)
#   experiments/  the incremental learner, the monolithic baselines and the two experiments' drivers
#   (the rest)    the tasks: test functions, bbob, the fitting and snake objectives, the task registry
compctl_library(compctl_tasks tasks USES core sims INTERNAL snake_settings_json.hpp)
# Not optimizers: the incremental learner finds optimisers by name in core's registry.
target_link_libraries(compctl_tasks PUBLIC compctl_core compctl_sims PRIVATE OpenMP::OpenMP_CXX)
