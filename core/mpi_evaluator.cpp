#include "mpi_evaluator.hpp"

#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <deque>
#include <exception>
#include <limits>
#include <list>
#include <thread>

#include "detail/mpi_protocol.hpp"
#include "error.hpp"
#include "units.hpp"

namespace compctl {
using namespace mpi_protocol;
namespace {

enum Status : std::uint64_t { kOk = 0, kCandidateFailed = 1, kTaskUnavailable = 2 };

constexpr std::uint64_t kNoIndex = std::numeric_limits<std::uint64_t>::max();
// Chunks in flight per worker: while it evaluates one, the next is already in its mailbox.
constexpr int kDepth = 2;
// Automatic chunks hold at least this much work (so a message costs a few percent at most) but leave at
// least kChunksPerWorker chunks per worker for the queue to balance uneven episodes.
constexpr double kTargetChunkSeconds = 1e-3;
constexpr std::size_t kChunksPerWorker = 4;
// Every task description that is sent gets a number of its own, across evaluators, so that a worker
// never mistakes one task for another.
std::uint64_t next_task_serial() {
  static std::uint64_t serial = 0;
  return ++serial;
}

// The serial of the task each worker holds, by rank: shared by every evaluator of the process (there is
// one session per process), since any of them may have replaced a worker's task since another sent it.
std::vector<std::uint64_t>& held_tasks(int ranks) {
  static std::vector<std::uint64_t> held;
  if (held.size() < static_cast<std::size_t>(ranks)) held.resize(static_cast<std::size_t>(ranks), 0);
  return held;
}

// ---------------------------------------------------------------------------------------------------------
// Worker side

struct WorkerTask {
  std::uint64_t serial = 0;
  std::unique_ptr<Task> task;
  std::vector<std::unique_ptr<Task>> copies;  // one per thread for ThreadSafety::basic
  std::string error;                          // why the description could not be rebuilt
  double seconds_per_candidate = -1.0;        // measured on this rank; < 0: not yet
};

// Below this much work a chunk runs on one thread: waking a team costs more than it saves.
constexpr double kParallelChunkSeconds = 50e-6;

void rebuild(WorkerTask& current, const std::vector<char>& bytes, const TaskBuilder& build) {
  Reader in(bytes);
  current = WorkerTask{};
  current.serial = in.get<std::uint64_t>();
  try {
    current.task = build(nlohmann::json::parse(in.rest()));
    if (!current.task) current.error = "the task builder returned no task";
  } catch (const std::exception& e) {
    current.error = e.what();
  }
}

// One chunk: the fitnesses (or the lowest failure) of candidates first .. first + count - 1.
std::vector<char> evaluate_chunk(WorkerTask& current, const std::vector<char>& bytes, int rank) {
  Reader in(bytes);
  const auto seed = in.get<std::uint64_t>();
  const auto generation = in.get<std::uint64_t>();
  const auto first = in.get<std::uint64_t>();
  const auto count = in.get<std::uint64_t>();
  const auto requested_threads = in.get<std::uint64_t>();
  const auto serial = in.get<std::uint64_t>();
  Population candidates(count);
  for (auto& x : candidates) {
    x.resize(static_cast<Eigen::Index>(in.get<std::uint64_t>()));
    in.get_doubles(x.data(), static_cast<std::size_t>(x.size()));
  }

  Writer out;
  out.put(first);
  out.put(count);
  if (!current.task || current.serial != serial) {
    std::string why =
        current.serial != serial ? "it received no description of this task (protocol error)" : current.error;
    out.put(static_cast<std::uint64_t>(kTaskUnavailable));
    out.put(first);
    out.put(0.0);
    out.put_text("MPI rank " + std::to_string(rank) + " cannot rebuild the task from its description: " + why);
    return std::move(out.bytes());
  }

  const Task& task = *current.task;
  int threads = task.thread_safety() == ThreadSafety::none ? 1 : static_cast<int>(requested_threads);
  if (current.seconds_per_candidate >= 0.0 &&
      current.seconds_per_candidate * static_cast<double>(count) < kParallelChunkSeconds)
    threads = 1;
  if (task.thread_safety() == ThreadSafety::basic)
    while (current.copies.size() < static_cast<std::size_t>(threads)) current.copies.push_back(task.clone());
  std::vector<double> fitness(count, 0.0), seconds(count, 0.0);
  std::vector<std::exception_ptr> errors(count);
  const auto n = static_cast<std::int64_t>(count);
#pragma omp parallel for num_threads(threads) schedule(dynamic, 1)
  for (std::int64_t j = 0; j < n; ++j) {
    const auto k = static_cast<std::size_t>(j);
    try {
      const Task& mine =
          current.copies.empty() ? task : *current.copies[static_cast<std::size_t>(omp_get_thread_num())];
      const auto start = Clock::now();
      fitness[k] = mine.evaluate(candidates[k], {seed, generation, first + k});
      seconds[k] = std::chrono::duration<double>(Clock::now() - start).count();
    } catch (...) {
      errors[k] = std::current_exception();
    }
  }

  std::size_t failed = 0;
  while (failed < count && !errors[failed]) ++failed;
  double total_seconds = 0.0;
  for (double s : seconds) total_seconds += s;
  if (failed == count && count > 0) current.seconds_per_candidate = total_seconds / static_cast<double>(count);
  out.put(static_cast<std::uint64_t>(failed < count ? kCandidateFailed : kOk));
  out.put(failed < count ? first + failed : kNoIndex);
  out.put(total_seconds);
  out.put_doubles(fitness.data(), fitness.size());
  if (failed < count) out.put_text(exception_message(errors[failed]));
  return std::move(out.bytes());
}

// One unit of a study (MpiUnitExecutor): index, then its outcome (UnitStatus and the result or the message).
std::vector<char> run_unit_message(const std::vector<char>& bytes, const UnitRunner& runner, int rank) {
  Reader in(bytes);
  const auto index = in.get<std::uint64_t>();
  UnitOutcome outcome;
  if (!runner) {
    outcome.error = "MPI rank " + std::to_string(rank) + " has no runner for a study's units (serve_evaluations)";
  } else {
    outcome = compctl::run_unit(runner, nlohmann::json::parse(in.rest()));
  }
  Writer out;
  out.put(index);
  out.put(static_cast<std::uint64_t>(outcome.interrupted     ? kUnitInterrupted
                                     : outcome.error.empty() ? kUnitOk
                                                             : kUnitFailed));
  out.put_text(outcome.error.empty() ? outcome.result.dump() : outcome.error);
  return std::move(out.bytes());
}

// ---------------------------------------------------------------------------------------------------------
// Rank 0 side

struct Chunk {
  std::size_t first = 0;
  std::size_t count = 0;
};

struct WorkerState {
  int rank = 0;
  std::deque<Chunk> outstanding;
  Clock::time_point last_heard;
};

struct PendingSend {
  std::vector<char> bytes;
  MPI_Request request = MPI_REQUEST_NULL;
};

}  // namespace

void MpiEvaluatorSettings::validate(int ranks) const {
  if (threads < 1) throw ConfigError("mpi.threads", std::to_string(threads), "must be at least 1");
  if (workers < 0 || workers >= ranks)
    throw ConfigError("mpi.workers", std::to_string(workers),
                      "must be between 0 (every rank but 0) and " + std::to_string(ranks - 1));
  if (!(timeout_seconds >= 0.0) || std::isinf(timeout_seconds))
    throw ConfigError("mpi.timeout_seconds", seconds_text(timeout_seconds), "must be finite and >= 0 (0: none)");
}

nlohmann::json MpiEvaluatorSettings::to_json() const {
  return {{"threads", threads},
          {"candidates_per_message",
           candidates_per_message == 0 ? nlohmann::json("auto") : nlohmann::json(candidates_per_message)},
          {"workers", workers},
          {"timeout_seconds", timeout_seconds}};
}

MpiEvaluator::MpiEvaluator(MpiSession& session, MpiEvaluatorSettings settings)
    : session_(session), settings_(settings) {
  if (session.rank() != 0) throw std::logic_error("MpiEvaluator: build it on rank 0; the other ranks serve");
  if (session.size() < 2)
    throw ConfigError("evaluator", "'mpi'",
                      "needs at least 2 MPI ranks (rank 0 optimises, ranks 1..K-1 evaluate), got " +
                          std::to_string(session.size()) + "; launch with mpiexec -n K, K >= 2");
  settings_.validate(session.size());
  if (session.finished() || session.broken())
    throw std::logic_error("MpiEvaluator: the workers of this session were stopped already");
  workers_ = settings_.workers == 0 ? session.size() - 1 : settings_.workers;
  session.note_evaluator_created();
}

nlohmann::json MpiEvaluator::describe() const {
  nlohmann::json j = settings_.to_json();
  j["name"] = name();
  j["ranks"] = session_.size();
  j["workers"] = workers_;
  return j;
}

std::size_t MpiEvaluator::candidates_per_message(std::size_t n) const {
  if (n == 0) return 1;
  if (settings_.candidates_per_message > 0) return std::min(n, settings_.candidates_per_message);
  const auto threads = static_cast<std::size_t>(settings_.threads);
  const std::size_t per_worker = kChunksPerWorker * static_cast<std::size_t>(workers_);
  const std::size_t balance = std::max(threads, (n + per_worker - 1) / per_worker);
  std::size_t chunk = threads;  // cost unknown yet: one candidate per thread
  if (seconds_per_candidate_ == 0.0) {
    chunk = balance;
  } else if (seconds_per_candidate_ > 0.0) {
    const double wanted = std::ceil(kTargetChunkSeconds * static_cast<double>(threads) / seconds_per_candidate_);
    chunk = wanted >= static_cast<double>(balance) ? balance : std::max(threads, static_cast<std::size_t>(wanted));
  }
  return std::min(n, chunk);
}

std::vector<double> MpiEvaluator::evaluate(const Task& task, const Population& candidates, std::uint64_t seed,
                                           std::uint64_t generation) {
  if (session_.broken()) throw std::logic_error("MpiEvaluator: the MPI session is broken (a rank was lost)");
  if (session_.finished()) throw std::logic_error("MpiEvaluator: the workers of this session were stopped already");
  int main_thread = 0;
  MPI_Is_thread_main(&main_thread);
  if (!main_thread) throw std::logic_error("MpiEvaluator: evaluate() must be called from the main thread");

  const std::size_t n = candidates.size();
  std::vector<double> fitness(n, 0.0);
  if (n == 0) return fitness;
  std::string description = task.describe().dump();
  if (description != description_) {
    description_ = std::move(description);
    task_serial_ = next_task_serial();
    seconds_per_candidate_ = -1.0;
  }
  const std::size_t chunk = candidates_per_message(n);
  const MPI_Comm comm = session_.communicator();

  std::list<PendingSend> sends;  // buffers live until their send completes
  auto lost = [&](int rank, const std::string& what) {
    session_.mark_broken();
    return MpiWorkerLost(rank, what);
  };
  auto post = [&](int rank, Tag tag, std::vector<char> bytes) {
    sends.push_back({std::move(bytes), MPI_REQUEST_NULL});
    PendingSend& s = sends.back();
    const int rc = MPI_Isend(s.bytes.data(), static_cast<int>(s.bytes.size()), MPI_BYTE, rank, tag, comm, &s.request);
    if (rc != MPI_SUCCESS)
      throw lost(rank, "MPI send to rank " + std::to_string(rank) + " failed: " + mpi_error_text(rc));
  };

  std::vector<WorkerState> workers(static_cast<std::size_t>(workers_));
  std::size_t next = 0;
  auto send_chunk = [&](WorkerState& w) {
    const std::size_t count = std::min(chunk, n - next);
    Writer out;
    out.put(seed);
    out.put(generation);
    out.put(static_cast<std::uint64_t>(next));
    out.put(static_cast<std::uint64_t>(count));
    out.put(static_cast<std::uint64_t>(settings_.threads));
    out.put(task_serial_);
    for (std::size_t i = next; i < next + count; ++i) {
      out.put(static_cast<std::uint64_t>(candidates[i].size()));
      out.put_doubles(candidates[i].data(), static_cast<std::size_t>(candidates[i].size()));
    }
    post(w.rank, kWork, std::move(out.bytes()));
    if (w.outstanding.empty()) w.last_heard = Clock::now();
    w.outstanding.push_back({next, count});
    next += count;
  };

  for (std::size_t k = 0; k < workers.size(); ++k) workers[k].rank = static_cast<int>(k) + 1;
  for (WorkerState& w : workers) {
    if (next >= n) break;
    auto& known = held_tasks(session_.size())[static_cast<std::size_t>(w.rank)];
    if (known != task_serial_) {
      Writer out;
      out.put(task_serial_);
      out.put_text(description_);
      post(w.rank, kTask, std::move(out.bytes()));
      known = task_serial_;
    }
    for (int d = 0; d < kDepth && next < n; ++d) send_chunk(w);
  }

  std::size_t received = 0;
  std::uint64_t failed_index = kNoIndex;
  std::string failed_message, unavailable;
  double total_seconds = 0.0;
  int max_sleep_us = kRankZeroMinSleepMicroseconds;
  if (seconds_per_candidate_ > 0.0) {
    const double chunk_us = seconds_per_candidate_ * 1e6 * static_cast<double>(chunk) / settings_.threads;
    max_sleep_us = static_cast<int>(std::clamp(chunk_us / 8.0, static_cast<double>(kRankZeroMinSleepMicroseconds),
                                               static_cast<double>(kRankZeroMaxSleepMicroseconds)));
  }
  Backoff backoff(max_sleep_us);
  std::vector<char> bytes;
  while (received < n) {
    int flag = 0;
    MPI_Status status;
    int rc = MPI_Iprobe(MPI_ANY_SOURCE, kResult, comm, &flag, &status);
    if (rc != MPI_SUCCESS) throw lost(-1, "MPI probe on rank 0 failed: " + mpi_error_text(rc));
    if (!flag) {
      if (settings_.timeout_seconds > 0.0) {
        const auto now = Clock::now();
        for (const WorkerState& w : workers) {
          if (w.outstanding.empty()) continue;
          const double silent = std::chrono::duration<double>(now - w.last_heard).count();
          if (silent <= settings_.timeout_seconds) continue;
          const Chunk& c = w.outstanding.front();
          throw lost(w.rank, "MPI rank " + std::to_string(w.rank) + " sent no result for " + seconds_text(silent) +
                                 " s (timeout " + seconds_text(settings_.timeout_seconds) +
                                 " s) while holding candidates " + std::to_string(c.first) + ".." +
                                 std::to_string(c.first + c.count - 1) + " of generation " +
                                 std::to_string(generation) + "; it has died or hangs");
        }
      }
      backoff.wait();
      continue;
    }
    backoff.reset();
    int size = 0;
    MPI_Get_count(&status, MPI_BYTE, &size);
    bytes.resize(static_cast<std::size_t>(size));
    rc = MPI_Recv(bytes.data(), size, MPI_BYTE, status.MPI_SOURCE, kResult, comm, MPI_STATUS_IGNORE);
    if (rc != MPI_SUCCESS)
      throw lost(status.MPI_SOURCE,
                 "MPI receive from rank " + std::to_string(status.MPI_SOURCE) + " failed: " + mpi_error_text(rc));
    if (status.MPI_SOURCE < 1 || status.MPI_SOURCE > workers_)
      throw lost(status.MPI_SOURCE,
                 "a result came from MPI rank " + std::to_string(status.MPI_SOURCE) + ", which has no work");
    WorkerState& w = workers[static_cast<std::size_t>(status.MPI_SOURCE - 1)];
    Reader in(bytes);
    const auto first = static_cast<std::size_t>(in.get<std::uint64_t>());
    const auto count = static_cast<std::size_t>(in.get<std::uint64_t>());
    const auto result = in.get<std::uint64_t>();
    const auto failed = in.get<std::uint64_t>();
    const double seconds = in.get<double>();
    if (first + count > n || count == 0)
      throw lost(w.rank, "MPI rank " + std::to_string(w.rank) + " sent a malformed result");
    if (result == kTaskUnavailable) {
      if (unavailable.empty()) unavailable = in.rest();
    } else {
      in.get_doubles(fitness.data() + first, count);
      total_seconds += seconds;
      if (result == kCandidateFailed && failed < failed_index) {
        failed_index = failed;
        failed_message = in.rest();
      }
    }
    received += count;
    std::erase_if(w.outstanding, [&](const Chunk& c) { return c.first == first; });
    w.last_heard = Clock::now();
    if (next < n) send_chunk(w);
  }
  for (PendingSend& s : sends) MPI_Wait(&s.request, MPI_STATUS_IGNORE);

  if (!unavailable.empty()) {
    // Workers that could not build it will not manage with the same description next time either.
    throw ConfigError("task", "'" + task.name() + "'", unavailable);
  }
  if (failed_index != kNoIndex) throw EvaluationError(static_cast<std::size_t>(failed_index), failed_message);
  seconds_per_candidate_ = total_seconds / static_cast<double>(n);
  return fitness;
}

int serve_evaluations(MpiSession& session, const TaskBuilder& build, const UnitRunner& run_unit) {
  if (session.rank() == 0) throw std::logic_error("serve_evaluations: rank 0 runs the program; the others serve");
  const MPI_Comm comm = session.communicator();
  const int rank = session.rank();
  auto fail = [&](const std::string& what, int rc) {
    std::fprintf(stderr, "compctl: MPI rank %d: %s failed: %s\n", rank, what.c_str(), mpi_error_text(rc).c_str());
    session.mark_broken();
    return 1;
  };
  WorkerTask current;
  Backoff backoff(kWorkerMaxSleepMicroseconds);
  std::vector<char> bytes;
  for (;;) {
    int flag = 0;
    MPI_Status status;
    int rc = MPI_Iprobe(0, MPI_ANY_TAG, comm, &flag, &status);
    if (rc != MPI_SUCCESS) return fail("MPI probe", rc);
    if (!flag) {
      backoff.wait();
      continue;
    }
    backoff.reset();
    int size = 0;
    MPI_Get_count(&status, MPI_BYTE, &size);
    bytes.resize(static_cast<std::size_t>(size));
    rc = MPI_Recv(bytes.data(), size, MPI_BYTE, 0, status.MPI_TAG, comm, MPI_STATUS_IGNORE);
    if (rc != MPI_SUCCESS) return fail("MPI receive", rc);
    try {
      switch (status.MPI_TAG) {
        case kStop: {
          int code = 1;
          if (bytes.size() == sizeof code) std::memcpy(&code, bytes.data(), sizeof code);
          session.mark_finished();
          return code;
        }
        case kTask:
          rebuild(current, bytes, build);
          break;
        case kWork: {
          std::vector<char> reply = evaluate_chunk(current, bytes, rank);
          rc = MPI_Send(reply.data(), static_cast<int>(reply.size()), MPI_BYTE, 0, kResult, comm);
          if (rc != MPI_SUCCESS) return fail("MPI send", rc);
          break;
        }
        case kUnit: {
          std::vector<char> reply = run_unit_message(bytes, run_unit, rank);
          rc = MPI_Send(reply.data(), static_cast<int>(reply.size()), MPI_BYTE, 0, kUnitResult, comm);
          if (rc != MPI_SUCCESS) return fail("MPI send", rc);
          break;
        }
        default:
          throw std::runtime_error("unexpected message tag " + std::to_string(status.MPI_TAG) + " from rank 0");
      }
    } catch (const std::exception& e) {
      // Only a protocol fault or exhausted memory gets here; task errors travel back to rank 0 as results.
      std::fprintf(stderr, "compctl: MPI rank %d: %s\n", rank, e.what());
      session.mark_broken();
      return 1;
    }
  }
}

void stop_evaluation_workers(MpiSession& session, int exit_code) {
  if (session.rank() != 0) throw std::logic_error("stop_evaluation_workers: only rank 0 stops the workers");
  if (session.finished() || session.broken()) return;
  for (int rank = 1; rank < session.size(); ++rank) {
    const int rc =
        MPI_Send(&exit_code, static_cast<int>(sizeof exit_code), MPI_BYTE, rank, kStop, session.communicator());
    if (rc != MPI_SUCCESS) {
      std::fprintf(stderr, "compctl: cannot stop MPI rank %d: %s\n", rank, mpi_error_text(rc).c_str());
      session.mark_broken(exit_code);
      return;
    }
  }
  session.mark_finished();
}

}  // namespace compctl
