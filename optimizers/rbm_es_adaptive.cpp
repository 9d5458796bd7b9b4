#include "rbm_es_adaptive.hpp"

#include "detail/rbm_memory.hpp"
#include "detail/state_checks.hpp"

#include <algorithm>
#include <cmath>
#include <compctl/core/error.hpp>
#include <compctl/core/json.hpp>
#include <numeric>

#include <compctl/core/fields.hpp>

namespace compctl {

// ---- parameters ----

// The parameters' one field list (core/fields.hpp): JSON both ways, unknown keys, ranges.
template <typename V>
void visit(RbmEsAdaptiveParameters& p, V&& v) {
  v("offspring", p.offspring,
    Rule{[](double x) { return x == 0 || x >= 2; }, "must be >= 2 (or 0: 4 + floor(3 ln D))"});
  v("parents", p.parents, at_least(0, "must be >= 1 (or 0: offspring / 2)"));
  v("hidden", p.hidden, between(1, 100000));
  v("gibbs_steps", p.gibbs_steps, at_least(1));
  v("model_variance", p.model_variance, positive());
  v("initial_scale", p.initial_scale, positive());
  v("mean_rate", p.mean_rate, Rule{[](double x) { return x > 0.0 && x <= 1.0; }, "must be in (0, 1]"});
  v("step_path_rate", p.step_path_rate,
    Rule{[](double x) { return x >= 0.0 && x <= 1.0; }, "must be in (0, 1] (or 0: CMA-ES's formula)"});
  v("step_damping", p.step_damping,
    Rule{[](double x) { return x >= 0.0 && x <= 1e12; }, "must be finite and > 0 (or 0: CMA-ES's formula)"});
  v("scale_rate", p.scale_rate,
    Rule{[](double x) { return x == -1.0 || (x >= 0.0 && x <= 1.0); },
         "must be in [0, 1] (or -1: sep-CMA-ES's formula)"});
  v("momentum", p.momentum, Rule{[](double x) { return x >= 0.0 && x < 1.0; }, "must be in [0, 1)"});
  v("learning_rate", p.learning_rate,
    Rule{[](double x) { return std::isfinite(x) && x >= 0.0; },
         "must be finite and > 0 (or 0: (1 - momentum) * c_sigma)"});
  v("cd_updates", p.cd_updates, at_least(0));
  v("recentre", p.recentre);
  v("weight_decay", p.weight_decay, non_negative());
  v("max_gradient_norm", p.max_gradient_norm,
    Rule{[](double x) { return std::isfinite(x) && x >= 0.0; }, "must be finite and >= 0 (0: off)"});
  v("weight_init_sd", p.weight_init_sd, non_negative());
  v("max_scale", p.max_scale,
    Rule{[](double x) { return x == 0.0 || (std::isfinite(x) && x >= 1.0); },
         "must be finite and >= 1 (or 0: no cap)"});
  v("min_step", p.min_step, between(0, 1));
}

void RbmEsAdaptiveParameters::validate(const std::string& owner) const {
  check_fields(*this, owner);
  if (offspring > 0 && parents > 0)
    require(parents < offspring, owner + ".parents", parents, "must be < offspring (comma selection)");
}

RbmEsAdaptiveParameters RbmEsAdaptiveParameters::from_json(const std::string& owner, const nlohmann::json& j) {
  RbmEsAdaptiveParameters p;
  read_fields(j, owner, p);
  p.validate(owner);
  return p;
}

nlohmann::json RbmEsAdaptiveParameters::to_json() const { return fields_to_json(*this); }

// ---- the optimiser ----

namespace {
const char* kName = "rbm-es-adaptive";

const RbmEsAdaptiveParameters& validated(const RbmEsAdaptiveParameters& p) {
  p.validate(kName);
  return p;
}

GaussianBernoulliRbmConfig rbm_config(Eigen::Index dimension, const RbmEsAdaptiveParameters& p) {
  // offspring 0: the default, 4 + 3 ln(dimension), small.
  detail::require_rbm_es_memory(dimension, p.hidden, p.offspring, kName);
  GaussianBernoulliRbmConfig c;
  c.visible = static_cast<int>(dimension);
  c.hidden = p.hidden;
  c.variance = p.model_variance;
  return c;
}
}  // namespace

RbmEsAdaptive::RbmEsAdaptive(SearchSpace space, RbmEsAdaptiveParameters parameters, std::uint64_t seed)
    : Optimizer(std::move(space), seed),
      parameters_(validated(parameters)),
      rbm_(rbm_config(this->space().dimension(), parameters_)) {
  const SearchSpace& s = this->space();
  const double d = static_cast<double>(s.dimension());
  lambda_ = parameters_.offspring > 0 ? parameters_.offspring : 4 + static_cast<int>(std::floor(3.0 * std::log(d)));
  mu_ = parameters_.parents > 0 ? parameters_.parents : lambda_ / 2;
  if (mu_ >= lambda_)
    throw ConfigError(std::string(kName) + ".parents", std::to_string(mu_),
                      "must be < offspring (" + std::to_string(lambda_) + ")");
  // CMA-ES's log-rank weights and its formulas for the step-size path (Hansen, "The CMA Evolution Strategy: A
  // Tutorial", 2016), and sep-CMA-ES's rank-mu rate for the diagonal (Ros and Hansen, PPSN 2008).
  weights_.resize(mu_);
  for (int k = 0; k < mu_; ++k) weights_[k] = std::log((lambda_ + 1) / 2.0) - std::log(k + 1.0);
  weights_ /= weights_.sum();
  mu_eff_ = 1.0 / weights_.squaredNorm();
  path_rate_ = parameters_.step_path_rate > 0 ? parameters_.step_path_rate : (mu_eff_ + 2.0) / (d + mu_eff_ + 5.0);
  damping_ = parameters_.step_damping > 0
                 ? parameters_.step_damping
                 : 1.0 + 2.0 * std::max(0.0, std::sqrt((mu_eff_ - 1.0) / (d + 1.0)) - 1.0) + path_rate_;
  if (parameters_.scale_rate >= 0.0) {
    scale_rate_ = parameters_.scale_rate;
  } else {
    const double c1 = 2.0 / ((d + 1.3) * (d + 1.3) + mu_eff_);
    const double cmu = std::min(1.0 - c1, 2.0 * (mu_eff_ - 2.0 + 1.0 / mu_eff_) / ((d + 2.0) * (d + 2.0) + mu_eff_));
    scale_rate_ = std::clamp((d + 2.0) / 3.0 * cmu, 0.0, 1.0);
  }
  learning_rate_ =
      parameters_.learning_rate > 0 ? parameters_.learning_rate : (1.0 - parameters_.momentum) * path_rate_;
  chi_d_ = std::sqrt(d) * (1.0 - 1.0 / (4.0 * d) + 1.0 / (21.0 * d * d));

  rbm_.initialize(rng(), parameters_.weight_init_sd);
  mean_ = 0.5 * (s.init_lower + s.init_upper);
  scales_ = parameters_.initial_scale * (s.init_upper - s.init_lower);
  sigma_ = 1.0;
  initial_step_ = scales_.maxCoeff();
  max_steps_ = parameters_.max_scale * scales_;
  path_ = Eigen::VectorXd::Zero(s.dimension());
}

nlohmann::json RbmEsAdaptive::parameters() const {
  nlohmann::json j = parameters_.to_json();
  j["offspring"] = lambda_;
  j["parents"] = mu_;
  j["step_path_rate"] = path_rate_;
  j["step_damping"] = damping_;
  j["scale_rate"] = scale_rate_;
  j["learning_rate"] = learning_rate_;
  return j;
}

Eigen::VectorXd RbmEsAdaptive::to_frame(const Genotype& x) const { return (x - mean_).cwiseQuotient(sigma_ * scales_); }

Population RbmEsAdaptive::do_ask() {
  Population out;
  out.reserve(static_cast<std::size_t>(lambda_));
  const Eigen::Index d = space().dimension();
  asked_.resize(lambda_, d);
  if (parents_.rows() == 0) {
    noise_.resize(0, d);  // the uniform first population has no model noise
    for (int k = 0; k < lambda_; ++k) {
      out.push_back(sample_initial_region());
      asked_.row(k) = out.back().transpose();
    }
    return out;
  }
  Eigen::MatrixXd chains(lambda_, d);
  for (int k = 0; k < lambda_; ++k)
    chains.row(k) = parents_.row(static_cast<Eigen::Index>(rng().below(static_cast<std::uint64_t>(mu_))));
  Eigen::MatrixXd hidden, means;
  for (int step = 0; step < parameters_.gibbs_steps; ++step) rbm_.gibbs_step(chains, hidden, rng());
  // The last visible step drew chains = (c + W h) + sqrt(model_variance) * noise: the noise is what the step
  // size is adapted on, as CMA-ES adapts sigma on its standard-normal samples.
  rbm_.visible_mean(hidden, means);
  noise_ = (chains - means) / std::sqrt(parameters_.model_variance);
  const Eigen::RowVectorXd step = (sigma_ * scales_).transpose();
  for (int k = 0; k < lambda_; ++k) {
    out.push_back(space().clip(mean_ + chains.row(k).cwiseProduct(step).transpose()));
    asked_.row(k) = out.back().transpose();
  }
  return out;
}

void RbmEsAdaptive::do_tell(const Population& candidates, const std::vector<double>& fitness) {
  if (candidates.empty()) return;
  const Eigen::Index d = space().dimension();
  std::vector<std::size_t> order(candidates.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return fitness[a] < fitness[b]; });
  const int selected = std::min(static_cast<int>(order.size()), mu_);
  Eigen::VectorXd w = weights_.head(selected);
  w /= w.sum();

