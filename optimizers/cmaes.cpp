#include "cmaes.hpp"

#include "detail/state_checks.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <compctl/core/error.hpp>
#include <compctl/core/fields.hpp>
#include <compctl/core/json.hpp>
#include <limits>
#include <numeric>
#include <stdexcept>

namespace compctl {
namespace {

// Restarts stop growing the population here: beyond it one generation's samples (n x lambda doubles)
// would no longer fit comfortably in memory.
constexpr double kMaxSamples = 1e8;
constexpr double kMaxLambda = 1e6;

// Refuses, before anything is allocated, a dimension and population whose matrices cannot fit in memory: the full
// covariance keeps about five n x n matrices (C, B, B*D, the eigensolver's two), every variant three n x lambda
// sample matrices.
void require_cmaes_memory(Eigen::Index n, double lambda, bool separable, const std::string& name) {
  const double dim = static_cast<double>(n);
  const double bytes = 8.0 * ((separable ? 4.0 * dim : 5.0 * dim * dim) + 3.0 * dim * lambda);
  require_memory(bytes, name + ".dimension, " + name + ".popsize", std::to_string(n) + ", " + value_text(lambda),
                 separable ? "choose a smaller population (popsize)"
                           : "sep-cma-es keeps a diagonal covariance, its memory linear in the dimension");
}

double median_of(std::vector<double> v) {
  const std::size_t mid = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(mid), v.end());
  double m = v[mid];
  if (v.size() % 2 == 0) m = 0.5 * (m + *std::max_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(mid)));
  return m;
}

double median_between(const std::deque<double>& d, std::size_t begin, std::size_t end) {
  return median_of(std::vector<double>(d.begin() + static_cast<std::ptrdiff_t>(begin),
                                       d.begin() + static_cast<std::ptrdiff_t>(end)));
}

void push_capped(std::deque<double>& d, double value, std::size_t cap) {
  d.push_back(value);
  while (d.size() > cap) d.pop_front();
}

nlohmann::json deque_to_json(const std::deque<double>& d) {
  nlohmann::json j = nlohmann::json::array();
  for (double v : d) j.push_back(double_to_json(v));
  return j;
}

std::deque<double> deque_from_json(const nlohmann::json& j, const std::string& field) {
  if (!j.is_array()) throw StateError("'" + field + "' must be an array");
  std::deque<double> d;
  for (const auto& v : j) d.push_back(double_from_json(v, field));
  return d;
}

// Bitwise equality that also accepts NaN for NaN (a candidate is compared with itself).
bool same_candidate(const Genotype& a, const Genotype& b) {
  if (a.size() != b.size()) return false;
  for (Eigen::Index i = 0; i < a.size(); ++i)
    if (!(a[i] == b[i] || (std::isnan(a[i]) && std::isnan(b[i])))) return false;
  return true;
}

const char* regime_name(int regime) {
  static const char* names[] = {"first", "small", "large"};
  return names[regime];
}

}  // namespace

