#include "gaussian_bernoulli_rbm.hpp"

#include "detail/state_checks.hpp"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <compctl/core/error.hpp>
#include <compctl/core/json.hpp>
#include <limits>
#include <utility>
#include <vector>

#include <compctl/core/fields.hpp>

namespace compctl {
namespace {

constexpr const char* kOwner = "gaussian-bernoulli-rbm";

// ---- fast samplers on Rng's raw words ----

// Ziggurat tables for the standard normal, 128 layers (Doornik 2005, "An improved ziggurat method").
struct ZigguratTables {
  static constexpr int kLayers = 128;
  static constexpr double kR = 3.442619855899;       // start of the tail
  static constexpr double kV = 9.91256303526217e-3;  // area of each layer
  std::array<double, kLayers + 1> x{};
  std::array<double, kLayers> ratio{};  // x[i + 1] / x[i]
  ZigguratTables() {
    double f = std::exp(-0.5 * kR * kR);
    x[0] = kV / f;
    x[1] = kR;
    x[kLayers] = 0.0;
    for (int i = 2; i < kLayers; ++i) {
      x[i] = std::sqrt(-2.0 * std::log(kV / x[i - 1] + f));
      f = std::exp(-0.5 * x[i] * x[i]);
    }
    for (int i = 0; i < kLayers; ++i) ratio[i] = x[i + 1] / x[i];
  }
};

const ZigguratTables& ziggurat_tables() {
  static const ZigguratTables tables;
  return tables;
}

// Words are drawn in chunks through Rng::fill (one call per chunk, not one per word).
constexpr std::size_t kWordChunk = 256;

// Uniform in (0, 1): never 0, so its log is finite.
inline double open_uniform(Rng& rng) { return (static_cast<double>(rng.next() >> 11) + 0.5) * 0x1.0p-53; }

double normal_tail(Rng& rng, bool negative) {
  double x, y;
  do {
    x = std::log(open_uniform(rng)) / ZigguratTables::kR;
    y = std::log(open_uniform(rng));
  } while (-2.0 * y < x * x);
  return negative ? x - ZigguratTables::kR : ZigguratTables::kR - x;
}

// The ziggurat's slow path (about 1.2% of draws) for the word that gave layer i and signed uniform u: the
// base layer's tail, the wedge test, and on rejection fresh tries, all with words straight from rng.
double ziggurat_slow(Rng& rng, const ZigguratTables& t, int i, double u) {
  while (true) {
    if (i == 0) return normal_tail(rng, u < 0.0);
    const double x = u * t.x[i];
    const double f0 = std::exp(-0.5 * (t.x[i] * t.x[i] - x * x));
    const double f1 = std::exp(-0.5 * (t.x[i + 1] * t.x[i + 1] - x * x));
    if (f1 + rng.uniform() * (f0 - f1) < 1.0) return x;
    const std::uint64_t word = rng.next();
    i = static_cast<int>(word & 0x7F);
    u = static_cast<double>(word >> 11) * 0x1.0p-52 - 1.0;
    if (std::fabs(u) < t.ratio[i]) return u * t.x[i];
  }
}

// n standard normals into out. The fast path takes one word per normal from a chunk: its layer from the low 7
// bits, its signed uniform from the top 53, so the two never share bits.
void standard_normals(Rng& rng, double* out, std::size_t n) {
  const ZigguratTables& t = ziggurat_tables();
  std::array<std::uint64_t, kWordChunk> words;
  for (std::size_t start = 0; start < n; start += kWordChunk) {
    const std::size_t m = std::min(kWordChunk, n - start);
    rng.fill(words.data(), m);
    for (std::size_t j = 0; j < m; ++j) {
      const std::uint64_t word = words[j];
      const int i = static_cast<int>(word & 0x7F);
      const double u = static_cast<double>(word >> 11) * 0x1.0p-52 - 1.0;  // [-1, 1)
      out[start + j] = std::fabs(u) < t.ratio[i] ? u * t.x[i] : ziggurat_slow(rng, t, i, u);
    }
  }
}

// Bernoulli draws from 32-bit uniforms, two per word: a resolution of 2^-32 on the probabilities is far
// below anything a Gibbs chain resolves, and halves the generator's share of a sampling step.
constexpr double k2m32 = 0x1.0p-32;

// 1.0 when below, else 0.0, through a bit mask: a branch here would be mispredicted half the time (the
// outcomes are random), which measured as the largest cost of a sampling step.
inline double indicator(bool below) {
  return std::bit_cast<double>(-static_cast<std::uint64_t>(below) & 0x3FF0000000000000ULL);
}

// exp(x) in single precision for x in [-87, 88] (relative error about 2e-7): Cody-Waite reduction by
// ln 2 and Cephes' expf polynomial, written with plain arithmetic and bit casts so that the compiler
// vectorises the loop around it on any x86-64 (SSE2 has every operation needed). Eigen's double exp on
// SSE2 measured 5 ns per value, libm's expf 1.7 ns.
inline float exp_approx(float x) {
  constexpr float kShift = 12582912.0f;  // 1.5 * 2^23: adding it rounds to an integer held in the low bits
  const float t = x * 1.44269504088896341f + kShift;
  const float k = t - kShift;
  const float r = (x - k * 0.693359375f) - k * -2.12194440e-4f;  // ln 2 = 0.693359375 - 2.12194440e-4
  float p = 1.9875691500e-4f;
  p = p * r + 1.3981999507e-3f;
  p = p * r + 8.3334519073e-3f;
  p = p * r + 4.1665795894e-2f;
  p = p * r + 1.6666665459e-1f;
  p = p * r + 5.0000001201e-1f;
  p = p * (r * r) + r + 1.0f;
  // 2^k from the bits of t: bits(t) = bits(kShift) + k.
  const std::int32_t bits = (std::bit_cast<std::int32_t>(t) - std::bit_cast<std::int32_t>(kShift) + 127) << 23;
  return p * std::bit_cast<float>(bits);
}

// a holds pre-activations; replaced in place by h ~ Bernoulli(sigmoid(a)), tested as u * (1 + exp(-a)) < 1
// (no division). exp runs in single precision, chunk by chunk: a relative error of 2e-7 on a probability is
// invisible to sampling. Clamping is harmless: exp(-a) = e^88 gives h = 0 but for u < 6e-39 (u = 0: once
// in 2^32), e^-87 gives h = 1.
void bernoulli_from_preactivation(Eigen::MatrixXd& a, Rng& rng) {
  constexpr Eigen::Index kChunk = 256;
  double* p = a.data();
  const Eigen::Index n = a.size();
  std::array<std::uint64_t, kChunk / 2> words;
  alignas(64) float e[kChunk];
  for (Eigen::Index start = 0; start < n; start += kChunk) {
    const Eigen::Index m = std::min(kChunk, n - start);
    double* out = p + start;
    // Clamped in a scalar loop of its own (its branches are predictable: pre-activations rarely leave the
    // range); inside exp_approx a clamp would stop its loop vectorising.
    for (Eigen::Index k = 0; k < m; ++k) {
      const double x = -out[k];
      e[k] = static_cast<float>(x < -87.0 ? -87.0 : (x > 88.0 ? 88.0 : x));
    }
    for (Eigen::Index k = 0; k < m; ++k) e[k] = exp_approx(e[k]);
    rng.fill(words.data(), static_cast<std::size_t>((m + 1) / 2));
    Eigen::Index k = 0;
    for (; k + 1 < m; k += 2) {
      const std::uint64_t word = words[static_cast<std::size_t>(k / 2)];
      const double u0 = static_cast<double>(word >> 32) * k2m32;
      const double u1 = static_cast<double>(word & 0xFFFFFFFFULL) * k2m32;
      out[k] = indicator(u0 * (1.0 + static_cast<double>(e[k])) < 1.0);
      out[k + 1] = indicator(u1 * (1.0 + static_cast<double>(e[k + 1])) < 1.0);
    }
    if (k < m) {
      const double u0 = static_cast<double>(words[static_cast<std::size_t>(k / 2)] >> 32) * k2m32;
      out[k] = indicator(u0 * (1.0 + static_cast<double>(e[k])) < 1.0);
    }
  }
}

// h ~ Bernoulli(prob), elementwise.
void bernoulli_from_probabilities(const Eigen::MatrixXd& prob, Rng& rng, Eigen::MatrixXd& h) {
  h.resize(prob.rows(), prob.cols());
  const double* q = prob.data();
  double* p = h.data();
  const std::size_t n = static_cast<std::size_t>(prob.size());
  std::array<std::uint64_t, kWordChunk> words;
  for (std::size_t start = 0; start < n; start += 2 * kWordChunk) {
    const std::size_t m = std::min(2 * kWordChunk, n - start);
    rng.fill(words.data(), (m + 1) / 2);
    for (std::size_t k = 0; k < m; ++k) {
      const std::uint64_t word = words[k / 2];
      const double u = static_cast<double>(k % 2 == 0 ? word >> 32 : word & 0xFFFFFFFFULL) * k2m32;
      p[start + k] = indicator(u < q[start + k]);
    }
  }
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
std::string first_non_finite(const Eigen::MatrixXd& m, bool matrix) {
  for (Eigen::Index c = 0; c < m.cols(); ++c)
    for (Eigen::Index r = 0; r < m.rows(); ++r)
      if (!std::isfinite(m(r, c))) return index_text(r, c, matrix) + " = " + std::to_string(m(r, c));
  return "";
}

const char* convention_name(HiddenBiasConvention c) {
  return c == HiddenBiasConvention::plain ? "plain" : "over-variance";
}

}  // namespace

void fill_standard_normal(Rng& rng, Eigen::Ref<Eigen::MatrixXd> m) {
  if (m.outerStride() == m.rows()) {
    standard_normals(rng, m.data(), static_cast<std::size_t>(m.size()));
  } else {
    for (Eigen::Index c = 0; c < m.cols(); ++c)
      standard_normals(rng, m.col(c).data(), static_cast<std::size_t>(m.rows()));
  }
}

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

GaussianBernoulliRbm::GaussianBernoulliRbm(GaussianBernoulliRbmConfig config) : config_(config) {
  config_.validate();
  const Eigen::Index d = config_.visible, h = config_.hidden;
  w_ = Eigen::MatrixXd::Zero(d, h);
  b_ = Eigen::VectorXd::Zero(h);
  c_ = Eigen::VectorXd::Zero(d);
  var_ = Eigen::VectorXd::Constant(d, config_.variance);
  reset_velocities();
  refresh();
}

void GaussianBernoulliRbm::reset_velocities() {
  vel_w_ = Eigen::MatrixXd::Zero(w_.rows(), w_.cols());
  vel_b_ = Eigen::VectorXd::Zero(b_.size());
  vel_c_ = Eigen::VectorXd::Zero(c_.size());
  vel_log_var_ = Eigen::VectorXd::Zero(config_.per_unit_variance ? config_.visible : 1);
}

void GaussianBernoulliRbm::initialize(Rng& rng, double weight_sd) {
  if (!(std::isfinite(weight_sd) && weight_sd >= 0.0))
    throw ConfigError(std::string(kOwner) + ".weight_sd", std::to_string(weight_sd), "must be finite and >= 0");
  for (Eigen::Index j = 0; j < w_.cols(); ++j)
    for (Eigen::Index i = 0; i < w_.rows(); ++i) w_(i, j) = weight_sd * rng.normal();
  b_.setZero();
  c_.setZero();
  reset_velocities();
  refresh();
}

void GaussianBernoulliRbm::refresh() {
  inv_var_ = var_.cwiseInverse();
  sd_ = var_.cwiseSqrt();
  w_over_var_.noalias() = inv_var_.asDiagonal() * w_;
  if (config_.hidden_bias == HiddenBiasConvention::over_variance)
    hidden_bias_eff_ = (b_ * inv_var_[0]).transpose();
  else
    hidden_bias_eff_ = b_.transpose();
}

namespace {
void check_setter(const Eigen::MatrixXd& m, Eigen::Index rows, Eigen::Index cols, const char* field) {
  if (m.rows() != rows || m.cols() != cols)
    throw ConfigError(std::string(kOwner) + "." + field, std::to_string(m.rows()) + "x" + std::to_string(m.cols()),
                      "must be " + std::to_string(rows) + "x" + std::to_string(cols));
  const std::string bad = first_non_finite(m, cols > 1);
  if (!bad.empty()) throw ConfigError(std::string(kOwner) + "." + field, bad, "must be finite");
}
}  // namespace

void GaussianBernoulliRbm::set_weights(const Eigen::MatrixXd& w) {
  check_setter(w, config_.visible, config_.hidden, "weights");
  w_ = w;
  refresh();
}

void GaussianBernoulliRbm::set_hidden_bias(const Eigen::VectorXd& b) {
  check_setter(b, config_.hidden, 1, "hidden_bias");
  b_ = b;
  refresh();
}

void GaussianBernoulliRbm::set_visible_bias(const Eigen::VectorXd& c) {
  check_setter(c, config_.visible, 1, "visible_bias");
  c_ = c;
  refresh();
}

void GaussianBernoulliRbm::set_variance(const Eigen::VectorXd& variance) {
  const Eigen::Index n = config_.per_unit_variance ? config_.visible : 1;
  check_setter(variance, n, 1, "variance");
  if ((variance.array() <= 0.0).any())
    throw ConfigError(std::string(kOwner) + ".variance", std::to_string(variance.minCoeff()), "must be > 0");
  var_ = n == 1 ? Eigen::VectorXd::Constant(config_.visible, variance[0]) : variance;
  refresh();
}

// ---- conditionals and sampling ----

void GaussianBernoulliRbm::hidden_probabilities(const Eigen::Ref<const Eigen::MatrixXd>& v, Eigen::MatrixXd& p) const {
  p.resize(v.rows(), config_.hidden);
  p.noalias() = v * w_over_var_;
  p.rowwise() += hidden_bias_eff_;
  p.array() = ((-p.array()).exp() + 1.0).inverse();
}

void GaussianBernoulliRbm::visible_mean(const Eigen::Ref<const Eigen::MatrixXd>& h, Eigen::MatrixXd& mean) const {
  mean.resize(h.rows(), config_.visible);
  mean.noalias() = h * w_.transpose();
  mean.rowwise() += c_.transpose();
}

void GaussianBernoulliRbm::sample_hidden(const Eigen::Ref<const Eigen::MatrixXd>& v, Rng& rng,
                                         Eigen::MatrixXd& h) const {
  h.resize(v.rows(), config_.hidden);
  h.noalias() = v * w_over_var_;
  h.rowwise() += hidden_bias_eff_;
  bernoulli_from_preactivation(h, rng);
}

void GaussianBernoulliRbm::sample_visible(const Eigen::Ref<const Eigen::MatrixXd>& h, Rng& rng, Eigen::MatrixXd& v,
                                          const Eigen::VectorXd& extra_variance) const {
  const Eigen::Index d = config_.visible;
  if (extra_variance.size() != 0 && extra_variance.size() != d)
    throw std::invalid_argument(std::string(kOwner) + ": extra_variance has size " +
                                std::to_string(extra_variance.size()) + ", expected 0 or " + std::to_string(d));
  v.resize(h.rows(), d);
  v.noalias() = h * w_.transpose();
  // The normals go to a per-thread workspace first, so that drawing them is one tight loop and adding them
  // one vectorised expression per column.
  thread_local Eigen::MatrixXd noise;
  noise.resize(v.rows(), d);
  standard_normals(rng, noise.data(), static_cast<std::size_t>(noise.size()));
  for (Eigen::Index i = 0; i < d; ++i) {
    const double sd = extra_variance.size() == 0 ? sd_[i] : std::sqrt(var_[i] + extra_variance[i]);
    v.col(i).array() = (v.col(i).array() + c_[i]) + sd * noise.col(i).array();
  }
}

void GaussianBernoulliRbm::gibbs_step(Eigen::MatrixXd& v, Eigen::MatrixXd& h, Rng& rng,
                                      const Eigen::VectorXd& extra_variance) const {
  if (v.cols() != config_.visible)
    throw std::invalid_argument(std::string(kOwner) + ": chains have " + std::to_string(v.cols()) +
                                " columns, expected " + std::to_string(config_.visible));
  sample_hidden(v, rng, h);
  sample_visible(h, rng, v, extra_variance);
}

void GaussianBernoulliRbm::gibbs_step(Eigen::VectorXd& v, Rng& rng) const {
  if (v.size() != config_.visible)
    throw std::invalid_argument(std::string(kOwner) + ": the chain has size " + std::to_string(v.size()) +
                                ", expected " + std::to_string(config_.visible));
  Eigen::MatrixXd chain = v.transpose();
  Eigen::MatrixXd h;
  gibbs_step(chain, h, rng);
  v = chain.row(0).transpose();
}

// ---- training ----

void GaussianBernoulliRbm::cd_update(const Eigen::Ref<const Eigen::MatrixXd>& data, const CdSettings& s, Rng& rng) {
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
  const double inv_batch = 1.0 / static_cast<double>(data.rows());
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
  grad_w_ = (inv_batch * s.gradient_scale) * (inv_var_.asDiagonal() * grad_w_);
  if (s.weight_decay > 0.0) grad_w_ -= s.weight_decay * w_;
  const double kappa_inv = over_var ? inv_var_[0] : 1.0;
  Eigen::VectorXd grad_b =
      ((p0_.colwise().sum() - pk_.colwise().sum()).transpose()) * (inv_batch * s.gradient_scale * kappa_inv);
  Eigen::VectorXd grad_c = ((data.colwise().sum() - vk_.colwise().sum()).transpose()).cwiseProduct(inv_var_) *
                           (inv_batch * s.gradient_scale);
  Eigen::VectorXd grad_log_var = Eigen::VectorXd::Zero(vel_log_var_.size());
  if (config_.learn_variance) {
    // -dE/d(log s_i^2) = (v_i - c_i)^2 / (2 s_i^2) - v_i (W h)_i / s_i^2  [- b.h / s^2 with over-variance],
    // with h replaced by p(h | v), its exact conditional expectation (the term is linear in h).
    auto phase = [&](const Eigen::Ref<const Eigen::MatrixXd>& v, const Eigen::MatrixXd& p) {
      Eigen::MatrixXd wh = p * w_.transpose();
      Eigen::ArrayXXd centred = v.array().rowwise() - c_.transpose().array();
      Eigen::ArrayXXd term = (0.5 * centred.square() - v.array() * wh.array()).rowwise() * inv_var_.transpose().array();
      Eigen::VectorXd per_unit = term.colwise().sum().transpose().matrix();
      if (config_.per_unit_variance) return per_unit;
      double total = per_unit.sum();
      if (over_var) total -= (p * b_).sum() * inv_var_[0];
      return Eigen::VectorXd::Constant(1, total).eval();
    };
    grad_log_var = (phase(data, p0_) - phase(vk_, pk_)) * (inv_batch * s.gradient_scale);
  }

  auto fail = [&](const std::string& parameter, const std::string& detail, const std::string& cause) {
    throw RbmNumericalError(where + " " + cause + " " + parameter + " non-finite (" + parameter + detail +
                                "); the RBM keeps its parameters from before this update",
                            update, parameter);
  };
  auto check_gradient = [&](const Eigen::MatrixXd& g, const char* name, bool matrix) {
    const std::string bad = first_non_finite(g, matrix);
    if (!bad.empty()) fail(std::string("gradient of ") + name, bad, "has a");
  };
  check_gradient(grad_w_, "W", true);
  check_gradient(grad_b, "b", false);
  check_gradient(grad_c, "c", false);
  check_gradient(grad_log_var, "log_variance", false);

  if (s.max_gradient_norm > 0.0) {
    const double norm =
        std::sqrt(grad_w_.squaredNorm() + grad_b.squaredNorm() + grad_c.squaredNorm() + grad_log_var.squaredNorm());
    if (norm > s.max_gradient_norm) {
      const double factor = s.max_gradient_norm / norm;
      grad_w_ *= factor;
      grad_b *= factor;
      grad_c *= factor;
      grad_log_var *= factor;
    }
  }

  // Compute everything new first and commit only when all of it is finite.
  new_vel_w_.resize(w_.rows(), w_.cols());
  new_vel_w_ = s.momentum * vel_w_ + s.learning_rate * grad_w_;
  new_w_ = w_ + new_vel_w_;
  Eigen::VectorXd new_vel_b = s.momentum * vel_b_ + s.learning_rate * grad_b;
  Eigen::VectorXd new_b = b_ + new_vel_b;
  Eigen::VectorXd new_vel_c = s.momentum * vel_c_ + s.learning_rate * grad_c;
  Eigen::VectorXd new_c = c_ + new_vel_c;
  Eigen::VectorXd new_vel_log_var = vel_log_var_;
  Eigen::VectorXd new_var = var_;
  if (config_.learn_variance) {
    new_vel_log_var = s.momentum * vel_log_var_ + s.learning_rate * grad_log_var;
    const double lo = std::log(config_.min_variance), hi = std::log(config_.max_variance);
    for (Eigen::Index i = 0; i < new_var.size(); ++i) {
      const Eigen::Index k = config_.per_unit_variance ? i : 0;
      const double log_var = std::log(var_[i]) + new_vel_log_var[k];
      // std::clamp would pass a NaN through silently; the finiteness check below must see it.
      new_var[i] = std::isnan(log_var) ? log_var : std::exp(std::clamp(log_var, lo, hi));
    }
  }
  auto check_parameter = [&](const Eigen::MatrixXd& m, const char* name, bool matrix) {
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

// ---- energies and exact quantities ----

Eigen::VectorXd GaussianBernoulliRbm::free_energy(const Eigen::Ref<const Eigen::MatrixXd>& v) const {
  if (v.cols() != config_.visible)
    throw std::invalid_argument(std::string(kOwner) + ": free_energy of rows of width " + std::to_string(v.cols()) +
                                ", expected " + std::to_string(config_.visible));
  Eigen::MatrixXd a = v * w_over_var_;
  a.rowwise() += hidden_bias_eff_;
  Eigen::VectorXd f(v.rows());
  for (Eigen::Index r = 0; r < v.rows(); ++r) {
    double quadratic = 0.0;
    for (Eigen::Index i = 0; i < v.cols(); ++i) {
      const double d = v(r, i) - c_[i];
      quadratic += d * d * 0.5 * inv_var_[i];
    }
    double soft = 0.0;
    for (Eigen::Index j = 0; j < a.cols(); ++j) soft += softplus(a(r, j));
    f[r] = quadratic - soft;
  }
  return f;
}

void GaussianBernoulliRbm::check_exact(const char* what) const {
  if (config_.hidden > kMaxExactHidden)
    throw std::domain_error(std::string(kOwner) + ": " + what +
                            " enumerates 2^H hidden states and is refused for H = " + std::to_string(config_.hidden) +
                            " > " + std::to_string(kMaxExactHidden));
}

double GaussianBernoulliRbm::hidden_state_log_weight(std::uint64_t state, Eigen::VectorXd& mean) const {
  // Summed column by column (not by Gray-code increments) so that every state is as exact as a fresh sum.
  Eigen::VectorXd wh = Eigen::VectorXd::Zero(config_.visible);
  double bias = 0.0;
  for (int j = 0; j < config_.hidden; ++j)
    if ((state >> j) & 1U) {
      wh += w_.col(j);
      bias += hidden_bias_eff_[j];
    }
  double quadratic = 0.0;
  for (Eigen::Index i = 0; i < wh.size(); ++i) quadratic += (wh[i] * wh[i] + 2.0 * c_[i] * wh[i]) * 0.5 * inv_var_[i];
  mean = c_ + wh;
  return bias + quadratic;
}

double GaussianBernoulliRbm::log_partition() const {
  check_exact("log_partition");
  const std::uint64_t states = std::uint64_t{1} << config_.hidden;
  std::vector<double> log_w(states);
  Eigen::VectorXd mean;
  double max_w = -std::numeric_limits<double>::infinity();
  for (std::uint64_t s = 0; s < states; ++s) {
    log_w[s] = hidden_state_log_weight(s, mean);
    max_w = std::max(max_w, log_w[s]);
  }
  double sum = 0.0;
  for (double lw : log_w) sum += std::exp(lw - max_w);
  constexpr double kLog2Pi = 1.8378770664093454836;
  return 0.5 * static_cast<double>(config_.visible) * kLog2Pi + 0.5 * var_.array().log().sum() + max_w + std::log(sum);
}

Eigen::VectorXd GaussianBernoulliRbm::log_likelihood(const Eigen::Ref<const Eigen::MatrixXd>& v) const {
  check_exact("log_likelihood");
  const double log_z = log_partition();
  return (-free_energy(v)).array() - log_z;
}

RbmExactMoments GaussianBernoulliRbm::exact_moments() const {
  check_exact("exact_moments");
  const std::uint64_t states = std::uint64_t{1} << config_.hidden;
  std::vector<double> log_w(states);
  Eigen::VectorXd mean;
  double max_w = -std::numeric_limits<double>::infinity();
  for (std::uint64_t s = 0; s < states; ++s) {
    log_w[s] = hidden_state_log_weight(s, mean);
    max_w = std::max(max_w, log_w[s]);
  }
  double total = 0.0;
  for (double& lw : log_w) total += (lw = std::exp(lw - max_w));
  RbmExactMoments m;
  m.visible_mean = Eigen::VectorXd::Zero(config_.visible);
  m.visible_second_moment = Eigen::MatrixXd::Zero(config_.visible, config_.visible);
  m.hidden_mean = Eigen::VectorXd::Zero(config_.hidden);
  for (std::uint64_t s = 0; s < states; ++s) {
    hidden_state_log_weight(s, mean);
    const double p = log_w[s] / total;
    m.visible_mean += p * mean;
    m.visible_second_moment.noalias() += p * (mean * mean.transpose());
    for (int j = 0; j < config_.hidden; ++j)
      if ((s >> j) & 1U) m.hidden_mean[j] += p;
  }
  m.visible_second_moment.diagonal() += var_;
  return m;
}

// ---- state ----

nlohmann::json GaussianBernoulliRbm::to_json() const {
  return {{"config", config_.to_json()},
          {"W", matrix_to_json(w_)},
          {"b", vector_to_json(b_)},
          {"c", vector_to_json(c_)},
          {"variance", vector_to_json(var_)},
          {"updates", updates_},
          {"velocity",
           {{"W", matrix_to_json(vel_w_)},
            {"b", vector_to_json(vel_b_)},
            {"c", vector_to_json(vel_c_)},
            {"log_variance", vector_to_json(vel_log_var_)}}}};
}

GaussianBernoulliRbm GaussianBernoulliRbm::from_json(const nlohmann::json& j) {
  try {
    GaussianBernoulliRbm rbm(GaussianBernoulliRbmConfig::from_json(j.at("config")));
    const Eigen::Index d = rbm.config_.visible, h = rbm.config_.hidden;
    auto expect = [](bool ok, const std::string& what) {
      if (!ok) throw StateError(std::string(kOwner) + ": saved " + what + " has the wrong size");
    };
    rbm.w_ = matrix_from_json(j.at("W"), "W");
    expect(rbm.w_.rows() == d && rbm.w_.cols() == h, "W");
    rbm.b_ = vector_from_json(j.at("b"), "b");
    expect(rbm.b_.size() == h, "b");
    rbm.c_ = vector_from_json(j.at("c"), "c");
    expect(rbm.c_.size() == d, "c");
    rbm.var_ = vector_from_json(j.at("variance"), "variance");
    expect(rbm.var_.size() == d, "variance");
    rbm.updates_ = count_from_json(j.at("updates"), "updates");
    const nlohmann::json& vel = j.at("velocity");
    rbm.vel_w_ = matrix_from_json(vel.at("W"), "velocity.W");
    expect(rbm.vel_w_.rows() == d && rbm.vel_w_.cols() == h, "velocity.W");
    rbm.vel_b_ = vector_from_json(vel.at("b"), "velocity.b");
    expect(rbm.vel_b_.size() == h, "velocity.b");
    rbm.vel_c_ = vector_from_json(vel.at("c"), "velocity.c");
    expect(rbm.vel_c_.size() == d, "velocity.c");
    rbm.vel_log_var_ = vector_from_json(vel.at("log_variance"), "velocity.log_variance");
    expect(rbm.vel_log_var_.size() == (rbm.config_.per_unit_variance ? d : 1), "velocity.log_variance");
    using state_checks::Sign;
    state_checks::require_finite(rbm.w_, kOwner, "W");
    state_checks::require_finite(rbm.b_, kOwner, "b");
    state_checks::require_finite(rbm.c_, kOwner, "c");
    state_checks::require_finite(rbm.var_, kOwner, "variance", Sign::positive);
    state_checks::require_finite(rbm.vel_w_, kOwner, "velocity.W");
    state_checks::require_finite(rbm.vel_b_, kOwner, "velocity.b");
    state_checks::require_finite(rbm.vel_c_, kOwner, "velocity.c");
    state_checks::require_finite(rbm.vel_log_var_, kOwner, "velocity.log_variance");
    rbm.refresh();
    return rbm;
  } catch (const StateError&) {
    throw;
  } catch (const std::exception& e) {
    throw StateError(std::string(kOwner) + ": the saved state is malformed: " + e.what());
  }
}

}  // namespace compctl
