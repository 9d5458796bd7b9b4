#include "rbm_es.hpp"

#include "detail/rbm_memory.hpp"
#include "detail/state_checks.hpp"

#include <algorithm>
#include <cmath>
#include <compctl/core/error.hpp>
#include <compctl/core/json.hpp>
#include <numeric>

#include <compctl/core/fields.hpp>

namespace compctl {
namespace {

const char* variant_name(RbmEsVariant v) { return v == RbmEsVariant::paper ? "rbm-es" : "rbm-es-scaled"; }

bool one_of(const std::string& value, std::initializer_list<const char*> allowed) {
  return std::any_of(allowed.begin(), allowed.end(), [&](const char* a) { return value == a; });
}

// Folds x back into [lo, hi] (mirror at each finite bound); a one-sided bound mirrors once.
double reflect(double x, double lo, double hi) {
  if (x >= lo && x <= hi) return x;
  if (std::isfinite(lo) && std::isfinite(hi)) {
    const double width = hi - lo;
    double y = std::fmod(x - lo, 2.0 * width);
    if (y < 0.0) y += 2.0 * width;
    return std::clamp(y <= width ? lo + y : lo + 2.0 * width - y, lo, hi);
  }
  if (x < lo) return std::min(2.0 * lo - x, hi);
  return std::max(2.0 * hi - x, lo);
}

}  // namespace

// ---- parameters ----

// The parameters' one field list (core/fields.hpp): JSON both ways, unknown keys, ranges.
template <typename V>
void visit(RbmEsParameters& p, V&& v) {
  v("parents", p.parents, at_least(1));
  v("offspring", p.offspring);
  v("hidden", p.hidden, Rule{[](double x) { return x >= 1 && x <= 100000; }, "must be in [1, 100000]"});
  v("gibbs_steps", p.gibbs_steps, at_least(1));
  v("variance", p.variance, positive());
  v("learning_rate", p.learning_rate, positive());
  v("momentum", p.momentum, Rule{[](double x) { return x >= 0.0 && x < 1.0; }, "must be in [0, 1)"});
  v("noise_decay", p.noise_decay, Rule{[](double x) { return x > 0.0 && x <= 1.0; }, "must be in (0, 1]"});
  v("initial_noise", p.initial_noise,
    Rule{[](double x) { return std::isfinite(x) && x >= 0.0; },
         "must be finite and >= 0 (or null: the initial region's variance)"});
  v("weight_init_sd", p.weight_init_sd, non_negative());
  v("chain_start", p.chain_start);
  v("cd_updates", p.cd_updates, at_least(0));
  v("cd_steps", p.cd_steps, at_least(1));
  v("visible_bias_init", p.visible_bias_init);
  v("bounds", p.bounds);
  v("weight_decay", p.weight_decay, non_negative());
  v("max_gradient_norm", p.max_gradient_norm,
    Rule{[](double x) { return std::isfinite(x) && x >= 0.0; }, "must be finite and >= 0 (0: off)"});
  v("precision", p.precision,
    EnumNames<RbmPrecision>{{"double", RbmPrecision::double_precision}, {"float", RbmPrecision::single_precision}});
}

void RbmEsParameters::validate(const std::string& owner) const {
  check_fields(*this, owner);
  require(offspring >= parents, owner + ".offspring", offspring, "must be >= parents (comma selection)");
  require(one_of(chain_start, {"random-parent", "cyclic-parent"}), owner + ".chain_start", chain_start,
          "must be random-parent or cyclic-parent");
  require(one_of(visible_bias_init, {"centre", "zero"}), owner + ".visible_bias_init", visible_bias_init,
          "must be centre or zero");
  require(one_of(bounds, {"clip", "reflect"}), owner + ".bounds", bounds, "must be clip or reflect");
}

RbmEsParameters RbmEsParameters::from_json(const std::string& owner, const nlohmann::json& j) {
  RbmEsParameters p;
  read_fields(j, owner, p);
  p.validate(owner);
  return p;
}

nlohmann::json RbmEsParameters::to_json() const {
  nlohmann::json j = fields_to_json(*this);
  // The default precision is not written: the resolved parameters of a double run (in every result file and
  // checkpoint identity) stay what they were before the option existed, so older checkpoints still resume.
  if (precision == RbmPrecision::double_precision) j.erase("precision");
  return j;
}

// ---- the optimiser ----

namespace {
GaussianBernoulliRbmConfig rbm_config(Eigen::Index dimension, const RbmEsParameters& p, RbmEsVariant v) {
  detail::require_rbm_es_memory(dimension, p.hidden, p.offspring, variant_name(v));
  GaussianBernoulliRbmConfig c;
  c.visible = static_cast<int>(dimension);
  c.hidden = p.hidden;
  c.variance = p.variance;
  c.hidden_bias = HiddenBiasConvention::over_variance;  // the paper's p(h | v) = sigmoid((b + v.W) / sigma2)
  return c;
}

// validate() before the members that depend on the parameters are built.
const RbmEsParameters& validated(const RbmEsParameters& p, RbmEsVariant v) {
  p.validate(variant_name(v));
  return p;
}

std::variant<GaussianBernoulliRbm, GaussianBernoulliRbmFloat> make_rbm(const GaussianBernoulliRbmConfig& c,
                                                                       RbmPrecision precision) {
  if (precision == RbmPrecision::single_precision) return GaussianBernoulliRbmFloat(c);
  return GaussianBernoulliRbm(c);
}
}  // namespace

RbmEs::RbmEs(SearchSpace space, RbmEsParameters parameters, std::uint64_t seed, RbmEsVariant variant)
    : Optimizer(std::move(space), seed),
      parameters_(validated(parameters, variant)),
      variant_(variant),
      rbm_(make_rbm(rbm_config(this->space().dimension(), parameters_, variant), parameters_.precision)) {
  const SearchSpace& s = this->space();
  centre_ = 0.5 * (s.init_lower + s.init_upper);
  half_width_ = 0.5 * (s.init_upper - s.init_lower);
  std::visit(
      [&](auto& rbm) {
        using Vector = typename std::decay_t<decltype(rbm)>::Vector;
        rbm.initialize(rng(), parameters_.weight_init_sd);
        if (parameters_.visible_bias_init == "centre")
          rbm.set_visible_bias(Vector(to_model(centre_).template cast<typename Vector::Scalar>()));
      },
      rbm_);
  if (parameters_.initial_noise) {
    noise_ = Eigen::VectorXd::Constant(s.dimension(), *parameters_.initial_noise);
  } else {
    // The variance of the uniform initial region, in model coordinates: width^2 / 12.
    const Eigen::VectorXd width = variant_ == RbmEsVariant::paper ? Eigen::VectorXd(s.init_upper - s.init_lower)
                                                                  : Eigen::VectorXd::Constant(s.dimension(), 2.0);
    noise_ = width.array().square() / 12.0;
  }
}

std::string RbmEs::name() const { return variant_name(variant_); }

const GaussianBernoulliRbm& RbmEs::rbm() const {
  if (const auto* rbm = std::get_if<GaussianBernoulliRbm>(&rbm_)) return *rbm;
  throw std::logic_error(name() + ": the meta-model is in float precision; model() gives it");
}

Eigen::VectorXd RbmEs::to_model(const Genotype& x) const {
  if (variant_ == RbmEsVariant::paper) return x;
  return (x - centre_).cwiseQuotient(half_width_);
}

Genotype RbmEs::from_model(const Eigen::VectorXd& y) const {
  if (variant_ == RbmEsVariant::paper) return y;
  return centre_ + half_width_.cwiseProduct(y);
}

Genotype RbmEs::into_bounds(Genotype x) const {
  const SearchSpace& s = space();
  if (parameters_.bounds == "clip") return s.clip(x);
  for (Eigen::Index i = 0; i < x.size(); ++i) x[i] = reflect(x[i], s.lower[i], s.upper[i]);
  return x;
}

Population RbmEs::do_ask() {
  Population out;
  out.reserve(static_cast<std::size_t>(parameters_.offspring));
  if (parents_.rows() == 0) {
    for (int k = 0; k < parameters_.offspring; ++k) out.push_back(sample_initial_region());
    return out;
  }
  const Eigen::Index n = parameters_.offspring;
  std::visit(
      [&](const auto& rbm) {
        // In the RBM's scalar type; for double every cast below is the matrix itself.
        using Matrix = typename std::decay_t<decltype(rbm)>::Matrix;
        using Vector = typename std::decay_t<decltype(rbm)>::Vector;
        using Scalar = typename Matrix::Scalar;
        Matrix chains(n, parents_.cols());
        for (Eigen::Index k = 0; k < n; ++k) {
          const Eigen::Index parent =
              parameters_.chain_start == "random-parent"
                  ? static_cast<Eigen::Index>(rng().below(static_cast<std::uint64_t>(parents_.rows())))
                  : k % parents_.rows();
          chains.row(k) = parents_.row(parent).template cast<Scalar>();
        }
        Matrix hidden;
        const Vector noise = noise_.template cast<Scalar>();
        for (int step = 0; step < parameters_.gibbs_steps; ++step) rbm.gibbs_step(chains, hidden, rng(), noise);
        for (Eigen::Index k = 0; k < n; ++k)
          out.push_back(into_bounds(from_model(chains.row(k).transpose().template cast<double>())));
      },
      rbm_);
  return out;
}

void RbmEs::do_tell(const Population& candidates, const std::vector<double>& fitness) {
  if (candidates.empty()) return;
  const bool from_model_samples = parents_.rows() > 0;  // the uniform first population used no noise

  std::vector<std::size_t> order(candidates.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return fitness[a] < fitness[b]; });
  const std::size_t selected = std::min(order.size(), static_cast<std::size_t>(parameters_.parents));
  const Eigen::Index d = space().dimension();
  parents_.resize(static_cast<Eigen::Index>(selected), d);
  for (std::size_t k = 0; k < selected; ++k)
    parents_.row(static_cast<Eigen::Index>(k)) = to_model(candidates[order[k]]).transpose();
  population_.resize(static_cast<Eigen::Index>(candidates.size()), d);
  fitness_.resize(static_cast<Eigen::Index>(candidates.size()));
  for (std::size_t k = 0; k < candidates.size(); ++k) {
    population_.row(static_cast<Eigen::Index>(k)) = candidates[k].transpose();
    fitness_[static_cast<Eigen::Index>(k)] = fitness[k];
  }

