#pragma once
/// MpiSession: MPI for the lifetime of one object (MPI_Init_thread to MPI_Finalize) and the communicator
/// that compctl's MPI evaluator talks over. In the library compctl::mpi, built when compctl is configured with
/// COMPCTL_WITH_MPI.
#include <mpi.h>

namespace compctl {

/// One per process, created before anything else uses MPI. Rank 0 runs the program; the other ranks serve
/// evaluations (serve_evaluations in mpi_evaluator.hpp) until rank 0 stops them.
class MpiSession {
 public:
  /// MPI_Init_thread at the level "funneled": only the main thread calls MPI (OpenMP threads inside an
  /// evaluation never do). Throws std::runtime_error when MPI is initialised already, when the library
  /// offers less than "funneled", or when there is a session already.
  MpiSession();
  /// MPI_Finalize when the session ended cleanly; MPI_Abort of the whole job when it was marked broken or
  /// when rank 0 never stopped its workers, since MPI_Finalize would then wait forever for ranks that are
  /// gone or still serving.
  ~MpiSession();
  MpiSession(const MpiSession&) = delete;
  MpiSession& operator=(const MpiSession&) = delete;

  /// This process's rank (0 runs the program).
  int rank() const { return rank_; }
  /// The number of ranks.
  int size() const { return size_; }
  /// A duplicate of MPI_COMM_WORLD (compctl's messages never meet the application's) whose error handler
  /// returns error codes instead of aborting, so that a failed call can be reported with its rank.
  MPI_Comm communicator() const { return communicator_; }

  /// True when the environment shows an MPI launcher (Open MPI's mpiexec, a PMI or PMIx launcher such as
  /// srun --mpi=pmix, MPICH's hydra): the test the compctl program uses to decide whether to start MPI.
  static bool launched_by_mpi();
  /// The session of this process, or nullptr.
  static MpiSession* current();

  /// Rank 0 has stopped the workers, or this worker was stopped: the destructor may finalise.
  void mark_finished() { finished_ = true; }
  /// See mark_finished().
  bool finished() const { return finished_; }
  /// A rank is lost or a call failed: the destructor aborts the job with exit_code instead of finalising.
  void mark_broken(int exit_code = 1);
  /// See mark_broken().
  bool broken() const { return broken_; }

  /// True once an MpiEvaluator has been built on rank 0 (the compctl program warns when ranks stayed idle).
  bool evaluators_created() const { return evaluators_created_; }
  /// Called by MpiEvaluator's constructor.
  void note_evaluator_created() { evaluators_created_ = true; }

 private:
  int rank_ = 0;
  int size_ = 1;
  MPI_Comm communicator_ = MPI_COMM_NULL;
  bool finished_ = false;
  bool broken_ = false;
  int abort_code_ = 1;
  bool evaluators_created_ = false;
};

}  // namespace compctl
