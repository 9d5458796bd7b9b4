#pragma once
/// NloptRun: one nlopt_optimize() call on a worker thread, turned into a sequence of points ("here is the point I
/// want next" / "here is its value"), one in flight at a time. Why and how: docs/nlopt.md.
#include <compctl/core/genotype.hpp>
#include <condition_variable>
#include <cstdint>
#include <exception>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

struct nlopt_opt_s;  // NLopt's opaque object; nlopt.h stays out of our headers (NLopt links PRIVATE)

namespace compctl {

/// Everything nlopt_optimize() needs. Vectors have the problem's dimension.
struct NloptRunSettings {
  std::string algorithm;        ///< NLopt's name without the prefix: "LN_BOBYQA"
  std::string local_algorithm;  ///< the local optimiser of MLSL ("LN_BOBYQA"); ignored by other algorithms
  Eigen::VectorXd lower;        ///< bounds given to NLopt (may be infinite for local algorithms)
  Eigen::VectorXd upper;
  Eigen::VectorXd start;         ///< x0, inside [lower, upper]
  Eigen::VectorXd initial_step;  ///< nlopt_set_initial_step, > 0
  double xtol_rel = 0.0;
  double xtol_abs = 0.0;
  double ftol_rel = 0.0;
  double ftol_abs = 0.0;
  int maxeval = 0;          ///< 0: no limit of NLopt's own
  unsigned population = 0;  ///< 0: NLopt's default
  std::uint64_t seed = 0;   ///< given to nlopt_srand() on the worker thread
};

class NloptRun {
 public:
  /// Starts nlopt_optimize() on a worker thread and waits until it asks for its first point or returns.
  /// Throws ConfigError when NLopt rejects a setting (unknown algorithm, bad step), std::system_error when
  /// the thread cannot start; rethrows what the worker caught.
  explicit NloptRun(const NloptRunSettings& settings);
  /// Ends the run if it is still going: the blocked callback wakes, calls nlopt_force_stop() on the worker
  /// thread and returns at once, as does every later callback, until nlopt_optimize() returns; then joins.
  /// Waits for nothing but NLopt's own bookkeeping between two callbacks.
  ~NloptRun();
  NloptRun(const NloptRun&) = delete;
  NloptRun& operator=(const NloptRun&) = delete;

  /// True once nlopt_optimize() has returned (the worker is joined by then).
  bool finished() const { return finished_; }
  /// The point NLopt waits to have evaluated; meaningful while !finished().
  const Genotype& point() const { return point_; }
  /// Gives NLopt the fitness of point() and waits until it asks for the next point or returns. Throws
  /// std::logic_error after the run finished; rethrows an exception the worker caught (the run is then
  /// finished).
  void answer(double fitness);

  /// NLopt's result code (an nlopt_result), once finished().
  int result() const { return result_; }
  /// "XTOL_REACHED", "ROUNDOFF_LIMITED", ..., once finished().
  std::string result_name() const;
  /// NLopt's own error message (nlopt_get_errmsg), often empty.
  const std::string& message() const { return message_; }

 private:
  enum class Phase { running, asking, answered, finished };

  static double objective(unsigned n, const double* x, double* gradient, void* self) noexcept;
  double on_point(unsigned n, const double* x) noexcept;
  double give_up() noexcept;
  void work() noexcept;
  void await();
  void shut_down() noexcept;

  // The nlopt_opt is touched by this thread before the worker starts and after it is joined, and by the
  // worker in between; never by both at once.
  std::unique_ptr<nlopt_opt_s, void (*)(nlopt_opt_s*)> opt_;
  std::uint64_t seed_;
  std::vector<double> x_;  // nlopt_optimize's x, the worker's

  // Shared between the two threads, guarded by mutex_.
  std::mutex mutex_;
  std::condition_variable changed_;
  Phase phase_ = Phase::running;
  bool abandon_ = false;
  Genotype request_;
  double reply_ = 0.0;
  int shared_result_ = 0;
  std::string shared_message_;
  std::exception_ptr shared_error_;

  // The worker's alone.
  std::exception_ptr worker_error_;
  std::uint64_t callbacks_ = 0;
  double last_reply_ = 0.0;

  // The caller's alone, copied from the shared state by await().
  bool finished_ = false;
  Genotype point_;
  int result_ = 0;
  std::string message_;

  std::thread worker_;  // last: started once everything above exists
};

}  // namespace compctl