  // The paper's update is lr * (<v h>_data - <v h>_model) (likewise for the biases). In the RBM's energy
  // (over-variance convention, shared sigma2) the log-likelihood gradient is that difference / sigma2, so
  // gradient_scale = sigma2 gives the paper's rule exactly; decay and clipping apply in the same units.
  CdSettings cd;
  cd.steps = parameters_.cd_steps;
  cd.learning_rate = parameters_.learning_rate;
  cd.momentum = parameters_.momentum;
  cd.weight_decay = parameters_.weight_decay;
  cd.max_gradient_norm = parameters_.max_gradient_norm;
  cd.gradient_scale = parameters_.variance;
  try {
    std::visit(
        [&](auto& rbm) {
          using Matrix = typename std::decay_t<decltype(rbm)>::Matrix;
          const Matrix parents = parents_.template cast<typename Matrix::Scalar>();
          for (int u = 0; u < parameters_.cd_updates; ++u) rbm.cd_update(parents, cd, rng());
        },
        rbm_);
  } catch (const RbmNumericalError& e) {
    throw RbmNumericalError(name() + " generation " + std::to_string(generation_ + 1) + ": " + e.what(), e.update(),
                            e.parameter());
  }
  if (from_model_samples) noise_ *= parameters_.noise_decay;
  ++generation_;
}

