# tasks/ holds three kinds of things, one concept per .hpp/.cpp pair (the name prefix says the experiment):
#   controllers/  the sub-controllers and the compositional controller (<compctl/tasks/controllers/...>)
#   experiments/  the incremental learner, the monolithic baselines and the two experiments' drivers
#   (the rest)    the tasks: test functions, bbob, the fitting and snake objectives, the task registry
compctl_library(compctl_tasks tasks USES core sims INTERNAL snake_settings_json.hpp controllers/rnn_batch_kernel.hpp)
# Not optimizers: the incremental learner finds optimisers by name in core's registry.
target_link_libraries(compctl_tasks PUBLIC compctl_core compctl_sims PRIVATE OpenMP::OpenMP_CXX)
# The batched 7-neuron kernel, one build per instruction set (controllers/rnn_batch_kernel.hpp): each file alone,
# with its own flags, so that no precompiled header or unity batch of other flags is mixed in.
set_source_files_properties(controllers/rnn_batch_avx2.cpp PROPERTIES COMPILE_OPTIONS "-mavx2;-mfma"
                            SKIP_UNITY_BUILD_INCLUSION ON SKIP_PRECOMPILE_HEADERS ON)
set_source_files_properties(controllers/rnn_batch_avx512.cpp PROPERTIES COMPILE_OPTIONS "-mavx2;-mfma;-mavx512f"
                            SKIP_UNITY_BUILD_INCLUSION ON SKIP_PRECOMPILE_HEADERS ON)
