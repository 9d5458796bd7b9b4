#pragma once
/// CMA-ES after Hansen's tutorial and pycma: active and separable variants, IPOP / BIPOP restarts, box bounds,
/// pycma's stop criteria. Design: docs/cmaes.md.
#include <compctl/core/optimizer.hpp>
#include <cstdint>
#include <deque>
#include <string>
#include <vector>

#include <compctl/core/optimizer_registry.hpp>
#include "cmaes_parameters.hpp"
#include "detail/box_transform.hpp"

namespace compctl {

/// The learning rates and weights of one run; they depend on n, lambda, mu and the variant only.
struct CmaesStrategy {
  int lambda = 0;
  int mu = 0;
  Eigen::VectorXd weights;  ///< per rank: mu positive summing to 1, then zero or (active) negative
  double mueff = 0.0;
  double cc = 0.0, cs = 0.0, damps = 0.0, c1 = 0.0, cmu = 0.0;
  double chi_n = 0.0;      ///< E||N(0, I)||
  double eigen_gap = 0.0;  ///< generations between eigendecompositions (lazy update)

  /// Throws std::invalid_argument unless 1 <= mu <= lambda and n >= 1.
  static CmaesStrategy make(Eigen::Index n, int lambda, int mu, bool active, bool separable);
};

class Cmaes final : public Optimizer {
 public:
  /// name is the registry name it answers to (the variant). Throws ConfigError "<name>.<field>" for bad
  /// parameters and for an invalid space.
  Cmaes(SearchSpace space, CmaesParameters parameters, std::uint64_t seed, std::string name = "cma-es");

  std::string name() const override { return name_; }
  /// The resolved parameters (popsize, mu, sigma0, tolstagnation filled in) of the first run.
  nlohmann::json parameters() const override { return parameters_.to_json(); }

  /// lambda of the current run.
  int population_size() const { return strategy_.lambda; }
  /// Restarts begun so far (every kind, small BIPOP runs included).
  int restarts() const { return stop_reason() == StopReason::none ? run_index_ : run_index_ - 1; }
  /// Runs of the BIPOP small regime begun so far.
  int small_runs() const { return small_runs_; }
  /// Generations of the current run.
  std::uint64_t run_generation() const { return generation_; }
  double sigma() const { return sigma_; }
  /// The mean of the search distribution, as a point of the search space.
  Genotype mean() const { return transform_.to_box(mean_); }
  /// Condition number of the covariance matrix at the last eigendecomposition.
  double condition() const;
  /// The criterion that ended the last finished run (none before the first restart or stop).
  StopReason last_run_stop() const { return last_run_stop_; }

 protected:
  Population do_ask() override;
  /// Throws std::invalid_argument unless candidates are those of the last ask(), in order.
  void do_tell(const Population& candidates, const std::vector<double>& fitness) override;
  nlohmann::json do_save_state() const override;
  void do_load_state(const nlohmann::json& state) override;

 private:
  enum class Regime { first, small, large };

  void start_run(int lambda, int mu, double sigma, std::uint64_t max_generations);
  void update_eigensystem();
  /// y_ and asked_ from z_ and the current distribution.
  void realize_candidates();
  StopReason check_stop(const std::vector<double>& sorted_fitness);
  void end_run(StopReason reason);
  int mu_for(int lambda) const;

  std::string name_;
  CmaesParameters parameters_;  // resolved
  BoxTransform transform_;
  Eigen::Index n_;

  // The current run.
  CmaesStrategy strategy_;
  Eigen::VectorXd mean_;  // genotype (before the box transform)
  double sigma_ = 0.0;
  Eigen::MatrixXd c_;   // full: n x n; separable: n x 1 holding the diagonal
  Eigen::MatrixXd b_;   // eigenvectors (full only)
  Eigen::VectorXd d_;   // square roots of the eigenvalues (separable: of the diagonal)
  Eigen::MatrixXd bd_;  // b_ * diag(d_), the sampling transform (full only)
  Eigen::VectorXd pc_, ps_;
  std::uint64_t generation_ = 0;
  std::uint64_t eigen_generation_ = 0;
  std::uint64_t run_evaluations_ = 0;
  std::uint64_t max_generations_ = 0;  // 0: none; BIPOP's small runs get a budget
  std::deque<double> best_history_;    // best f of recent generations (tolfun)
  std::deque<double> stagnation_best_, stagnation_median_;
  int flat_count_ = 0;
  bool degenerate_ = false;  // C lost positive definiteness (or its decomposition failed)

  // Restarts.
  int run_index_ = 0;   // runs finished so far
  int small_runs_ = 0;  // of them BIPOP small-regime ones
  Regime regime_ = Regime::first;
  std::uint64_t small_budget_ = 0, large_budget_ = 0;  // evaluations spent per BIPOP regime
  StopReason last_run_stop_ = StopReason::none;

  // The last ask(): standard normal samples (n x lambda), their steps y = BD z and the candidates.
  bool pending_ = false;
  Eigen::MatrixXd z_, y_;
  Population asked_;
};

/// The registry entries: cma-es, cma-es-plain, bipop-cma-es, sep-cma-es.
std::vector<OptimizerInfo> cmaes_infos();

}  // namespace compctl
