#pragma once
/// GaussianBernoulliRbm (double) and GaussianBernoulliRbmFloat: Gaussian visible and binary hidden units, CD
/// training, batched Gibbs sampling, exact log-likelihoods for small hidden layers; RBM-ES's meta-model.
/// Energy and formulas: docs/rbm-es.md.
#include <Eigen/Core>
#include <compctl/core/rng.hpp>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>

namespace compctl {

/// The scalar type an RBM-ES meta-model computes in: "double" (the default) or "float" (about twice the
/// matrix-product rate, samplers of its own; docs/rbm-es.md).
enum class RbmPrecision {
  double_precision,  ///< "double": BasicGaussianBernoulliRbm<double>
  single_precision,  ///< "float": BasicGaussianBernoulliRbm<float>
};

/// Whether the hidden bias is divided by the visible variance in p(h | v) (docs/rbm-es.md).
enum class HiddenBiasConvention {
  plain,          ///< kappa = 1: the usual Gaussian-Bernoulli RBM
  over_variance,  ///< kappa = s^2 (shared variance only): the RBM-ES form sigmoid((b + v.W) / s^2)
};

/// The shape and parametrisation of a GaussianBernoulliRbm (JSON field names in brackets).
struct GaussianBernoulliRbmConfig {
  int visible = 1;                 ///< D [visible]
  int hidden = 1;                  ///< H [hidden]
  bool per_unit_variance = false;  ///< one variance per visible unit instead of one shared [per_unit_variance]
  double variance = 1.0;           ///< initial (or fixed) variance of every visible unit [variance]
  bool learn_variance = false;     ///< train log s^2 by CD as well [learn_variance]
  double min_variance = 1e-6;      ///< learned variances are clipped into [min_variance, max_variance]
  double max_variance = 1e6;
  HiddenBiasConvention hidden_bias = HiddenBiasConvention::plain;  ///< [hidden_bias]: "plain" | "over-variance"

  /// Throws ConfigError naming "gaussian-bernoulli-rbm.<field>" and the value.
  void validate() const;
  /// Missing fields take the defaults above. Throws ConfigError on unknown, ill-typed or invalid fields.
  static GaussianBernoulliRbmConfig from_json(const nlohmann::json& j);
  nlohmann::json to_json() const;
};

/// One contrastive-divergence update's settings. The update is
///   g = gradient_scale * (CD-k estimate of d log-likelihood / d theta, averaged over the batch)
///       - weight_decay * W (weights only),
///   g <- g * max_gradient_norm / |g|   when max_gradient_norm > 0 and |g| (over all parameters) exceeds it,
///   velocity <- momentum * velocity + learning_rate * g,   theta <- theta + velocity.
struct CdSettings {
  int steps = 1;  ///< k of CD-k
  double learning_rate = 1e-3;
  double momentum = 0.0;           ///< in [0, 1)
  double weight_decay = 0.0;       ///< L2 penalty on W, >= 0
  double max_gradient_norm = 0.0;  ///< 0: no clipping
  double gradient_scale = 1.0;     ///< > 0; RBM-ES sets s^2 so that g is its <v h>_data - <v h>_model
  bool sample_visible = true;      ///< negative phase uses sampled visibles (false: their means)

  /// Throws ConfigError naming "cd.<field>" and the value.
  void validate() const;
};

/// The exact moments of the model's joint distribution (from enumerating the 2^H hidden states).
struct RbmExactMoments {
  Eigen::VectorXd visible_mean;           ///< E[v]
  Eigen::MatrixXd visible_second_moment;  ///< E[v v^T]
  Eigen::VectorXd hidden_mean;            ///< E[h]
};

/// A parameter became (or would become) NaN or infinite. The message names the CD update (counted from 1
/// over the RBM's life), the parameter and the first bad entry; the RBM keeps its values from before that
/// update.
class RbmNumericalError : public std::runtime_error {
 public:
  RbmNumericalError(const std::string& message, std::uint64_t update, std::string parameter)
      : std::runtime_error(message), update_(update), parameter_(std::move(parameter)) {}
  std::uint64_t update() const { return update_; }
  /// "W", "b", "c", "log_variance", or "gradient of W" etc.
  const std::string& parameter() const { return parameter_; }

 private:
  std::uint64_t update_;
  std::string parameter_;
};

/// Parameters, caches and samplers in Scalar (double or float; the two are compiled, nothing else is). The
/// exact quantities (free energy, log Z, likelihoods, moments) are computed in double from the parameters
/// whatever Scalar is.
template <typename Scalar>
class BasicGaussianBernoulliRbm {
 public:
  using Matrix = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>;
  using Vector = Eigen::Matrix<Scalar, Eigen::Dynamic, 1>;
  using RowVector = Eigen::Matrix<Scalar, 1, Eigen::Dynamic>;

  /// The largest hidden layer for which log_partition(), log_likelihood() and exact_moments() enumerate.
  static constexpr int kMaxExactHidden = 20;

  /// All weights and biases zero, variances config.variance. Throws ConfigError on an invalid config.
  explicit BasicGaussianBernoulliRbm(GaussianBernoulliRbmConfig config);

  const GaussianBernoulliRbmConfig& config() const { return config_; }
  int visible() const { return config_.visible; }
  int hidden() const { return config_.hidden; }

  /// W ~ N(0, weight_sd^2), biases zero, velocities zero.
  void initialize(Rng& rng, double weight_sd);

