#include "gaussian_bernoulli_rbm.hpp"

#include "detail/rbm_samplers.hpp"
#include "detail/state_checks.hpp"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <compctl/core/error.hpp>
#include <compctl/core/json.hpp>
#include <limits>
#include <type_traits>
#include <utility>
#include <vector>

#include <compctl/core/fields.hpp>

namespace compctl {
namespace {

constexpr const char* kOwner = "gaussian-bernoulli-rbm";

// CD's Bernoulli draws from probabilities, with words drawn through Rng::fill in chunks of this many.
constexpr std::size_t kWordChunk = 256;

// Bernoulli draws from 32-bit uniforms, two per word: a resolution of 2^-32 on the probabilities is far
// below anything a Gibbs chain resolves.
constexpr double k2m32 = 0x1.0p-32;

// 1.0 when below, else 0.0, through a bit mask: a branch here would be mispredicted half the time (the
// outcomes are random), which measured as the largest cost of a sampling step.
inline double indicator(bool below) {
  return std::bit_cast<double>(-static_cast<std::uint64_t>(below) & 0x3FF0000000000000ULL);
}

// The uniform of Bernoulli draw k from its word (two draws per word): in double the 32-bit half, high half
// first; in float 23 bits of the half, low half first, centred in its interval.
inline bool draw_below(double probability, std::uint64_t word, std::size_t k) {
  return static_cast<double>(k % 2 == 0 ? word >> 32 : word & 0xFFFFFFFFULL) * k2m32 < probability;
}
inline bool draw_below(float probability, std::uint64_t word, std::size_t k) {
  const auto lane = static_cast<std::uint32_t>(k % 2 == 0 ? word : word >> 32);
  return (static_cast<float>(lane >> 9) + 0.5f) * 0x1.0p-23f < probability;
}
inline void set_indicator(double& out, bool below) { out = indicator(below); }
inline void set_indicator(float& out, bool below) { out = below ? 1.0f : 0.0f; }

// h ~ Bernoulli(prob), elementwise.
template <typename Scalar>
void bernoulli_from_probabilities(const Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>& prob, Rng& rng,
                                  Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>& h) {
  h.resize(prob.rows(), prob.cols());
  const Scalar* q = prob.data();
  Scalar* p = h.data();
  const std::size_t n = static_cast<std::size_t>(prob.size());
  std::array<std::uint64_t, kWordChunk> words;
  for (std::size_t start = 0; start < n; start += 2 * kWordChunk) {
    const std::size_t m = std::min(2 * kWordChunk, n - start);
    rng.fill(words.data(), (m + 1) / 2);
    for (std::size_t k = 0; k < m; ++k) set_indicator(p[start + k], draw_below(q[start + k], words[k / 2], k));
  }
}

// Elementwise std::sqrt. Eigen's vectorised float sqrt is _mm_rsqrt_ps and a Newton step, whose bits differ
// between Intel and AMD CPUs; std::sqrt is IEEE's correctly rounded one everywhere.
template <typename Derived>
Eigen::Matrix<typename Derived::Scalar, Eigen::Dynamic, 1> correctly_rounded_sqrt(const Eigen::MatrixBase<Derived>& v) {
  return v.unaryExpr([](typename Derived::Scalar x) { return std::sqrt(x); });
}

// log(1 + exp(x)) without overflow.
inline double softplus(double x) { return std::max(x, 0.0) + std::log1p(std::exp(-std::fabs(x))); }

std::string index_text(Eigen::Index r, Eigen::Index c, bool matrix) {
  std::string s = "(";
  s += std::to_string(r);
  if (matrix) {
    s += ", ";
    s += std::to_string(c);
  }
  s += ")";
  return s;
}

// The first non-finite entry of m, as "(r, c) = value", or "" when all are finite.
template <typename Derived>
std::string first_non_finite(const Eigen::MatrixBase<Derived>& m, bool matrix) {
  for (Eigen::Index c = 0; c < m.cols(); ++c)
    for (Eigen::Index r = 0; r < m.rows(); ++r)
      if (!std::isfinite(m(r, c))) return index_text(r, c, matrix) + " = " + std::to_string(m(r, c));
  return "";
}

const char* convention_name(HiddenBiasConvention c) {
  return c == HiddenBiasConvention::plain ? "plain" : "over-variance";
}

}  // namespace

namespace {
template <typename Scalar>
void fill_normals(Rng& rng, Eigen::Ref<Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>> m) {
  if (m.outerStride() == m.rows()) {
    detail::standard_normals(rng, m.data(), static_cast<std::size_t>(m.size()));
  } else {
    for (Eigen::Index c = 0; c < m.cols(); ++c)
      detail::standard_normals(rng, m.col(c).data(), static_cast<std::size_t>(m.rows()));
  }
}
}  // namespace

void fill_standard_normal(Rng& rng, Eigen::Ref<Eigen::MatrixXd> m) { fill_normals<double>(rng, m); }
void fill_standard_normal(Rng& rng, Eigen::Ref<Eigen::MatrixXf> m) { fill_normals<float>(rng, m); }

// ---- config ----

// The config's one field list (core/fields.hpp): JSON both ways, unknown keys, ranges.
template <typename V>
void visit(GaussianBernoulliRbmConfig& c, V&& v) {
  v("visible", c.visible, at_least(1));
  v("hidden", c.hidden, at_least(1));
  v("per_unit_variance", c.per_unit_variance);
  v("variance", c.variance, positive());
  v("learn_variance", c.learn_variance);
  v("min_variance", c.min_variance, positive());
  v("max_variance", c.max_variance);
  v("hidden_bias", c.hidden_bias,
    EnumNames<HiddenBiasConvention>{{"plain", HiddenBiasConvention::plain},
                                    {"over-variance", HiddenBiasConvention::over_variance}});
}

void GaussianBernoulliRbmConfig::validate() const {
  const std::string owner = kOwner;
  check_fields(*this, owner);
  require(std::isfinite(max_variance) && max_variance >= min_variance, owner + ".max_variance", max_variance,
          "must be finite and >= min_variance");
  if (learn_variance)
    require(variance >= min_variance && variance <= max_variance, owner + ".variance", variance,
            "must lie in [min_variance, max_variance] when the variance is learned");
  require(!(per_unit_variance && hidden_bias == HiddenBiasConvention::over_variance), owner + ".hidden_bias",
          std::string(convention_name(hidden_bias)), "over-variance needs a shared variance (per_unit_variance false)");
}

GaussianBernoulliRbmConfig GaussianBernoulliRbmConfig::from_json(const nlohmann::json& j) {
  GaussianBernoulliRbmConfig c;
  read_fields(j, kOwner, c);
  c.validate();
  return c;
}

nlohmann::json GaussianBernoulliRbmConfig::to_json() const { return fields_to_json(*this); }

void CdSettings::validate() const {
  require(steps >= 1, "cd.steps", steps, "must be >= 1");
  require(std::isfinite(learning_rate) && learning_rate > 0.0, "cd.learning_rate", learning_rate,
          "must be finite and > 0");
  require(momentum >= 0.0 && momentum < 1.0, "cd.momentum", momentum, "must be in [0, 1)");
  require(std::isfinite(weight_decay) && weight_decay >= 0.0, "cd.weight_decay", weight_decay,
          "must be finite and >= 0");
  require(std::isfinite(max_gradient_norm) && max_gradient_norm >= 0.0, "cd.max_gradient_norm", max_gradient_norm,
          "must be finite and >= 0 (0: no clipping)");
  require(std::isfinite(gradient_scale) && gradient_scale > 0.0, "cd.gradient_scale", gradient_scale,
          "must be finite and > 0");
}

// ---- construction, parameters ----

template <typename Scalar>
BasicGaussianBernoulliRbm<Scalar>::BasicGaussianBernoulliRbm(GaussianBernoulliRbmConfig config) : config_(config) {
  config_.validate();
  const Eigen::Index d = config_.visible, h = config_.hidden;
  w_ = Matrix::Zero(d, h);
  b_ = Vector::Zero(h);
  c_ = Vector::Zero(d);
  var_ = Vector::Constant(d, static_cast<Scalar>(config_.variance));
  reset_velocities();
  refresh();
}

template <typename Scalar>
void BasicGaussianBernoulliRbm<Scalar>::reset_velocities() {
  vel_w_ = Matrix::Zero(w_.rows(), w_.cols());
  vel_b_ = Vector::Zero(b_.size());
  vel_c_ = Vector::Zero(c_.size());
  vel_log_var_ = Vector::Zero(config_.per_unit_variance ? config_.visible : 1);
}

template <typename Scalar>
void BasicGaussianBernoulliRbm<Scalar>::initialize(Rng& rng, double weight_sd) {
  if (!(std::isfinite(weight_sd) && weight_sd >= 0.0))
    throw ConfigError(std::string(kOwner) + ".weight_sd", std::to_string(weight_sd), "must be finite and >= 0");
  for (Eigen::Index j = 0; j < w_.cols(); ++j)
    for (Eigen::Index i = 0; i < w_.rows(); ++i) w_(i, j) = static_cast<Scalar>(weight_sd * rng.normal());
  b_.setZero();
  c_.setZero();
  reset_velocities();
  refresh();
}

template <typename Scalar>
void BasicGaussianBernoulliRbm<Scalar>::refresh() {
  inv_var_ = var_.cwiseInverse();
  sd_ = correctly_rounded_sqrt(var_);
  w_over_var_.noalias() = inv_var_.asDiagonal() * w_;
  if (config_.hidden_bias == HiddenBiasConvention::over_variance)
    hidden_bias_eff_ = (b_ * inv_var_[0]).transpose();
  else
    hidden_bias_eff_ = b_.transpose();
}

namespace {
template <typename Derived>
void check_setter(const Eigen::MatrixBase<Derived>& m, Eigen::Index rows, Eigen::Index cols, const char* field) {
  if (m.rows() != rows || m.cols() != cols)
    throw ConfigError(std::string(kOwner) + "." + field, std::to_string(m.rows()) + "x" + std::to_string(m.cols()),
                      "must be " + std::to_string(rows) + "x" + std::to_string(cols));
  const std::string bad = first_non_finite(m, cols > 1);
  if (!bad.empty()) throw ConfigError(std::string(kOwner) + "." + field, bad, "must be finite");
}
}  // namespace

template <typename Scalar>
void BasicGaussianBernoulliRbm<Scalar>::set_weights(const Matrix& w) {
  check_setter(w, config_.visible, config_.hidden, "weights");
  w_ = w;
  refresh();
}

template <typename Scalar>
void BasicGaussianBernoulliRbm<Scalar>::set_hidden_bias(const Vector& b) {
  check_setter(b, config_.hidden, 1, "hidden_bias");
  b_ = b;
  refresh();
}

template <typename Scalar>
void BasicGaussianBernoulliRbm<Scalar>::set_visible_bias(const Vector& c) {
  check_setter(c, config_.visible, 1, "visible_bias");
  c_ = c;
  refresh();
}

template <typename Scalar>
void BasicGaussianBernoulliRbm<Scalar>::set_variance(const Vector& variance) {
  const Eigen::Index n = config_.per_unit_variance ? config_.visible : 1;
  check_setter(variance, n, 1, "variance");
  if ((variance.array() <= Scalar(0)).any())
    throw ConfigError(std::string(kOwner) + ".variance", std::to_string(variance.minCoeff()), "must be > 0");
  var_ = n == 1 ? Vector::Constant(config_.visible, variance[0]) : variance;
  refresh();
}

// ---- conditionals and sampling ----

template <typename Scalar>
void BasicGaussianBernoulliRbm<Scalar>::hidden_probabilities(const Eigen::Ref<const Matrix>& v, Matrix& p) const {
  p.resize(v.rows(), config_.hidden);
  p.noalias() = v * w_over_var_;
  p.rowwise() += hidden_bias_eff_;
  p.array() = ((-p.array()).exp() + Scalar(1)).inverse();
}

template <typename Scalar>
void BasicGaussianBernoulliRbm<Scalar>::visible_mean(const Eigen::Ref<const Matrix>& h, Matrix& mean) const {
  mean.resize(h.rows(), config_.visible);
  mean.noalias() = h * w_.transpose();
  mean.rowwise() += c_.transpose();
}

template <typename Scalar>
void BasicGaussianBernoulliRbm<Scalar>::sample_hidden(const Eigen::Ref<const Matrix>& v, Rng& rng, Matrix& h) const {
  h.resize(v.rows(), config_.hidden);
  h.noalias() = v * w_over_var_;
  h.rowwise() += hidden_bias_eff_;
  detail::bernoulli_from_preactivation(h.data(), static_cast<std::size_t>(h.size()), rng);
}

template <typename Scalar>
void BasicGaussianBernoulliRbm<Scalar>::sample_visible(const Eigen::Ref<const Matrix>& h, Rng& rng, Matrix& v,
                                                       const Vector& extra_variance) const {
  const Eigen::Index d = config_.visible;
  if (extra_variance.size() != 0 && extra_variance.size() != d)
    throw std::invalid_argument(std::string(kOwner) + ": extra_variance has size " +
                                std::to_string(extra_variance.size()) + ", expected 0 or " + std::to_string(d));
  v.resize(h.rows(), d);
  v.noalias() = h * w_.transpose();
  // The normals go to a per-thread workspace first, so that drawing them is one tight loop and adding them one
  // vectorised expression over the batch (an expression per column cost more than the work at B = 1).
  thread_local Matrix noise;  // one per Scalar
  noise.resize(v.rows(), d);
  detail::standard_normals(rng, noise.data(), static_cast<std::size_t>(noise.size()));
  const auto add_noise = [&](const auto& sd) {
    v.array() = (v.array().rowwise() + c_.transpose().array()) + noise.array().rowwise() * sd.array();
  };
  if (extra_variance.size() == 0)
    add_noise(sd_.transpose());
  else
    add_noise(correctly_rounded_sqrt(var_ + extra_variance).transpose());
}

template <typename Scalar>
void BasicGaussianBernoulliRbm<Scalar>::gibbs_step(Matrix& v, Matrix& h, Rng& rng, const Vector& extra_variance) const {
  if (v.cols() != config_.visible)
    throw std::invalid_argument(std::string(kOwner) + ": chains have " + std::to_string(v.cols()) +
                                " columns, expected " + std::to_string(config_.visible));
  sample_hidden(v, rng, h);
  sample_visible(h, rng, v, extra_variance);
}

template <typename Scalar>
void BasicGaussianBernoulliRbm<Scalar>::gibbs_step(Vector& v, Rng& rng) const {
  if (v.size() != config_.visible)
    throw std::invalid_argument(std::string(kOwner) + ": the chain has size " + std::to_string(v.size()) +
                                ", expected " + std::to_string(config_.visible));
  Matrix chain = v.transpose();
  Matrix h;
  gibbs_step(chain, h, rng);
  v = chain.row(0).transpose();
}

// ---- training ----

template <typename Scalar>
void BasicGaussianBernoulliRbm<Scalar>::cd_update(const Eigen::Ref<const Matrix>& data, const CdSettings& s, Rng& rng) {
  s.validate();
  const std::uint64_t update = updates_ + 1;
  const std::string where =
      std::string(kOwner) + ": CD-" + std::to_string(s.steps) + " update " + std::to_string(update);
  if (data.cols() != config_.visible)
    throw std::invalid_argument(where + ": the data has " + std::to_string(data.cols()) + " columns, expected " +
                                std::to_string(config_.visible));
  if (data.rows() == 0) throw std::invalid_argument(where + ": the data has no rows");
  for (Eigen::Index r = 0; r < data.rows(); ++r)
    if (!data.row(r).allFinite())
      throw std::invalid_argument(where + ": data row " + std::to_string(r) + " is not finite");
  const Scalar inv_batch = Scalar(1) / static_cast<Scalar>(data.rows());
  // The settings in Scalar (the same values in double).
  const auto gradient_scale = static_cast<Scalar>(s.gradient_scale), weight_decay = static_cast<Scalar>(s.weight_decay),
             momentum = static_cast<Scalar>(s.momentum), learning_rate = static_cast<Scalar>(s.learning_rate),
             max_gradient_norm = static_cast<Scalar>(s.max_gradient_norm);
  const bool over_var = config_.hidden_bias == HiddenBiasConvention::over_variance;

  // Positive phase on the data, negative phase after k Gibbs sweeps started from it.
  hidden_probabilities(data, p0_);
  bernoulli_from_probabilities(p0_, rng, h_);
  for (int step = 1; step <= s.steps; ++step) {
    if (s.sample_visible)
      sample_visible(h_, rng, vk_);
    else
      visible_mean(h_, vk_);
    hidden_probabilities(vk_, pk_);
    if (step < s.steps) bernoulli_from_probabilities(pk_, rng, h_);
  }

  // Gradient of the mean log-likelihood (CD estimate), times gradient_scale.
  grad_w_.resize(w_.rows(), w_.cols());
  grad_w_.noalias() = data.transpose() * p0_;
  grad_w_.noalias() -= vk_.transpose() * pk_;
  grad_w_ = (inv_batch * gradient_scale) * (inv_var_.asDiagonal() * grad_w_);
  if (s.weight_decay > 0.0) grad_w_ -= weight_decay * w_;
  const Scalar kappa_inv = over_var ? inv_var_[0] : Scalar(1);
  Vector grad_b = ((p0_.colwise().sum() - pk_.colwise().sum()).transpose()) * (inv_batch * gradient_scale * kappa_inv);
  Vector grad_c =
      ((data.colwise().sum() - vk_.colwise().sum()).transpose()).cwiseProduct(inv_var_) * (inv_batch * gradient_scale);
  Vector grad_log_var = Vector::Zero(vel_log_var_.size());
  if (config_.learn_variance) {
    // -dE/d(log s_i^2) = (v_i - c_i)^2 / (2 s_i^2) - v_i (W h)_i / s_i^2  [- b.h / s^2 with over-variance],
    // with h replaced by p(h | v), its exact conditional expectation (the term is linear in h).
    auto phase = [&](const Eigen::Ref<const Matrix>& v, const Matrix& p) {
      Matrix wh = p * w_.transpose();
      Eigen::Array<Scalar, Eigen::Dynamic, Eigen::Dynamic> centred = v.array().rowwise() - c_.transpose().array();
      Eigen::Array<Scalar, Eigen::Dynamic, Eigen::Dynamic> term =
          (0.5 * centred.square() - v.array() * wh.array()).rowwise() * inv_var_.transpose().array();
      Vector per_unit = term.colwise().sum().transpose().matrix();
      if (config_.per_unit_variance) return per_unit;
      Scalar total = per_unit.sum();
      if (over_var) total -= (p * b_).sum() * inv_var_[0];
      return Vector::Constant(1, total).eval();
    };
    grad_log_var = (phase(data, p0_) - phase(vk_, pk_)) * (inv_batch * gradient_scale);
  }

  auto fail = [&](const std::string& parameter, const std::string& detail, const std::string& cause) {
    throw RbmNumericalError(where + " " + cause + " " + parameter + " non-finite (" + parameter + detail +
                                "); the RBM keeps its parameters from before this update",
                            update, parameter);
  };
  auto check_gradient = [&](const Matrix& g, const char* name, bool matrix) {
    const std::string bad = first_non_finite(g, matrix);
    if (!bad.empty()) fail(std::string("gradient of ") + name, bad, "has a");
  };
  check_gradient(grad_w_, "W", true);
  check_gradient(grad_b, "b", false);
  check_gradient(grad_c, "c", false);
  check_gradient(grad_log_var, "log_variance", false);

  if (s.max_gradient_norm > 0.0) {
    const Scalar norm =
        std::sqrt(grad_w_.squaredNorm() + grad_b.squaredNorm() + grad_c.squaredNorm() + grad_log_var.squaredNorm());
    if (norm > max_gradient_norm) {
      const Scalar factor = max_gradient_norm / norm;
      grad_w_ *= factor;
      grad_b *= factor;
      grad_c *= factor;
      grad_log_var *= factor;
    }
  }

  // Compute everything new first and commit only when all of it is finite.
  new_vel_w_.resize(w_.rows(), w_.cols());
  new_vel_w_ = momentum * vel_w_ + learning_rate * grad_w_;
  new_w_ = w_ + new_vel_w_;
  Vector new_vel_b = momentum * vel_b_ + learning_rate * grad_b;
  Vector new_b = b_ + new_vel_b;
  Vector new_vel_c = momentum * vel_c_ + learning_rate * grad_c;
  Vector new_c = c_ + new_vel_c;
  Vector new_vel_log_var = vel_log_var_;
  Vector new_var = var_;
  if (config_.learn_variance) {
    new_vel_log_var = momentum * vel_log_var_ + learning_rate * grad_log_var;
    const auto lo = static_cast<Scalar>(std::log(config_.min_variance)),
               hi = static_cast<Scalar>(std::log(config_.max_variance));
    for (Eigen::Index i = 0; i < new_var.size(); ++i) {
      const Eigen::Index k = config_.per_unit_variance ? i : 0;
      const Scalar log_var = std::log(var_[i]) + new_vel_log_var[k];
      // std::clamp would pass a NaN through silently; the finiteness check below must see it.
      new_var[i] = std::isnan(log_var) ? log_var : std::exp(std::clamp(log_var, lo, hi));
    }
  }
  auto check_parameter = [&](const Matrix& m, const char* name, bool matrix) {
    const std::string bad = first_non_finite(m, matrix);
    if (!bad.empty()) fail(name, bad, "would make");
  };
  check_parameter(new_w_, "W", true);
  check_parameter(new_vel_w_, "velocity of W", true);
  check_parameter(new_b, "b", false);
  check_parameter(new_c, "c", false);
  check_parameter(new_var, "variance", false);

  std::swap(w_, new_w_);
  std::swap(vel_w_, new_vel_w_);
  b_ = new_b;
  vel_b_ = new_vel_b;
  c_ = new_c;
  vel_c_ = new_vel_c;
  var_ = new_var;
  vel_log_var_ = new_vel_log_var;
  updates_ = update;
  refresh();
}

// ---- energies and exact quantities, in double whatever Scalar is ----

template <typename Scalar>
struct BasicGaussianBernoulliRbm<Scalar>::Exact {
  Eigen::MatrixXd w, w_over_var;
  Eigen::VectorXd c, var, inv_var;
  Eigen::RowVectorXd hidden_bias_eff;