CmaesStrategy CmaesStrategy::make(Eigen::Index n_index, int lambda, int mu, bool active, bool separable) {
  if (n_index < 1 || mu < 1 || mu > lambda)
    throw std::invalid_argument("CmaesStrategy: need n >= 1 and 1 <= mu <= lambda, got n = " + std::to_string(n_index) +
                                ", mu = " + std::to_string(mu) + ", lambda = " + std::to_string(lambda));
  const double n = static_cast<double>(n_index);
  CmaesStrategy s;
  s.lambda = lambda;
  s.mu = mu;

  // Tutorial weights w'_i = ln((lambda + 1) / 2) - ln i. A mu other than floor(lambda / 2) gets the
  // classic ln(mu + 1/2) - ln i for its positive part; the negative part keeps the tutorial's form.
  const double half = (lambda + 1) / 2.0;
  const double reference = mu == lambda / 2 ? half : mu + 0.5;
  Eigen::VectorXd raw(lambda);
  for (int i = 0; i < lambda; ++i)
    raw[i] = i < mu ? std::log(reference) - std::log(i + 1.0) : std::min(0.0, std::log(half) - std::log(i + 1.0));
  s.weights = Eigen::VectorXd::Zero(lambda);
  s.weights.head(mu) = raw.head(mu) / raw.head(mu).sum();
  s.mueff = 1.0 / s.weights.head(mu).squaredNorm();

  // pycma's defaults (sigma_adaptation.py, options_parameters.py): cs of Hansen's earlier papers, c1
  // scaled by min(1, lambda / 6), cmu with the rank-mu offset 1/4.
  const double mueff = s.mueff;
  s.cc = (4.0 + mueff / n) / (n + 4.0 + 2.0 * mueff / n);
  s.cs = (mueff + 2.0) / (n + mueff + 3.0);
  s.damps = 1.0 + 2.0 * std::max(0.0, std::sqrt((mueff - 1.0) / (n + 1.0)) - 1.0) + s.cs;
  s.c1 = 2.0 / ((n + 1.3) * (n + 1.3) + mueff) * std::min(1.0, lambda / 6.0);
  s.cmu = std::min(1.0 - s.c1, 2.0 * (0.25 + mueff + 1.0 / mueff - 2.0) / ((n + 2.0) * (n + 2.0) + mueff));
  if (separable) {
    // Ros & Hansen 2008: a diagonal model has n, not n^2 / 2, free parameters to learn.
    const double factor = (n + 2.0) / 3.0;
    s.c1 = std::min(1.0, s.c1 * factor);
    s.cmu = std::min(1.0 - s.c1, s.cmu * factor);
  }
  s.cmu = std::max(0.0, s.cmu);

  if (active && s.cmu > 0.0 && lambda > mu) {
    const Eigen::VectorXd negative = raw.tail(lambda - mu);
    const double sum_abs = -negative.sum();
    if (sum_abs > 0.0) {
      // Tutorial eq. 53: the negative weights sum to -min(alpha_mu, alpha_mueff, alpha_posdef), the last
      // keeping C positive definite.
      const double mueff_minus = sum_abs * sum_abs / negative.squaredNorm();
      const double alpha_mu = 1.0 + s.c1 / s.cmu;
      const double alpha_mueff = 1.0 + 2.0 * mueff_minus / (mueff + 2.0);
      const double alpha_posdef = (1.0 - s.c1 - s.cmu) / (n * s.cmu);
      const double total = std::max(0.0, std::min({alpha_mu, alpha_mueff, alpha_posdef}));
      s.weights.tail(lambda - mu) = negative * (total / sum_abs);
    }
  }
  s.chi_n = std::sqrt(n) * (1.0 - 1.0 / (4.0 * n) + 1.0 / (21.0 * n * n));
  s.eigen_gap = 1.0 / ((s.c1 + s.cmu) * n * 10.0);
  return s;
}

Cmaes::Cmaes(SearchSpace space, CmaesParameters parameters, std::uint64_t seed, std::string name)
    : Optimizer(std::move(space), seed),
      name_(std::move(name)),
      parameters_(parameters.resolved(this->space(), name_)),
      transform_(this->space().lower, this->space().upper),
      n_(this->space().dimension()) {
  require_cmaes_memory(n_, *parameters_.popsize, parameters_.separable, name_);
  start_run(*parameters_.popsize, *parameters_.mu, *parameters_.sigma0, 0);
}

int Cmaes::mu_for(int lambda) const {
  const int lambda0 = *parameters_.popsize, mu0 = *parameters_.mu;
  if (mu0 == lambda0 / 2) return lambda / 2;
  const double scaled = std::floor(static_cast<double>(mu0) * lambda / lambda0);
  return std::clamp(static_cast<int>(scaled), 1, lambda);
}

double Cmaes::condition() const {
  const double ratio = d_.maxCoeff() / d_.minCoeff();
  return ratio * ratio;
}

void Cmaes::start_run(int lambda, int mu, double sigma, std::uint64_t max_generations) {
  strategy_ = CmaesStrategy::make(n_, lambda, mu, parameters_.active, parameters_.separable);
  mean_ = transform_.from_box(sample_initial_region());
  sigma_ = sigma;
  if (parameters_.separable) {
    c_ = Eigen::MatrixXd::Ones(n_, 1);
    b_.resize(0, 0);
    bd_.resize(0, 0);
  } else {
    c_ = Eigen::MatrixXd::Identity(n_, n_);
    b_ = Eigen::MatrixXd::Identity(n_, n_);
    bd_ = Eigen::MatrixXd::Identity(n_, n_);
  }
  d_ = Eigen::VectorXd::Ones(n_);
  pc_ = Eigen::VectorXd::Zero(n_);
  ps_ = Eigen::VectorXd::Zero(n_);
  generation_ = 0;
  eigen_generation_ = 0;
  run_evaluations_ = 0;
  max_generations_ = max_generations;
  best_history_.clear();
  stagnation_best_.clear();
  stagnation_median_.clear();
  flat_count_ = 0;
  degenerate_ = false;
  pending_ = false;
}

