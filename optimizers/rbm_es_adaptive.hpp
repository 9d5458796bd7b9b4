#pragma once
/// RBM-ES with an adapted frame ("rbm-es-adaptive"): the RBM-ES meta-model lives in a frame x = m + sigma * d .* z
/// whose mean, step size and per-coordinate scales adapt CMA-ES-style. Design and reasons: docs/rbm-es-adaptive.md.
#include <compctl/core/optimizer.hpp>
#include <string>

#include <compctl/core/optimizer_registry.hpp>
#include "gaussian_bernoulli_rbm.hpp"

namespace compctl {

/// Settings of rbm-es-adaptive (JSON field names as the members); 0 for a rate or size means its formula.
struct RbmEsAdaptiveParameters {
  int offspring = 0;            ///< lambda; 0: CMA-ES's 4 + floor(3 ln D)
  int parents = 0;              ///< mu, selected and log-weighted; 0: offspring / 2
  int hidden = 10;              ///< hidden units (the paper's)
  int gibbs_steps = 6;          ///< Gibbs sweeps per offspring (the paper's g)
  double model_variance = 1.0;  ///< the RBM's visible variance in frame units (the frame's unit of length)
  double initial_scale = 0.28867513459481287;  ///< sigma0 * d0_i / width_i of the initial region: 1/sqrt(12), its SD
  double mean_rate = 1.0;          ///< c_m: m <- m + c_m * (weighted mean of the selected - m) (CEM smoothing)
  double step_path_rate = 0.0;     ///< c_sigma of the step-size path; 0: CMA-ES's (mu_eff + 2) / (D + mu_eff + 5)
  double step_damping = 0.0;       ///< d_sigma; 0: CMA-ES's 1 + 2 max(0, sqrt((mu_eff - 1) / (D + 1)) - 1) + c_sigma
  double scale_rate = -1.0;        ///< c_d of the per-coordinate scales; -1: sep-CMA-ES's rank-mu rate; 0: shared only
  double momentum = 0.8;           ///< of the CD updates (the paper's 0.7 .. 0.9)
  double learning_rate = 0.0;      ///< CD rate in frame units; 0: (1 - momentum) * c_sigma (model memory = path memory)
  int cd_updates = 1;              ///< CD-1 updates per generation on the selected parents (0: no learning)
  bool recentre = true;            ///< after CD, shift c so the model's mean reconstruction of the parents is theirs
  double weight_decay = 1.0;       ///< L2 on W (CD units): W forgets in 1 / c_sigma generations, the path's memory
  double max_gradient_norm = 0.0;  ///< 0: off
  double weight_init_sd = 0.01;    ///< W ~ N(0, weight_init_sd^2)
  double max_scale = 0.0;          ///< > 0: sigma * d_i capped at max_scale * its start (0: no cap, the default)
  double min_step = 1e-12;         ///< stop (tolx) when sigma * max d falls below min_step * the initial sigma * max d

  /// Throws ConfigError naming "rbm-es-adaptive.<field>" and the value.
  void validate(const std::string& owner) const;
  static RbmEsAdaptiveParameters from_json(const std::string& owner, const nlohmann::json& overrides);
  nlohmann::json to_json() const;
};

class RbmEsAdaptive final : public Optimizer {
 public:
  /// Throws ConfigError for invalid parameters or space.
  RbmEsAdaptive(SearchSpace space, RbmEsAdaptiveParameters parameters, std::uint64_t seed);

  std::string name() const override { return "rbm-es-adaptive"; }
  nlohmann::json parameters() const override;

  /// The meta-model, in frame coordinates z = (x - m) / (sigma d).
  const GaussianBernoulliRbm& rbm() const { return rbm_; }
  const Eigen::VectorXd& mean() const { return mean_; }      ///< m, genotype units
  double sigma() const { return sigma_; }                    ///< the global step size
  const Eigen::VectorXd& scales() const { return scales_; }  ///< d, per coordinate (genotype units)
  /// Mean over parents and hidden units of 2 min(p, 1 - p), p = p(h | parent): 0 saturated, 1 undecided.
  double hidden_activity() const { return hidden_activity_; }
  std::uint64_t generation() const { return generation_; }  ///< generations told so far
  int offspring_count() const { return lambda_; }           ///< lambda after its formula
  int parent_count() const { return mu_; }                  ///< mu after its formula

 protected:
  Population do_ask() override;
  /// May throw RbmNumericalError (message prefixed with the generation) when the RBM diverges.
  void do_tell(const Population& candidates, const std::vector<double>& fitness) override;
  nlohmann::json do_save_state() const override;
  void do_load_state(const nlohmann::json& state) override;

 private:
  Eigen::VectorXd to_frame(const Genotype& x) const;

  RbmEsAdaptiveParameters parameters_;
  int lambda_, mu_;
  Eigen::VectorXd weights_;  // recombination weights, size mu, sum 1
  double mu_eff_, path_rate_, damping_, scale_rate_, learning_rate_, chi_d_;
  GaussianBernoulliRbm rbm_;
  Eigen::VectorXd mean_, scales_, path_, max_steps_;
  double sigma_ = 1.0, initial_step_ = 1.0, hidden_activity_ = 0.0;
  Eigen::MatrixXd parents_;  // selected parents of the last generation, frame coordinates, rows
  Eigen::MatrixXd noise_;    // the Gaussian part of the last visible step of each asked offspring, rows
  Eigen::MatrixXd asked_;    // the asked offspring (genotypes, rows), to match the candidates told
  std::uint64_t generation_ = 0;
};

/// "rbm-es-adaptive".
OptimizerInfo rbm_es_adaptive_info();

}  // namespace compctl
