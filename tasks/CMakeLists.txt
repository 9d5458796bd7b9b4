# tasks/ holds three kinds of things (one concept per .hpp/.cpp pair; the name prefix says the experiment):
#   controllers   sub_controller, sub_controller_registry, recurrent_network, cpg, cpg_table,
#                 table_sub_controller, compositional_controller
#   tasks         controller_objective, test_functions, bbob_functions, bbob_task, registry, task_family,
#                 compositional_problem, fitting_objective, fitting_reading, fit_task, snake_episode,
#                 snake_locomotion_settings, snake_locomotion, snake_settings_json (internal), snake_table_task
#   experiments   incremental_learner, monolithic_baselines, fitting_experiment, fitting_scenario,
#                 fitting_trials, fitting_results, snake_experiment, snake_training, snake_controller_file,
#                 snake_schedule
compctl_library(compctl_tasks tasks USES core sims INTERNAL snake_settings_json.hpp)
# Not optimizers: the incremental learner finds optimisers by name in core's registry.
target_link_libraries(compctl_tasks PUBLIC compctl_core compctl_sims PRIVATE OpenMP::OpenMP_CXX)