void Cmaes::realize_candidates() {
  if (parameters_.separable)
    y_ = d_.asDiagonal() * z_;
  else
    y_.noalias() = bd_ * z_;
  asked_.resize(static_cast<std::size_t>(z_.cols()));
  for (Eigen::Index k = 0; k < z_.cols(); ++k) {
    const Eigen::VectorXd x = mean_ + sigma_ * y_.col(k);
    asked_[static_cast<std::size_t>(k)] = transform_.to_box(x);
  }
  pending_ = true;
}

Population Cmaes::do_ask() {
  z_.resize(n_, strategy_.lambda);
  Rng& r = rng();
  for (Eigen::Index k = 0; k < z_.cols(); ++k)
    for (Eigen::Index i = 0; i < n_; ++i) z_(i, k) = r.normal();
  realize_candidates();
  return asked_;
}

void Cmaes::do_tell(const Population& candidates, const std::vector<double>& fitness) {
  if (!pending_) throw std::invalid_argument(name_ + ": tell() without a preceding ask()");
  if (candidates.size() != asked_.size())
    throw std::invalid_argument(name_ + ": tell() got " + std::to_string(candidates.size()) +
                                " candidates, ask() returned " + std::to_string(asked_.size()));
  for (std::size_t k = 0; k < candidates.size(); ++k)
    if (!same_candidate(candidates[k], asked_[k]))
      throw std::invalid_argument(name_ + ": tell() got candidate " + std::to_string(k) +
                                  ", which is not the one ask() returned there");
  pending_ = false;

  const CmaesStrategy& s = strategy_;
  const int lambda = s.lambda;
  const double n = static_cast<double>(n_);
  ++generation_;
  run_evaluations_ += static_cast<std::uint64_t>(lambda);

  // Ties keep the order asked, so the ranking (and the run) does not depend on the sort algorithm.
  std::vector<int> order(static_cast<std::size_t>(lambda));
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    return fitness[static_cast<std::size_t>(a)] < fitness[static_cast<std::size_t>(b)];
  });
  std::vector<double> sorted(static_cast<std::size_t>(lambda));
  for (int j = 0; j < lambda; ++j) sorted[static_cast<std::size_t>(j)] = fitness[static_cast<std::size_t>(order[j])];

  // Recombination. Since y_k = B D z_k, C^(-1/2) y_w = B z_w: no inverse square root is needed.
  Eigen::VectorXd y_w = Eigen::VectorXd::Zero(n_), z_w = Eigen::VectorXd::Zero(n_);
  for (int j = 0; j < s.mu; ++j) {
    y_w += s.weights[j] * y_.col(order[static_cast<std::size_t>(j)]);
    z_w += s.weights[j] * z_.col(order[static_cast<std::size_t>(j)]);
  }
  mean_ += sigma_ * y_w;

  // Cumulative step-size adaptation path and the stalled rank-one path (hsig on the squared length, as pycma).
  if (parameters_.separable)
    ps_ = (1.0 - s.cs) * ps_ + std::sqrt(s.cs * (2.0 - s.cs) * s.mueff) * z_w;
  else
    ps_ = (1.0 - s.cs) * ps_ + std::sqrt(s.cs * (2.0 - s.cs) * s.mueff) * (b_ * z_w);
  const double g = static_cast<double>(generation_);
  const bool hsig = ps_.squaredNorm() / n / (1.0 - std::pow(1.0 - s.cs, 2.0 * g)) < 2.0 + 4.0 / (n + 1.0);
  pc_ = (1.0 - s.cc) * pc_;
  if (hsig) pc_ += std::sqrt(s.cc * (2.0 - s.cc) * s.mueff) * y_w;

  // Covariance: decay, rank-one, rank-mu with the active part's weights rescaled by n / ||C^(-1/2) y||^2
  // (tutorial eq. 46), which bounds each negative contribution whatever the sample's length.
  const double c1a = s.c1 * (1.0 - (hsig ? 0.0 : s.cc * (2.0 - s.cc)));
  const double decay = 1.0 - c1a - s.cmu * s.weights.sum();
  std::vector<double> w(static_cast<std::size_t>(lambda));
  int positive = 0, negative = 0;
  for (int j = 0; j < lambda; ++j) {
    double wj = s.weights[j];
    if (wj < 0.0) {
      const double len2 = z_.col(order[static_cast<std::size_t>(j)]).squaredNorm();
      wj = len2 > 0.0 ? wj * n / len2 : 0.0;
    }
    w[static_cast<std::size_t>(j)] = wj;
    if (wj > 0.0) ++positive;
    if (wj < 0.0) ++negative;
  }
  if (parameters_.separable) {
    Eigen::VectorXd rank_mu = Eigen::VectorXd::Zero(n_);
    for (int j = 0; j < lambda; ++j)
      if (w[static_cast<std::size_t>(j)] != 0.0)
        rank_mu += w[static_cast<std::size_t>(j)] * y_.col(order[static_cast<std::size_t>(j)]).cwiseAbs2();
    c_.col(0) = decay * c_.col(0) + s.c1 * pc_.cwiseAbs2() + s.cmu * rank_mu;
  } else {
    // Symmetric rank-k updates on the lower triangle (half the work of a general product), then mirrored.
    Eigen::MatrixXd up(n_, positive), down(n_, negative);
    for (int j = 0, p = 0, q = 0; j < lambda; ++j) {
      const double wj = w[static_cast<std::size_t>(j)];
      if (wj > 0.0) up.col(p++) = std::sqrt(wj) * y_.col(order[static_cast<std::size_t>(j)]);
      if (wj < 0.0) down.col(q++) = std::sqrt(-wj) * y_.col(order[static_cast<std::size_t>(j)]);
    }
    c_ *= decay;
    c_.selfadjointView<Eigen::Lower>().rankUpdate(pc_, s.c1);
    if (positive > 0) c_.selfadjointView<Eigen::Lower>().rankUpdate(up, s.cmu);
    if (negative > 0) c_.selfadjointView<Eigen::Lower>().rankUpdate(down, -s.cmu);
    c_.triangularView<Eigen::StrictlyUpper>() = c_.transpose();
  }

  // pycma caps the log step-size change at 1 per generation.
  sigma_ *= std::exp(std::min(1.0, s.cs / s.damps * (ps_.norm() / s.chi_n - 1.0)));

  // Flat fitness: the best and the ceil(lambda / 4)-th candidate tie; widen the search (pycma).
  const std::size_t flat_index =
      std::min(static_cast<std::size_t>(lambda - 1), static_cast<std::size_t>(std::floor(0.1 + lambda / 4.0)));
  if (sorted[0] == sorted[flat_index]) {
    ++flat_count_;
    sigma_ *= std::exp(0.2 + s.cs / s.damps);
  } else {
    flat_count_ = 0;
  }

  if (parameters_.separable) {
    d_ = c_.col(0).cwiseMax(0.0).cwiseSqrt();
    if (!(c_.col(0).minCoeff() > 0.0)) degenerate_ = true;
  } else if (g - static_cast<double>(eigen_generation_) > s.eigen_gap) {
    update_eigensystem();
  }

  push_capped(best_history_, sorted[0],
              10 + static_cast<std::size_t>(std::ceil(30.0 * n / static_cast<double>(lambda))));
  const auto window = static_cast<std::size_t>(*parameters_.tolstagnation);
  push_capped(stagnation_best_, sorted[0], window);
  push_capped(stagnation_median_, median_of(sorted), window);

  const StopReason reason = check_stop(sorted);
  if (reason != StopReason::none) end_run(reason);
}

