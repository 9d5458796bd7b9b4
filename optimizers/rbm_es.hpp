#pragma once
/// RBM-ES (Makukhin, PKAW 2014): a comma ES whose offspring are sampled from a Gaussian-Bernoulli RBM trained
/// on each generation's parents; "rbm-es" and "rbm-es-scaled". Design: docs/rbm-es.md.
#include <compctl/core/optimizer.hpp>
#include <optional>
#include <string>
#include <variant>

#include <compctl/core/optimizer_registry.hpp>
#include "gaussian_bernoulli_rbm.hpp"

namespace compctl {

/// Which coordinates the RBM works in.
enum class RbmEsVariant {
  paper,   ///< "rbm-es": the genotype itself
  scaled,  ///< "rbm-es-scaled": the initial region mapped affinely to [-1, 1]^D
};

/// Settings of RBM-ES (JSON field names as the members). Defaults: the paper's published values where it
/// gives one, else the choices of docs/rbm-es.md: chain start at a random parent, one CD-1
/// update per generation, T0 = width^2 / 12, W ~ N(0, 0.01^2), c at the centre, clipped samples, H = 10.
struct RbmEsParameters {
  int parents = 3;                ///< selected per generation (the paper's lambda)
  int offspring = 9;              ///< generated per generation (the paper's mu), >= parents
  int hidden = 10;                ///< hidden units (the paper's 2-D demonstration)
  int gibbs_steps = 6;            ///< Gibbs sweeps per offspring (paper: g = 6)
  double variance = 0.4;          ///< fixed visible variance sigma2 (paper)
  double learning_rate = 0.0005;  ///< paper; applied to <v h>_data - <v h>_model
  double momentum = 0.8;          ///< paper: 0.7 .. 0.9
  double noise_decay = 0.99;      ///< T <- noise_decay * T per generation (paper: eps)
  /// T0 for every coordinate (model coordinates); unset: width^2 / 12 of the initial region per coordinate.
  std::optional<double> initial_noise = std::nullopt;
  double weight_init_sd = 0.01;  ///< W ~ N(0, weight_init_sd^2)
  /// Where offspring k's chain starts: "random-parent" (uniform among the selected) | "cyclic-parent"
  /// (parent k mod parents).
  std::string chain_start = "random-parent";
  int cd_updates = 1;                        ///< CD updates per generation on the selected parents (0: no learning)
  int cd_steps = 1;                          ///< k of CD-k
  std::string visible_bias_init = "centre";  ///< "centre" of the initial region | "zero"
  std::string bounds = "clip";               ///< offspring outside finite hard bounds: "clip" | "reflect"
  double weight_decay = 0.0;                 ///< L2 on W, in the units of the paper's gradient
  double max_gradient_norm = 0.0;            ///< 0: off; clips the paper's gradient
  /// The RBM's scalar type: "double" | "float" (twice the matrix-product rate, samplers of its own; results
  /// differ from double's). Everything outside the RBM (offspring, noise, parents) stays double.
  RbmPrecision precision = RbmPrecision::double_precision;

  /// Throws ConfigError naming "<owner>.<field>" and the value.
  void validate(const std::string& owner) const;
  static RbmEsParameters from_json(const std::string& owner, const nlohmann::json& overrides);
  /// Every field but precision when it is "double" (the default; see to_json() in rbm_es.cpp).
  nlohmann::json to_json() const;
};

class RbmEs final : public Optimizer {
 public:
  /// Throws ConfigError for invalid parameters or space.
  RbmEs(SearchSpace space, RbmEsParameters parameters, std::uint64_t seed, RbmEsVariant variant = RbmEsVariant::paper);

  std::string name() const override;
  nlohmann::json parameters() const override { return parameters_.to_json(); }

  /// The meta-model, in model coordinates (the genotype, or the scaled initial region): the double one, or
  /// the float one with precision "float".
  const std::variant<GaussianBernoulliRbm, GaussianBernoulliRbmFloat>& model() const { return rbm_; }
  /// The double meta-model; throws std::logic_error with precision "float".
  const GaussianBernoulliRbm& rbm() const;
  /// The exploration noise variance T per coordinate (model coordinates), as the next offspring will use it.
  const Eigen::VectorXd& noise() const { return noise_; }
  /// Generations told so far.
  std::uint64_t generation() const { return generation_; }

 protected:
  Population do_ask() override;
  /// May throw RbmNumericalError (message prefixed with the generation) when the RBM diverges.
  void do_tell(const Population& candidates, const std::vector<double>& fitness) override;
  nlohmann::json do_save_state() const override;
  void do_load_state(const nlohmann::json& state) override;

 private:
  Eigen::VectorXd to_model(const Genotype& x) const;
  Genotype from_model(const Eigen::VectorXd& y) const;
  Genotype into_bounds(Genotype x) const;

  RbmEsParameters parameters_;
  RbmEsVariant variant_;
  Eigen::VectorXd centre_, half_width_;  // of the initial region (model mapping of the scaled variant)
  std::variant<GaussianBernoulliRbm, GaussianBernoulliRbmFloat> rbm_;
  Eigen::VectorXd noise_;
  Eigen::MatrixXd parents_;     // selected parents of the last generation told, model coordinates, rows
  Eigen::MatrixXd population_;  // the last generation told (genotypes, rows) and its fitness
  Eigen::VectorXd fitness_;
  std::uint64_t generation_ = 0;
};

/// "rbm-es" and "rbm-es-scaled".
OptimizerInfo rbm_es_info();
OptimizerInfo rbm_es_scaled_info();

}  // namespace compctl