nlohmann::json RbmEs::do_save_state() const {
  return {{"variant", variant_name(variant_)},
          {"generation", generation_},
          {"rbm", std::visit([](const auto& rbm) { return rbm.to_json(); }, rbm_)},
          {"noise", vector_to_json(noise_)},
          {"parents", matrix_to_json(parents_)},
          {"population", matrix_to_json(population_)},
          {"fitness", vector_to_json(fitness_)}};
}

void RbmEs::do_load_state(const nlohmann::json& state) {
  const Eigen::Index d = space().dimension();
  const std::string variant = state.at("variant").get<std::string>();
  if (variant != variant_name(variant_))
    throw StateError(name() + ": saved 'variant' = " + variant + ": must be " + variant_name(variant_));
  std::variant<GaussianBernoulliRbm, GaussianBernoulliRbmFloat> rbm =
      parameters_.precision == RbmPrecision::single_precision
          ? decltype(rbm)(GaussianBernoulliRbmFloat::from_json(state.at("rbm")))
          : decltype(rbm)(GaussianBernoulliRbm::from_json(state.at("rbm")));
  const int visible = std::visit([](const auto& r) { return r.visible(); }, rbm);
  const int hidden = std::visit([](const auto& r) { return r.hidden(); }, rbm);
  if (visible != d || hidden != parameters_.hidden)
    throw StateError(name() + ": the saved RBM is " + std::to_string(visible) + "x" + std::to_string(hidden) +
                     ", the parameters want " + std::to_string(d) + "x" + std::to_string(parameters_.hidden));
  Eigen::VectorXd noise = vector_from_json(state.at("noise"), "noise");
  Eigen::MatrixXd parents = matrix_from_json(state.at("parents"), "parents");
  Eigen::MatrixXd population = matrix_from_json(state.at("population"), "population");
  Eigen::VectorXd fitness = vector_from_json(state.at("fitness"), "fitness");
  if (noise.size() != d) throw StateError(name() + ": saved noise has the wrong size");
  if (parents.rows() > 0 && parents.cols() != d) throw StateError(name() + ": saved parents have the wrong width");
  if (population.rows() > 0 && population.cols() != d)
    throw StateError(name() + ": saved population has the wrong width");
  if (fitness.size() != population.rows()) throw StateError(name() + ": saved fitness and population differ in size");
  // noise is a variance per coordinate (0 allowed: initial_noise 0); fitnesses told are finite (kWorstFitness).
  using state_checks::Sign;
  state_checks::require_finite(noise, name(), "noise", Sign::non_negative);
  state_checks::require_finite(parents, name(), "parents");
  state_checks::require_finite(population, name(), "population");
  state_checks::require_finite(fitness, name(), "fitness");
  generation_ = count_from_json(state.at("generation"), "generation");
  rbm_ = std::move(rbm);
  noise_ = std::move(noise);
  parents_ = std::move(parents);
  population_ = std::move(population);
  fitness_ = std::move(fitness);
}

OptimizerInfo rbm_es_info() {
  return {"rbm-es", "RBM-ES (Makukhin 2014): comma ES sampling offspring from an incrementally trained Gaussian RBM",
          [](const SearchSpace& space, const nlohmann::json& p, std::uint64_t seed) -> std::unique_ptr<Optimizer> {
            return std::make_unique<RbmEs>(space, RbmEsParameters::from_json("rbm-es", p), seed, RbmEsVariant::paper);
          }};
}

OptimizerInfo rbm_es_scaled_info() {
  return {"rbm-es-scaled", "RBM-ES on the initial region mapped to [-1, 1]",
          [](const SearchSpace& space, const nlohmann::json& p, std::uint64_t seed) -> std::unique_ptr<Optimizer> {
            return std::make_unique<RbmEs>(space, RbmEsParameters::from_json("rbm-es-scaled", p), seed,
                                           RbmEsVariant::scaled);
          }};
}

}  // namespace compctl