void Cmaes::update_eigensystem() {
  eigen_generation_ = generation_;
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> solver(c_);
  if (solver.info() != Eigen::Success || !solver.eigenvalues().allFinite() ||
      !(solver.eigenvalues().minCoeff() > 0.0)) {
    // Keep sampling from the last good decomposition; the condition criterion ends the run.
    degenerate_ = true;
    return;
  }
  b_ = solver.eigenvectors();
  d_ = solver.eigenvalues().cwiseSqrt();
  bd_ = b_ * d_.asDiagonal();
}

StopReason Cmaes::check_stop(const std::vector<double>& sorted) {
  const CmaesParameters& p = parameters_;
  if (!std::isfinite(sigma_) || !(sigma_ > 0.0) || !mean_.allFinite() || !c_.allFinite() || !pc_.allFinite() ||
      !ps_.allFinite())
    return StopReason::optimizer_failed;

  if (sorted.back() - sorted.front() < p.tolfun) {
    const auto [lo, hi] = std::minmax_element(best_history_.begin(), best_history_.end());
    if (*hi - *lo < p.tolfun) return StopReason::tolfun;
  }
  if (flat_count_ > p.tolflatfitness) return StopReason::tolfun;

  const Eigen::VectorXd diag = p.separable ? Eigen::VectorXd(c_.col(0)) : Eigen::VectorXd(c_.diagonal());
  bool narrow = true;
  for (Eigen::Index i = 0; i < n_ && narrow; ++i)
    narrow = sigma_ * std::max(std::abs(pc_[i]), std::sqrt(std::max(0.0, diag[i]))) < p.tolx;
  if (narrow) return StopReason::tolx;

  // No effect: a tenth of a standard deviation along the principal axis g mod n, or a fifth along any
  // coordinate, no longer moves the mean (pycma's noeffectaxis / noeffectcoord).
  const Eigen::Index axis = static_cast<Eigen::Index>(generation_ % static_cast<std::uint64_t>(n_));
  if (p.separable) {
    if (mean_[axis] + 0.1 * sigma_ * d_[axis] == mean_[axis]) return StopReason::no_effect;
  } else {
    const Eigen::VectorXd moved = mean_ + (0.1 * sigma_ * d_[axis]) * b_.col(axis);
    if (moved == mean_) return StopReason::no_effect;
  }
  for (Eigen::Index i = 0; i < n_; ++i)
    if (mean_[i] + 0.2 * sigma_ * std::sqrt(std::max(0.0, diag[i])) == mean_[i]) return StopReason::no_effect;

  if (degenerate_ || condition() > p.tolconditioncov) return StopReason::condition;

  // Stagnation: over the last tolstagnation generations, the newer half's median of both the best and the
  // median fitness is no better than the older half's.
  const auto window = static_cast<std::size_t>(*p.tolstagnation);
  if (stagnation_best_.size() >= window) {
    const std::size_t half = window / 2;
    const bool best_stalled =
        median_between(stagnation_best_, window - half, window) >= median_between(stagnation_best_, 0, half);
    const bool median_stalled =
        median_between(stagnation_median_, window - half, window) >= median_between(stagnation_median_, 0, half);
    if (best_stalled && median_stalled) return StopReason::stagnation;
  }

  // A BIPOP small-regime run has a budget of its own; it never ends the whole optimisation (see end_run).
  if (max_generations_ > 0 && generation_ >= max_generations_) return StopReason::max_generations;
  return StopReason::none;
}