  // The model noise of the candidates told, when they are the ones asked; otherwise (candidates of the
  // caller's own) their frame coordinates stand in for it.
  bool as_asked = asked_.rows() == static_cast<Eigen::Index>(candidates.size());
  for (std::size_t k = 0; as_asked && k < candidates.size(); ++k)
    as_asked = asked_.row(static_cast<Eigen::Index>(k)) == candidates[k].transpose();
  const bool adapt = parents_.rows() > 0;  // the uniform first population carries no step to learn from

  Eigen::VectorXd step_mean = Eigen::VectorXd::Zero(d), noise_mean = Eigen::VectorXd::Zero(d),
                  noise_square = Eigen::VectorXd::Zero(d);
  for (int k = 0; k < selected; ++k) {
    const Genotype& x = candidates[order[static_cast<std::size_t>(k)]];
    step_mean += w[k] * (x - mean_);
    if (!adapt) continue;
    const Eigen::VectorXd e = as_asked && noise_.rows() > 0
                                  ? Eigen::VectorXd(noise_.row(static_cast<Eigen::Index>(order[k])).transpose())
                                  : Eigen::VectorXd(to_frame(x) / std::sqrt(parameters_.model_variance));
    noise_mean += w[k] * e;
    noise_square += w[k] * e.cwiseAbs2();
  }
  mean_ += parameters_.mean_rate * step_mean;
  if (adapt) {
    // Cumulative step-size adaptation on the weighted model noise of the selected: under random selection
    // sqrt(mu_eff) * noise_mean ~ N(0, I), so |path| is compared with E|N(0, I)|.
    const double mu_eff = 1.0 / w.squaredNorm();
    path_ = (1.0 - path_rate_) * path_ + std::sqrt(path_rate_ * (2.0 - path_rate_) * mu_eff) * noise_mean;
    sigma_ *= std::exp(std::min(1.0, path_rate_ / damping_ * (path_.norm() / chi_d_ - 1.0)));
    // Separable variance scaling: d_i^2 follows the weighted second moment of the selected noise (1 when
    // selection is blind), so coordinates selected for smaller steps shrink.
    scales_ =
        scales_.cwiseProduct(((1.0 - scale_rate_) * Eigen::VectorXd::Ones(d) + scale_rate_ * noise_square).cwiseSqrt());
    // A coordinate the fitness ignores (or rewards without end, as a saturating unit) gets no selection
    // pressure against growth; its step stops at max_scale times the initial one.
    if (parameters_.max_scale > 0) scales_ = scales_.cwiseMin(max_steps_ / sigma_);
  }