  // Log of the unnormalised mixture weight of hidden state h, and its component mean c + W h. Summed column by
  // column (not by Gray-code increments) so that every state is as exact as a fresh sum.
  double hidden_state_log_weight(std::uint64_t state, Eigen::VectorXd& mean) const {
    Eigen::VectorXd wh = Eigen::VectorXd::Zero(w.rows());
    double bias = 0.0;
    for (Eigen::Index j = 0; j < w.cols(); ++j)
      if ((state >> j) & 1U) {
        wh += w.col(j);
        bias += hidden_bias_eff[j];
      }
    double quadratic = 0.0;
    for (Eigen::Index i = 0; i < wh.size(); ++i) quadratic += (wh[i] * wh[i] + 2.0 * c[i] * wh[i]) * 0.5 * inv_var[i];
    mean = c + wh;
    return bias + quadratic;
  }
};

// In double the same operations as refresh(), so the same values as the caches.
template <typename Scalar>
typename BasicGaussianBernoulliRbm<Scalar>::Exact BasicGaussianBernoulliRbm<Scalar>::exact_parameters() const {
  Exact e;
  e.w = w_.template cast<double>();
  e.c = c_.template cast<double>();
  e.var = var_.template cast<double>();
  e.inv_var = e.var.cwiseInverse();
  e.w_over_var.noalias() = e.inv_var.asDiagonal() * e.w;
  const Eigen::VectorXd b = b_.template cast<double>();
  if (config_.hidden_bias == HiddenBiasConvention::over_variance)
    e.hidden_bias_eff = (b * e.inv_var[0]).transpose();
  else
    e.hidden_bias_eff = b.transpose();
  return e;
}

template <typename Scalar>
Eigen::VectorXd BasicGaussianBernoulliRbm<Scalar>::free_energy(const Eigen::Ref<const Matrix>& v) const {
  if (v.cols() != config_.visible)
    throw std::invalid_argument(std::string(kOwner) + ": free_energy of rows of width " + std::to_string(v.cols()) +
                                ", expected " + std::to_string(config_.visible));
  const Exact e = exact_parameters();
  const auto vd = v.template cast<double>();
  Eigen::MatrixXd a = vd * e.w_over_var;
  a.rowwise() += e.hidden_bias_eff;
  Eigen::VectorXd f(v.rows());
  for (Eigen::Index r = 0; r < v.rows(); ++r) {
    double quadratic = 0.0;
    for (Eigen::Index i = 0; i < v.cols(); ++i) {
      const double d = vd(r, i) - e.c[i];
      quadratic += d * d * 0.5 * e.inv_var[i];
    }
    double soft = 0.0;
    for (Eigen::Index j = 0; j < a.cols(); ++j) soft += softplus(a(r, j));
    f[r] = quadratic - soft;
  }
  return f;
}

template <typename Scalar>
void BasicGaussianBernoulliRbm<Scalar>::check_exact(const char* what) const {
  if (config_.hidden > kMaxExactHidden)
    throw std::domain_error(std::string(kOwner) + ": " + what +
                            " enumerates 2^H hidden states and is refused for H = " + std::to_string(config_.hidden) +
                            " > " + std::to_string(kMaxExactHidden));
}

template <typename Scalar>
double BasicGaussianBernoulliRbm<Scalar>::log_partition() const {
  check_exact("log_partition");
  const Exact e = exact_parameters();
  const std::uint64_t states = std::uint64_t{1} << config_.hidden;
  std::vector<double> log_w(states);
  Eigen::VectorXd mean;
  double max_w = -std::numeric_limits<double>::infinity();
  for (std::uint64_t s = 0; s < states; ++s) {
    log_w[s] = e.hidden_state_log_weight(s, mean);
    max_w = std::max(max_w, log_w[s]);
  }
  double sum = 0.0;
  for (double lw : log_w) sum += std::exp(lw - max_w);
  constexpr double kLog2Pi = 1.8378770664093454836;
  return 0.5 * static_cast<double>(config_.visible) * kLog2Pi + 0.5 * e.var.array().log().sum() + max_w + std::log(sum);
}

template <typename Scalar>
Eigen::VectorXd BasicGaussianBernoulliRbm<Scalar>::log_likelihood(const Eigen::Ref<const Matrix>& v) const {
  check_exact("log_likelihood");
  const double log_z = log_partition();
  return (-free_energy(v)).array() - log_z;
}

template <typename Scalar>
RbmExactMoments BasicGaussianBernoulliRbm<Scalar>::exact_moments() const {
  check_exact("exact_moments");
  const Exact e = exact_parameters();
  const std::uint64_t states = std::uint64_t{1} << config_.hidden;
  std::vector<double> log_w(states);
  Eigen::VectorXd mean;
  double max_w = -std::numeric_limits<double>::infinity();
  for (std::uint64_t s = 0; s < states; ++s) {
    log_w[s] = e.hidden_state_log_weight(s, mean);
    max_w = std::max(max_w, log_w[s]);
  }
  double total = 0.0;
  for (double& lw : log_w) total += (lw = std::exp(lw - max_w));
  RbmExactMoments m;
  m.visible_mean = Eigen::VectorXd::Zero(config_.visible);
  m.visible_second_moment = Eigen::MatrixXd::Zero(config_.visible, config_.visible);
  m.hidden_mean = Eigen::VectorXd::Zero(config_.hidden);
  for (std::uint64_t s = 0; s < states; ++s) {
    e.hidden_state_log_weight(s, mean);
    const double p = log_w[s] / total;
    m.visible_mean += p * mean;
    m.visible_second_moment.noalias() += p * (mean * mean.transpose());
    for (int j = 0; j < config_.hidden; ++j)
      if ((s >> j) & 1U) m.hidden_mean[j] += p;
  }
  m.visible_second_moment.diagonal() += e.var;
  return m;
}

// ---- state ----

namespace {
template <typename Scalar>
constexpr const char* precision_name() {
  return std::is_same_v<Scalar, float> ? "float" : "double";
}
}  // namespace

template <typename Scalar>
nlohmann::json BasicGaussianBernoulliRbm<Scalar>::to_json() const {
  // cast<double>() of a double matrix is the matrix itself.
  nlohmann::json j = {{"config", config_.to_json()},
                      {"W", matrix_to_json(w_.template cast<double>())},
                      {"b", vector_to_json(b_.template cast<double>())},
                      {"c", vector_to_json(c_.template cast<double>())},
                      {"variance", vector_to_json(var_.template cast<double>())},
                      {"updates", updates_},
                      {"velocity",
                       {{"W", matrix_to_json(vel_w_.template cast<double>())},
                        {"b", vector_to_json(vel_b_.template cast<double>())},
                        {"c", vector_to_json(vel_c_.template cast<double>())},
                        {"log_variance", vector_to_json(vel_log_var_.template cast<double>())}}}};
  if constexpr (std::is_same_v<Scalar, float>) j["precision"] = "float";
  return j;
}

template <typename Scalar>
BasicGaussianBernoulliRbm<Scalar> BasicGaussianBernoulliRbm<Scalar>::from_json(const nlohmann::json& j) {
  try {
    const nlohmann::json saved_precision = j.is_object() && j.contains("precision") ? j.at("precision") : "double";
    if (saved_precision != "double" && saved_precision != "float")
      throw StateError(std::string(kOwner) + ": saved 'precision' = " + saved_precision.dump() +
                       ": must be \"double\" (or absent) or \"float\"");
    if (saved_precision != precision_name<Scalar>())
      throw StateError(std::string(kOwner) + ": the saved RBM is in " + saved_precision.get<std::string>() +
                       " precision, this one in " + precision_name<Scalar>());
    BasicGaussianBernoulliRbm rbm(GaussianBernoulliRbmConfig::from_json(j.at("config")));
    const Eigen::Index d = rbm.config_.visible, h = rbm.config_.hidden;
    auto expect = [](bool ok, const std::string& what) {
      if (!ok) throw StateError(std::string(kOwner) + ": saved " + what + " has the wrong size");
    };
    auto matrix = [](const nlohmann::json& m, const char* what) -> Matrix {
      return matrix_from_json(m, what).template cast<Scalar>();
    };
    auto vector = [](const nlohmann::json& m, const char* what) -> Vector {
      return vector_from_json(m, what).template cast<Scalar>();
    };
    rbm.w_ = matrix(j.at("W"), "W");
    expect(rbm.w_.rows() == d && rbm.w_.cols() == h, "W");
    rbm.b_ = vector(j.at("b"), "b");
    expect(rbm.b_.size() == h, "b");
    rbm.c_ = vector(j.at("c"), "c");
    expect(rbm.c_.size() == d, "c");
    rbm.var_ = vector(j.at("variance"), "variance");
    expect(rbm.var_.size() == d, "variance");
    rbm.updates_ = count_from_json(j.at("updates"), "updates");
    const nlohmann::json& vel = j.at("velocity");
    rbm.vel_w_ = matrix(vel.at("W"), "velocity.W");
    expect(rbm.vel_w_.rows() == d && rbm.vel_w_.cols() == h, "velocity.W");
    rbm.vel_b_ = vector(vel.at("b"), "velocity.b");
    expect(rbm.vel_b_.size() == h, "velocity.b");
    rbm.vel_c_ = vector(vel.at("c"), "velocity.c");
    expect(rbm.vel_c_.size() == d, "velocity.c");
    rbm.vel_log_var_ = vector(vel.at("log_variance"), "velocity.log_variance");
    expect(rbm.vel_log_var_.size() == (rbm.config_.per_unit_variance ? d : 1), "velocity.log_variance");
    // Checked in double after the conversion: a value beyond float's range is infinite here.
    using state_checks::Sign;
    state_checks::require_finite(rbm.w_.template cast<double>(), kOwner, "W");
    state_checks::require_finite(rbm.b_.template cast<double>(), kOwner, "b");
    state_checks::require_finite(rbm.c_.template cast<double>(), kOwner, "c");
    state_checks::require_finite(rbm.var_.template cast<double>(), kOwner, "variance", Sign::positive);
    state_checks::require_finite(rbm.vel_w_.template cast<double>(), kOwner, "velocity.W");
    state_checks::require_finite(rbm.vel_b_.template cast<double>(), kOwner, "velocity.b");
    state_checks::require_finite(rbm.vel_c_.template cast<double>(), kOwner, "velocity.c");
    state_checks::require_finite(rbm.vel_log_var_.template cast<double>(), kOwner, "velocity.log_variance");
    rbm.refresh();
    return rbm;
  } catch (const StateError&) {
    throw;
  } catch (const std::exception& e) {
    throw StateError(std::string(kOwner) + ": the saved state is malformed: " + e.what());
  }
}

template class BasicGaussianBernoulliRbm<double>;
template class BasicGaussianBernoulliRbm<float>;

}  // namespace compctl