void Cmaes::end_run(StopReason reason) {
  last_run_stop_ = reason;
  if (regime_ == Regime::large)
    large_budget_ += run_evaluations_;
  else
    small_budget_ += run_evaluations_;
  ++run_index_;
  const CmaesParameters& p = parameters_;
  // As in pycma's fmin: small BIPOP runs do not count against max_restarts, so only a run of the first or
  // the large regime can end the optimisation.
  if (p.restarts == CmaesRestarts::none || run_index_ - small_runs_ > p.max_restarts) {
    stop(reason);
    return;
  }
  const double lambda0 = *p.popsize;
  const double multiplier = std::pow(p.incpopsize, run_index_ - small_runs_);
  double sigma = *p.sigma0;
  double lambda = std::floor(lambda0 * multiplier);
  std::uint64_t max_generations = 0;
  Regime regime = Regime::large;
  if (p.restarts == CmaesRestarts::bipop && small_budget_ < large_budget_) {
    // Hansen 2009 / pycma: a local run with sigma0 * 10^(-2U) and lambda0 * (large multiplier)^(U^2),
    // limited to half the large regime's budget so far.
    const double u_sigma = rng().uniform();
    const double u_popsize = rng().uniform();
    ++small_runs_;
    const double small_multiplier = std::pow(p.incpopsize, run_index_ - small_runs_);
    sigma *= std::pow(0.01, u_sigma);
    lambda = std::floor(lambda0 * std::pow(small_multiplier, u_popsize * u_popsize));
    max_generations =
        std::max<std::uint64_t>(1, static_cast<std::uint64_t>(0.5 * static_cast<double>(large_budget_) / lambda));
    regime = Regime::small;
  }
  if (lambda > kMaxLambda || lambda * static_cast<double>(n_) > kMaxSamples) {
    stop(reason);
    return;
  }
  const int new_lambda = std::max(2, static_cast<int>(lambda));
  start_run(new_lambda, mu_for(new_lambda), sigma, max_generations);
  regime_ = regime;
}

