#pragma once
/// NloptRun: one nlopt_optimize() call on a stack of its own (a Fiber), turned into a sequence of points ("here is
/// the point I want next" / "here is its value"), one in flight at a time. Why and how: docs/nlopt.md.
#include <compctl/core/genotype.hpp>
#include <cstdint>
#include <exception>
#include <memory>
#include <string>
#include <vector>

#include "fiber.hpp"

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
  std::uint64_t seed = 0;   ///< given to nlopt_srand() as the run starts
};

/// Not thread-safe, but not tied to a thread either: any thread may call it, one at a time (NLopt's
/// thread-local state travels with the run).
class NloptRun {
 public:
  /// Starts nlopt_optimize() and runs it until it asks for its first point or returns. Throws ConfigError
  /// when NLopt rejects a setting (unknown algorithm, bad step), std::system_error when the stack cannot be
  /// mapped; rethrows what the run caught.
  explicit NloptRun(const NloptRunSettings& settings);
  /// Ends the run if it is still going: the suspended callback returns at once after nlopt_force_stop(), as
  /// does every later one, until nlopt_optimize() returns; then the stack is freed. Waits for nothing but
  /// NLopt's own bookkeeping between two callbacks.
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
  static double objective(unsigned n, const double* x, double* gradient, void* self) noexcept;
  double on_point(unsigned n, const double* x) noexcept;
  double give_up() noexcept;
  void work() noexcept;
  void step();

  // Only one side runs at a time (the fiber or its caller), so nothing here needs a lock.
  std::unique_ptr<nlopt_opt_s, void (*)(nlopt_opt_s*)> opt_;
  std::uint64_t seed_;
  std::vector<double> x_;                     // nlopt_optimize's x
  std::vector<unsigned char> thread_locals_;  // this run's copy of NLopt's thread-local block (docs/nlopt.md)
  Genotype point_;                            // set by the callback
  double reply_ = 0.0;                        // set by answer()
  bool abandon_ = false;                      // set by the destructor
  std::uint64_t callbacks_ = 0;
  double last_reply_ = 0.0;
  bool finished_ = false;
  int result_ = 0;
  std::string message_;
  std::exception_ptr error_;  // caught inside the run, rethrown by the caller's side
  Fiber fiber_;               // last: runs work(), which uses everything above
};

}  // namespace compctl
