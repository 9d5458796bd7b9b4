compctl_library(compctl_core core)
# Dependencies private where no header needs them: OpenMP's -fopenmp stays on our sources (a static library
# still links libgomp into the program through $<LINK_ONLY:...>).
target_link_libraries(compctl_core PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json PRIVATE OpenMP::OpenMP_CXX)
# The MPI evaluator is a library of its own (compctl::mpi), so that core needs no MPI.
get_target_property(core_sources compctl_core SOURCES)
list(FILTER core_sources EXCLUDE REGEX "/mpi_[a-z_]*\\.cpp$")
set_property(TARGET compctl_core PROPERTY SOURCES ${core_sources})
if(COMPCTL_WITH_MPI)
  add_library(compctl_mpi mpi_evaluator.cpp mpi_session.cpp mpi_units.cpp)
  add_library(compctl::mpi ALIAS compctl_mpi)
  set_target_properties(compctl_mpi PROPERTIES EXPORT_NAME mpi)
  # <mpi.h> is in the MPI headers' includes, so MPI is public here.
  target_link_libraries(compctl_mpi PUBLIC compctl_core MPI::MPI_CXX PRIVATE OpenMP::OpenMP_CXX)
  compctl_warnings(compctl_mpi)
  compctl_install_component(compctl_mpi mpi)
endif()
