#pragma once
/// NloptRun: one nlopt_optimize() call turned into a sequence of points. NLopt has no ask/tell: it calls an
/// objective callback one point at a time from inside nlopt_optimize(). NloptRun runs that call as a
/// coroutine on a stack of its own, on the caller's thread: the callback publishes its point and switches
/// back to the caller, and answer() switches in again with the fitness, so the caller sees NLopt as "here is
/// the point I want next" / "here is its value", at the cost of two context switches per point. NLopt's
/// thread-local random state is swapped in and out with the coroutine, so every run has its own, seeded
/// once, however runs interleave on a thread (docs: nlopt_run.cpp).
#include <compctl/core/genotype.hpp>
#include <cstdint>
#include <exception>
#include <memory>
#include <string>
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
  /// Starts nlopt_optimize() and runs it until it asks for its first point or returns. Throws ConfigError
  /// when NLopt rejects a setting (unknown algorithm, bad step), std::system_error when the coroutine's
  /// stack cannot be mapped; rethrows what the run caught.
  explicit NloptRun(const NloptRunSettings& settings);
  /// Ends the run if it is still going: the waiting callback calls nlopt_force_stop() and returns at once,
  /// as does every later callback, until nlopt_optimize() returns. Takes nothing but NLopt's own bookkeeping.
  ~NloptRun();
  NloptRun(const NloptRun&) = delete;
  NloptRun& operator=(const NloptRun&) = delete;

  /// True once nlopt_optimize() has returned.
  bool finished() const { return finished_; }
  /// The point NLopt waits to have evaluated; meaningful while !finished().
  const Genotype& point() const { return point_; }
  /// Gives NLopt the fitness of point() and runs it until it asks for the next point or returns. Throws
  /// std::logic_error after the run finished; rethrows an exception the run caught (it is then finished).
  void answer(double fitness);

  /// NLopt's result code (an nlopt_result), once finished().
  int result() const { return result_; }
  /// "XTOL_REACHED", "ROUNDOFF_LIMITED", ..., once finished().
  std::string result_name() const;
  /// NLopt's own error message (nlopt_get_errmsg), often empty.
  const std::string& message() const { return message_; }

 private:
  struct Coroutine;  // the stack, both contexts, NLopt's thread-local state, sanitizer bookkeeping

  static void entry(NloptRun* self) noexcept;
  static double objective(unsigned n, const double* x, double* gradient, void* self) noexcept;
  double on_point(unsigned n, const double* x) noexcept;
  double give_up() noexcept;
  void work() noexcept;
  void resume();
  void yield(bool last) noexcept;
  void shut_down() noexcept;

  std::unique_ptr<nlopt_opt_s, void (*)(nlopt_opt_s*)> opt_;
  std::uint64_t seed_;
  std::vector<double> x_;  // nlopt_optimize's x
  std::unique_ptr<Coroutine> coroutine_;

  bool abandon_ = false;   // the destructor wants NLopt to stop
  bool returned_ = false;  // nlopt_optimize() has returned (the coroutine will not run again)
  double reply_ = 0.0;
  double last_reply_ = 0.0;
  std::uint64_t callbacks_ = 0;
  std::exception_ptr error_;

  bool finished_ = false;
  Genotype point_;
  int result_ = 0;
  std::string message_;
};

}  // namespace compctl