nlohmann::json Cmaes::do_save_state() const {
  nlohmann::json run = {{"lambda", strategy_.lambda},
                        {"mu", strategy_.mu},
                        {"mean", vector_to_json(mean_)},
                        {"sigma", double_to_json(sigma_)},
                        {"C", matrix_to_json(c_)},
                        {"B", matrix_to_json(b_)},
                        {"D", vector_to_json(d_)},
                        {"pc", vector_to_json(pc_)},
                        {"ps", vector_to_json(ps_)},
                        {"generation", generation_},
                        {"eigen_generation", eigen_generation_},
                        {"evaluations", run_evaluations_},
                        {"max_generations", max_generations_},
                        {"best_history", deque_to_json(best_history_)},
                        {"stagnation_best", deque_to_json(stagnation_best_)},
                        {"stagnation_median", deque_to_json(stagnation_median_)},
                        {"flat_count", flat_count_},
                        {"degenerate", degenerate_}};
  nlohmann::json restarts = {{"runs", run_index_},
                             {"small_runs", small_runs_},
                             {"regime", regime_name(static_cast<int>(regime_))},
                             {"small_budget", small_budget_},
                             {"large_budget", large_budget_},
                             {"last_run_stop", stop_name(last_run_stop_)}};
  return {{"run", run}, {"restarts", restarts}, {"pending_z", pending_ ? matrix_to_json(z_) : nlohmann::json()}};
}