  const Matrix& weights() const { return w_; }  ///< D x H
  const Vector& hidden_bias() const { return b_; }
  const Vector& visible_bias() const { return c_; }
  /// s_i^2 for every visible unit (size D, whether shared or not).
  const Vector& variance() const { return var_; }
  /// CD updates applied so far.
  std::uint64_t updates() const { return updates_; }

  /// Setters throw ConfigError when the size is wrong or a value is not finite (variances: not > 0).
  void set_weights(const Matrix& w);
  void set_hidden_bias(const Vector& b);
  void set_visible_bias(const Vector& c);
  /// Size 1 for a shared variance, size D for per-unit variances.
  void set_variance(const Vector& variance);
  /// Sets every momentum velocity to zero.
  void reset_velocities();

  // ---- conditionals and sampling. v: B x D, h: B x H, one chain per row. Outputs are resized. ----

  /// p(h = 1 | v) for each row of v.
  void hidden_probabilities(const Eigen::Ref<const Matrix>& v, Matrix& p) const;
  /// E[v | h] = c + W h for each row of h.
  void visible_mean(const Eigen::Ref<const Matrix>& h, Matrix& mean) const;
  /// h ~ p(h | v).
  void sample_hidden(const Eigen::Ref<const Matrix>& v, Rng& rng, Matrix& h) const;
  /// v ~ N(c + W h, s^2 + extra_variance) per unit; extra_variance is empty (none) or of size D. Adding an
  /// independent N(0, T) to a N(m, s^2) sample is the same distribution, drawn with one normal.
  void sample_visible(const Eigen::Ref<const Matrix>& h, Rng& rng, Matrix& v,
                      const Vector& extra_variance = Vector()) const;
  /// One block Gibbs sweep of every chain: h ~ p(h | v), then v ~ p(v | h) (+ extra_variance). h is
  /// workspace and holds the hidden sample afterwards. Two matrix products for the whole batch.
  void gibbs_step(Matrix& v, Matrix& h, Rng& rng, const Vector& extra_variance = Vector()) const;
  /// One Gibbs sweep of a single chain.
  void gibbs_step(Vector& v, Rng& rng) const;

  // ---- training ----

  /// One CD-k update on a batch of data (rows). Throws std::invalid_argument when the data has the wrong
  /// width or a non-finite entry (naming the row), ConfigError for invalid settings, RbmNumericalError when
  /// the gradient or a parameter would become non-finite (the RBM is then left unchanged).
  void cd_update(const Eigen::Ref<const Matrix>& data, const CdSettings& settings, Rng& rng);

  // ---- energies and exact quantities (in double) ----

  /// F(v) for each row.
  Eigen::VectorXd free_energy(const Eigen::Ref<const Matrix>& v) const;
  /// log Z by enumerating 2^H hidden states. Throws std::domain_error when H > kMaxExactHidden.
  double log_partition() const;
  /// log p(v) = -F(v) - log Z for each row. Throws std::domain_error when H > kMaxExactHidden.
  Eigen::VectorXd log_likelihood(const Eigen::Ref<const Matrix>& v) const;
  /// E[v], E[v v^T], E[h] by enumeration. Throws std::domain_error when H > kMaxExactHidden.
  RbmExactMoments exact_moments() const;

  /// Config, parameters, velocities and update count; values round-trip bit for bit. A float RBM's state
  /// also holds "precision": "float" (a double one's has no such key, as before the float variant).
  nlohmann::json to_json() const;
  /// Throws StateError on a malformed or inconsistent state, or one of the other precision.
  static BasicGaussianBernoulliRbm from_json(const nlohmann::json& j);

 private:
  struct Exact;    // the parameters in double, for the exact quantities
  void refresh();  // recomputes the caches below from w_, b_, var_
  void check_exact(const char* what) const;
  Exact exact_parameters() const;

  GaussianBernoulliRbmConfig config_;
  Matrix w_;
  Vector b_, c_;
  Vector var_;  // size D
  std::uint64_t updates_ = 0;
  Matrix vel_w_;
  Vector vel_b_, vel_c_, vel_log_var_;  // vel_log_var_: size 1 (shared) or D
  // Caches: W with row i divided by s_i^2, b / kappa, 1 / s_i^2, s_i.
  Matrix w_over_var_;
  RowVector hidden_bias_eff_;
  Vector inv_var_, sd_;
  // CD workspace, kept to avoid reallocating per update.
  Matrix p0_, h_, vk_, pk_, grad_w_, new_w_, new_vel_w_;
};

extern template class BasicGaussianBernoulliRbm<double>;
extern template class BasicGaussianBernoulliRbm<float>;

/// The RBM in double: RBM-ES's default meta-model, and the adaptive variant's.
using GaussianBernoulliRbm = BasicGaussianBernoulliRbm<double>;
/// The RBM in single precision (RBM-ES's precision "float").
using GaussianBernoulliRbmFloat = BasicGaussianBernoulliRbm<float>;

/// Fills m with independent standard normals: a 1024-layer ziggurat (Marsaglia and Tsang, in Doornik's form),
/// one 64-bit word per normal, from eight vectorised xoshiro256** lanes seeded from rng (from rng itself below 64
/// normals). The RBM's visible sampler.
void fill_standard_normal(Rng& rng, Eigen::Ref<Eigen::MatrixXd> m);
/// Fills m with independent standard normals in single precision: Box-Muller on 23-bit uniforms, two normals per
/// word; |z| <= 5.77 (a tail of 8e-9 cut off). The float RBM's sampler.
void fill_standard_normal(Rng& rng, Eigen::Ref<Eigen::MatrixXf> m);

}  // namespace compctl
