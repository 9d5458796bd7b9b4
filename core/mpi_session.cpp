#include "mpi_session.hpp"

#include <cstdlib>
#include <stdexcept>
#include <string>

namespace compctl {
namespace {

MpiSession* the_session = nullptr;

}  // namespace

MpiSession::MpiSession() {
  if (the_session) throw std::runtime_error("MpiSession: there is a session already");
  int initialised = 0;
  MPI_Initialized(&initialised);
  if (initialised) throw std::runtime_error("MpiSession: MPI is initialised already");
  int provided = MPI_THREAD_SINGLE;
  MPI_Init_thread(nullptr, nullptr, MPI_THREAD_FUNNELED, &provided);
  if (provided < MPI_THREAD_FUNNELED) {
    MPI_Finalize();
    throw std::runtime_error("MpiSession: the MPI library offers no thread support (MPI_THREAD_FUNNELED needed)");
  }
  MPI_Comm_dup(MPI_COMM_WORLD, &communicator_);
  MPI_Comm_set_errhandler(communicator_, MPI_ERRORS_RETURN);
  MPI_Comm_rank(communicator_, &rank_);
  MPI_Comm_size(communicator_, &size_);
  the_session = this;
}

MpiSession::~MpiSession() {
  the_session = nullptr;
  // One rank alone has nobody to wait for; with several, a rank 0 that never stopped its workers would
  // leave them serving while MPI_Finalize waits for them.
  if (broken_ || (size_ > 1 && !finished_)) MPI_Abort(MPI_COMM_WORLD, broken_ ? abort_code_ : 1);
  MPI_Comm_free(&communicator_);
  MPI_Finalize();
}

void MpiSession::mark_broken(int exit_code) {
  broken_ = true;
  abort_code_ = exit_code == 0 ? 1 : exit_code;
}

bool MpiSession::launched_by_mpi() {
  for (const char* name : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_RANK", "PMI_SIZE", "MPI_LOCALNRANKS"})
    if (std::getenv(name)) return true;
  return false;
}

MpiSession* MpiSession::current() { return the_session; }

}  // namespace compctl