void Cmaes::do_load_state(const nlohmann::json& state) {
  const nlohmann::json& run = state.at("run");
  const nlohmann::json& restarts = state.at("restarts");
  const auto expect = [&](Eigen::Index rows, Eigen::Index cols, const Eigen::MatrixXd& m, const char* field) {
    state_checks::require_shape(m, rows, cols, name_, field);
  };
  const auto require_state = [&](bool ok, const std::string& field, const std::string& value, const std::string& rule) {
    state_checks::require(ok, name_, field, value, rule);
  };
  const int lambda = run.at("lambda").get<int>(), mu = run.at("mu").get<int>();
  if (lambda < 2 || lambda > kMaxLambda || mu < 1 || mu > lambda)
    throw StateError(name_ + ": saved lambda " + std::to_string(lambda) + " / mu " + std::to_string(mu) +
                     " are invalid (need 2 <= lambda <= " + value_text(kMaxLambda) + ", 1 <= mu <= lambda)");
  require_cmaes_memory(n_, lambda, parameters_.separable, name_);
  CmaesStrategy strategy = CmaesStrategy::make(n_, lambda, mu, parameters_.active, parameters_.separable);
  Eigen::VectorXd mean = vector_from_json(run.at("mean"), "run.mean");
  Eigen::MatrixXd c = matrix_from_json(run.at("C"), "run.C");
  Eigen::MatrixXd b = matrix_from_json(run.at("B"), "run.B");
  Eigen::VectorXd d = vector_from_json(run.at("D"), "run.D");
  Eigen::VectorXd pc = vector_from_json(run.at("pc"), "run.pc");
  Eigen::VectorXd ps = vector_from_json(run.at("ps"), "run.ps");
  expect(n_, 1, mean, "mean");
  expect(n_, parameters_.separable ? 1 : n_, c, "C");
  expect(parameters_.separable ? 0 : n_, parameters_.separable ? 0 : n_, b, "B");
  expect(n_, 1, d, "D");
  expect(n_, 1, pc, "pc");
  expect(n_, 1, ps, "ps");
  Eigen::MatrixXd z;
  const bool pending = !state.at("pending_z").is_null();
  if (pending) {
    z = matrix_from_json(state.at("pending_z"), "pending_z");
    expect(n_, lambda, z, "pending_z");
  }
  // A damaged file can be valid JSON: check what the update equations assume before taking any of it.
  const double sigma = double_from_json(run.at("sigma"), "run.sigma");
  require_state(std::isfinite(sigma) && sigma > 0.0, "run.sigma", value_text(sigma), "must be finite and > 0");
  require_state(mean.allFinite(), "run.mean", "[...]", "must be finite");
  require_state(pc.allFinite() && ps.allFinite(), "run.pc, run.ps", "[...]", "must be finite");
  require_state(d.allFinite() && (d.array() > 0.0).all(), "run.D", "[...]", "must be finite and > 0");
  require_state(c.allFinite() && b.allFinite(), "run.C, run.B", "[...]", "must be finite");
  if (parameters_.separable) {
    require_state((c.array() > 0.0).all(), "run.C", "[...]", "the diagonal covariance must be > 0");
  } else {
    const double scale = c.cwiseAbs().maxCoeff();
    require_state((c - c.transpose()).cwiseAbs().maxCoeff() <= 1e-12 * scale, "run.C", "[...]", "must be symmetric");
    require_state((c.diagonal().array() > 0.0).all(), "run.C", "[...]", "must have a positive diagonal");
  }
  const std::uint64_t generation = count_from_json(run.at("generation"), "run.generation");
  const std::uint64_t eigen_generation = count_from_json(run.at("eigen_generation"), "run.eigen_generation");
  require_state(eigen_generation <= generation, "run.eigen_generation", std::to_string(eigen_generation),
                "must be <= run.generation (" + std::to_string(generation) + ")");
  const std::string regime = restarts.at("regime").get<std::string>();
  if (regime != "first" && regime != "small" && regime != "large")
    throw StateError(name_ + ": unknown restart regime '" + regime + "'");

  strategy_ = std::move(strategy);
  mean_ = std::move(mean);
  sigma_ = sigma;
  c_ = std::move(c);
  b_ = std::move(b);
  d_ = std::move(d);
  bd_ = parameters_.separable ? Eigen::MatrixXd(0, 0) : Eigen::MatrixXd(b_ * d_.asDiagonal());
  pc_ = std::move(pc);
  ps_ = std::move(ps);
  generation_ = generation;
  eigen_generation_ = eigen_generation;
  run_evaluations_ = count_from_json(run.at("evaluations"), "run.evaluations");
  max_generations_ = count_from_json(run.at("max_generations"), "run.max_generations");
  best_history_ = deque_from_json(run.at("best_history"), "run.best_history");
  stagnation_best_ = deque_from_json(run.at("stagnation_best"), "run.stagnation_best");
  stagnation_median_ = deque_from_json(run.at("stagnation_median"), "run.stagnation_median");
  flat_count_ = run.at("flat_count").get<int>();
  degenerate_ = run.at("degenerate").get<bool>();
  run_index_ = restarts.at("runs").get<int>();
  small_runs_ = restarts.at("small_runs").get<int>();
  regime_ = regime == "first" ? Regime::first : regime == "small" ? Regime::small : Regime::large;
  small_budget_ = count_from_json(restarts.at("small_budget"), "restarts.small_budget");
  large_budget_ = count_from_json(restarts.at("large_budget"), "restarts.large_budget");
  last_run_stop_ = stop_from_name(restarts.at("last_run_stop").get<std::string>());
  pending_ = false;
  asked_.clear();
  if (pending) {
    z_ = std::move(z);
    realize_candidates();
  }
}

std::vector<OptimizerInfo> cmaes_infos() {
  struct Variant {
    const char* name;
    const char* summary;
  };
  static const Variant variants[] = {
      {"cma-es", "CMA-ES with active covariance update and IPOP restarts (pycma defaults)"},
      {"cma-es-plain", "CMA-ES with active covariance update, without restarts"},
      {"bipop-cma-es", "CMA-ES with BIPOP restarts (large and small populations interleaved)"},
      {"sep-cma-es", "separable (diagonal) CMA-ES with IPOP restarts, for large dimensions"},
  };
  std::vector<OptimizerInfo> infos;
  for (const Variant& v : variants) {
    const std::string name = v.name;
    infos.push_back(
        {name, v.summary,
         [name](const SearchSpace& space, const nlohmann::json& p, std::uint64_t seed) -> std::unique_ptr<Optimizer> {
           return std::make_unique<Cmaes>(space, CmaesParameters::from_json(name, p, CmaesParameters::preset(name)),
                                          seed, name);
         }});
  }
  return infos;
}

}  // namespace compctl
