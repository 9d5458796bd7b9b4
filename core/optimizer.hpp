#pragma once
/// Optimizer: the ask/tell interface every optimiser implements, and the bookkeeping they share (best so
/// far, evaluation count, non-finite fitness handling, saving and loading the whole state).
#include <cstdint>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "genotype.hpp"
#include "rng.hpp"
#include "search_space.hpp"
#include "stop_reason.hpp"

namespace compctl {

/// The best candidate told so far. fitness is +inf (and x empty) before the first finite fitness.
struct Best {
  Genotype x;
  double fitness = std::numeric_limits<double>::infinity();
};

/// The fitness a NaN or infinite evaluation is replaced by before an optimiser sees it: the worst finite
/// value, so it ranks last without turning sums, ranges or medians inside the optimiser into NaN.
inline constexpr double kWorstFitness = std::numeric_limits<double>::max();

class Optimizer {
 public:
  /// Throws ConfigError when the space is invalid.
  Optimizer(SearchSpace space, std::uint64_t seed);
  virtual ~Optimizer() = default;
  Optimizer(const Optimizer&) = delete;
  Optimizer& operator=(const Optimizer&) = delete;

  /// The registry name ("cma-es", "nlopt:LN_SBPLX").
  virtual std::string name() const = 0;
  /// The resolved parameters, defaults filled in, as written next to every result.
  virtual nlohmann::json parameters() const = 0;

  /// The next candidates to evaluate. Throws std::logic_error once the optimiser has stopped.
  Population ask();
  /// Their fitnesses, in the order asked. NaN and infinities count as the worst (kWorstFitness) and are
  /// counted in non_finite_count(). Throws std::invalid_argument when sizes or dimensions differ.
  void tell(const Population& candidates, const std::vector<double>& fitness);

  /// none while the optimiser wants to go on; its own reason once it has stopped (restarts used up,
  /// converged). Budgets are the run loop's business, not this.
  StopReason stop_reason() const { return stop_reason_; }
  const Best& best() const { return best_; }
  std::uint64_t evaluations() const { return evaluations_; }
  std::uint64_t non_finite_count() const { return non_finite_; }
  const SearchSpace& space() const { return space_; }
  std::uint64_t seed() const { return seed_; }

  /// The whole state as JSON: with the same parameters, load_state() of it continues bit for bit.
  nlohmann::json save_state() const;
  /// Throws StateError when the state belongs to another optimiser or dimension, or is malformed.
  void load_state(const nlohmann::json& state);

 protected:
  virtual Population do_ask() = 0;
  /// Fitnesses are finite here.
  virtual void do_tell(const Population& candidates, const std::vector<double>& fitness) = 0;
  virtual nlohmann::json do_save_state() const = 0;
  virtual void do_load_state(const nlohmann::json& state) = 0;

  void stop(StopReason reason) { stop_reason_ = reason; }
  Rng& rng() { return rng_; }
  /// A uniform sample of the initial region.
  Genotype sample_initial_region();

 private:
  SearchSpace space_;
  std::uint64_t seed_;
  Rng rng_;
  Best best_;
  std::uint64_t evaluations_ = 0;
  std::uint64_t non_finite_ = 0;
  StopReason stop_reason_ = StopReason::none;
};

}  // namespace compctl