  // The model is kept in the frame: the selected, re-expressed around the new mean in the new step sizes, are
  // what CD learns; the RBM's parameters stay in frame units, so the model follows the search at the pace of
  // the frame.
  parents_.resize(selected, d);
  for (int k = 0; k < selected; ++k)
    parents_.row(k) = to_frame(candidates[order[static_cast<std::size_t>(k)]]).transpose();
  CdSettings cd;
  cd.learning_rate = learning_rate_;
  cd.momentum = parameters_.momentum;
  cd.weight_decay = parameters_.weight_decay;
  cd.max_gradient_norm = parameters_.max_gradient_norm;
  cd.gradient_scale = parameters_.model_variance;
  try {
    for (int u = 0; u < parameters_.cd_updates; ++u) rbm_.cd_update(parents_, cd, rng());
  } catch (const RbmNumericalError& e) {
    throw RbmNumericalError(std::string(kName) + " generation " + std::to_string(generation_ + 1) + ": " + e.what(),
                            e.update(), e.parameter());
  }
  // The mean is the frame's business: CD on a handful of parents drifts c + W h away from them, and a
  // constant offset in the sampler biases every step (and with it the step-size path). So the model is
  // re-centred: the mean of its reconstructions of the parents, c + W p(h | parent), is set to their mean.
  Eigen::MatrixXd p, reconstruction;
  rbm_.hidden_probabilities(parents_, p);
  if (parameters_.recentre) {
    rbm_.visible_mean(p, reconstruction);
    rbm_.set_visible_bias(rbm_.visible_bias() +
                          (parents_.colwise().mean() - reconstruction.colwise().mean()).transpose());
  }
  hidden_activity_ = 2.0 * p.array().min(1.0 - p.array()).mean();
  ++generation_;
  if (!(sigma_ * scales_.maxCoeff() >= parameters_.min_step * initial_step_)) stop(StopReason::tolx);
}

