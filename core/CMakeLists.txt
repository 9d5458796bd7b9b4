compctl_library(compctl_core core)
# Eigen must not start threads of its own inside our OpenMP regions.
target_compile_definitions(compctl_core PUBLIC EIGEN_DONT_PARALLELIZE)
target_link_libraries(compctl_core PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json OpenMP::OpenMP_CXX)
if(COMPCTL_WITH_MPI)
  target_link_libraries(compctl_core PUBLIC MPI::MPI_CXX)
  target_compile_definitions(compctl_core PUBLIC COMPCTL_HAVE_MPI=1)
else()
  # The MPI sources stay out of the library (their headers say why when included).
  get_target_property(core_sources compctl_core SOURCES)
  list(FILTER core_sources EXCLUDE REGEX "/mpi_[a-z_]*\\.cpp$")
  set_property(TARGET compctl_core PROPERTY SOURCES ${core_sources})
endif()
