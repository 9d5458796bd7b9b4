#include "mpi_units.hpp"

#include <chrono>
#include <exception>
#include <list>
#include <string>

#include "detail/mpi_protocol.hpp"
#include "error.hpp"
#include "mpi_evaluator.hpp"
#include "stop.hpp"

namespace compctl {
using namespace mpi_protocol;

MpiUnitExecutor::MpiUnitExecutor(MpiSession& session, double timeout_seconds)
    : session_(session), timeout_seconds_(timeout_seconds) {
  if (session.rank() != 0) throw std::logic_error("MpiUnitExecutor: build it on rank 0; the other ranks serve");
  if (session.size() < 2)
    throw ConfigError("evaluator", "'mpi'",
                      "needs at least 2 MPI ranks (rank 0 hands out the units, ranks 1..K-1 run them), got " +
                          std::to_string(session.size()) + "; launch with mpiexec -n K, K >= 2");
  if (!(timeout_seconds >= 0.0) || std::isinf(timeout_seconds))
    throw ConfigError("mpi.timeout_seconds", seconds_text(timeout_seconds), "must be finite and >= 0 (0: none)");
  session.note_evaluator_created();
}

nlohmann::json MpiUnitExecutor::describe() const {
  return {{"name", "mpi"},
          {"ranks", session_.size()},
          {"workers", session_.size() - 1},
          {"timeout_seconds", timeout_seconds_}};
}

void MpiUnitExecutor::run(const std::vector<nlohmann::json>& units, const UnitDone& done) {
  if (session_.broken()) throw std::logic_error("MpiUnitExecutor: the MPI session is broken (a rank was lost)");
  if (session_.finished()) throw std::logic_error("MpiUnitExecutor: the workers of this session were stopped already");
  const MPI_Comm comm = session_.communicator();
  auto lost = [&](int rank, const std::string& what) {
    session_.mark_broken();
    return MpiWorkerLost(rank, what);
  };

  // One unit per worker at a time: units are long (seconds to minutes), so a second one in a worker's mailbox
  // would only keep it from a worker that is free sooner. -1: the worker holds none.
  const int workers = session_.size() - 1;
  std::vector<long long> holds(static_cast<std::size_t>(workers), -1);
  std::vector<Clock::time_point> since(static_cast<std::size_t>(workers));
  std::size_t next = 0, running = 0;
  std::list<std::vector<char>> sent;  // each send's bytes live until its request completes
  std::list<MPI_Request> requests;
  auto hand_out = [&](int worker) {
    if (next >= units.size() || stop_requested()) return;
    Writer out;
    out.put(static_cast<std::uint64_t>(next));
    out.put_text(units[next].dump());
    sent.push_back(std::move(out.bytes()));
    requests.push_back(MPI_REQUEST_NULL);
    const int rc = MPI_Isend(sent.back().data(), static_cast<int>(sent.back().size()), MPI_BYTE, worker + 1, kUnit,
                             comm, &requests.back());
    if (rc != MPI_SUCCESS)
      throw lost(worker + 1, "MPI send to rank " + std::to_string(worker + 1) + " failed: " + mpi_error_text(rc));
    holds[static_cast<std::size_t>(worker)] = static_cast<long long>(next++);
    since[static_cast<std::size_t>(worker)] = Clock::now();
    ++running;
  };
  for (int w = 0; w < workers; ++w) hand_out(w);

  Backoff backoff(kRankZeroMaxSleepMicroseconds);
  std::vector<char> bytes;
  std::exception_ptr failure;  // from done: the units under way still end, then it is rethrown
  while (running > 0) {
    int flag = 0;
    MPI_Status status;
    int rc = MPI_Iprobe(MPI_ANY_SOURCE, kUnitResult, comm, &flag, &status);
    if (rc != MPI_SUCCESS) throw lost(-1, "MPI probe on rank 0 failed: " + mpi_error_text(rc));
    if (!flag) {
      if (timeout_seconds_ > 0.0)
        for (int w = 0; w < workers; ++w) {
          const double silent =
              std::chrono::duration<double>(Clock::now() - since[static_cast<std::size_t>(w)]).count();
          if (holds[static_cast<std::size_t>(w)] >= 0 && silent > timeout_seconds_)
            throw lost(w + 1, "MPI rank " + std::to_string(w + 1) + " sent no result for " + seconds_text(silent) +
                                  " s (timeout " + seconds_text(timeout_seconds_) + " s) while running unit " +
                                  std::to_string(holds[static_cast<std::size_t>(w)]) + "; it has died or hangs");
        }
      backoff.wait();
      continue;
    }
    backoff.reset();
    const int worker = status.MPI_SOURCE - 1;
    if (worker < 0 || worker >= workers || holds[static_cast<std::size_t>(worker)] < 0)
      throw lost(status.MPI_SOURCE,
                 "a unit's result came from MPI rank " + std::to_string(status.MPI_SOURCE) + ", which holds no unit");
    int size = 0;
    MPI_Get_count(&status, MPI_BYTE, &size);
    bytes.resize(static_cast<std::size_t>(size));
    rc = MPI_Recv(bytes.data(), size, MPI_BYTE, status.MPI_SOURCE, kUnitResult, comm, MPI_STATUS_IGNORE);
    if (rc != MPI_SUCCESS)
      throw lost(status.MPI_SOURCE,
                 "MPI receive from rank " + std::to_string(status.MPI_SOURCE) + " failed: " + mpi_error_text(rc));
    Reader in(bytes);
    const auto index = in.get<std::uint64_t>();
    const auto unit_status = in.get<std::uint64_t>();
    if (index != static_cast<std::uint64_t>(holds[static_cast<std::size_t>(worker)]) || unit_status > kUnitInterrupted)
      throw lost(status.MPI_SOURCE, "MPI rank " + std::to_string(status.MPI_SOURCE) + " sent a malformed result");
    holds[static_cast<std::size_t>(worker)] = -1;
    --running;
    UnitOutcome outcome;
    outcome.interrupted = unit_status == kUnitInterrupted;
    if (unit_status == kUnitOk) outcome.result = nlohmann::json::parse(in.rest());
    if (unit_status == kUnitFailed) outcome.error = in.rest();
    if (!failure) {
      try {
        done(static_cast<std::size_t>(index), outcome);
      } catch (...) {
        failure = std::current_exception();
        next = units.size();  // no more units: end the ones under way, then report
      }
    }
    hand_out(worker);
  }
  for (MPI_Request& r : requests) MPI_Wait(&r, MPI_STATUS_IGNORE);
  if (failure) std::rethrow_exception(failure);
}

}  // namespace compctl
