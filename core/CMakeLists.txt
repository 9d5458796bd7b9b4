compctl_library(compctl_core core)
# Eigen must not start threads of its own inside our OpenMP regions.
target_compile_definitions(compctl_core PUBLIC EIGEN_DONT_PARALLELIZE)
target_link_libraries(compctl_core PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json OpenMP::OpenMP_CXX)