nlohmann::json RbmEsAdaptive::do_save_state() const {
  return {{"generation", generation_},
          {"rbm", rbm_.to_json()},
          {"mean", vector_to_json(mean_)},
          {"sigma", double_to_json(sigma_)},
          {"scales", vector_to_json(scales_)},
          {"path", vector_to_json(path_)},
          {"hidden_activity", double_to_json(hidden_activity_)},
          {"parents", matrix_to_json(parents_)},
          {"noise", matrix_to_json(noise_)},
          {"asked", matrix_to_json(asked_)}};
}

void RbmEsAdaptive::do_load_state(const nlohmann::json& state) {
  const Eigen::Index d = space().dimension();
  GaussianBernoulliRbm rbm = GaussianBernoulliRbm::from_json(state.at("rbm"));
  if (rbm.visible() != d || rbm.hidden() != parameters_.hidden)
    throw StateError(name() + ": the saved RBM is " + std::to_string(rbm.visible()) + "x" +
                     std::to_string(rbm.hidden()) + ", the parameters want " + std::to_string(d) + "x" +
                     std::to_string(parameters_.hidden));
  Eigen::VectorXd mean = vector_from_json(state.at("mean"), "mean");
  Eigen::VectorXd scales = vector_from_json(state.at("scales"), "scales");
  Eigen::VectorXd path = vector_from_json(state.at("path"), "path");
  Eigen::MatrixXd parents = matrix_from_json(state.at("parents"), "parents");
  Eigen::MatrixXd noise = matrix_from_json(state.at("noise"), "noise");
  Eigen::MatrixXd asked = matrix_from_json(state.at("asked"), "asked");
  if (mean.size() != d || scales.size() != d || path.size() != d)
    throw StateError(name() + ": saved mean, scales or path has the wrong size");
  for (const Eigen::MatrixXd* m : {&parents, &noise, &asked})
    if (m->rows() > 0 && m->cols() != d)
      throw StateError(name() + ": saved parents, noise or asked have the wrong width");
  // ask() draws parents by index below mu and matches the told candidates against asked, row by row.
  state_checks::require(parents.rows() == 0 || parents.rows() == mu_, name(), "parents",
                        std::to_string(parents.rows()) + " rows", "must be 0 or mu = " + std::to_string(mu_));
  for (const auto& [m, field] : {std::pair{&noise, "noise"}, std::pair{&asked, "asked"}})
    state_checks::require(m->rows() == 0 || m->rows() == lambda_, name(), field, std::to_string(m->rows()) + " rows",
                          "must be 0 or lambda = " + std::to_string(lambda_));
  const double sigma = double_from_json(state.at("sigma"), "sigma");
  const double hidden_activity = double_from_json(state.at("hidden_activity"), "hidden_activity");
  using state_checks::Sign;
  state_checks::require(std::isfinite(sigma) && sigma > 0.0, name(), "sigma", value_text(sigma),
                        "must be finite and > 0");
  state_checks::require(hidden_activity >= 0.0 && hidden_activity <= 1.0, name(), "hidden_activity",
                        value_text(hidden_activity), "must be in [0, 1]");
  state_checks::require_finite(mean, name(), "mean");
  state_checks::require_finite(scales, name(), "scales", Sign::positive);
  state_checks::require_finite(path, name(), "path");
  state_checks::require_finite(parents, name(), "parents");
  state_checks::require_finite(noise, name(), "noise");
  state_checks::require_finite(asked, name(), "asked");
  generation_ = count_from_json(state.at("generation"), "generation");
  sigma_ = sigma;
  hidden_activity_ = hidden_activity;
  rbm_ = std::move(rbm);
  mean_ = std::move(mean);
  scales_ = std::move(scales);
  path_ = std::move(path);
  parents_ = std::move(parents);
  noise_ = std::move(noise);
  asked_ = std::move(asked);
}

OptimizerInfo rbm_es_adaptive_info() {
  return {kName, "RBM-ES in a frame adapted by CMA-ES-style mean, step-size path and separable scales (ours)",
          [](const SearchSpace& space, const nlohmann::json& p, std::uint64_t seed) -> std::unique_ptr<Optimizer> {
            return std::make_unique<RbmEsAdaptive>(space, RbmEsAdaptiveParameters::from_json(kName, p), seed);
          }};
}

}  // namespace compctl
