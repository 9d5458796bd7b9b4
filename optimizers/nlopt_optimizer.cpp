#include "nlopt_optimizer.hpp"

#include "detail/state_checks.hpp"

#include <nlopt.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <compctl/core/error.hpp>
#include <compctl/core/json.hpp>
#include <cstdio>
#include <stdexcept>

#include <compctl/core/fields.hpp>
#include <compctl/core/hash.hpp>
#include "nlopt_run.hpp"

namespace compctl {
namespace {

// Every derivative-free algorithm of NLopt 2.7 that works without constraints. Left out: LD_*/GD_* (they need
// gradients), LN_AUGLAG*/AUGLAG* (penalty wrappers for constrained problems: without constraints they are
// their local optimiser), G_MLSL/G_MLSL_LDS (the same code as GN_MLSL/GN_MLSL_LDS once a local optimiser is
// given, which we always do).
constexpr const char* kCandidates[] = {
    "GN_DIRECT",
    "GN_DIRECT_L",
    "GN_DIRECT_L_RAND",
    "GN_DIRECT_NOSCAL",
    "GN_DIRECT_L_NOSCAL",
    "GN_DIRECT_L_RAND_NOSCAL",
    "GN_ORIG_DIRECT",
    "GN_ORIG_DIRECT_L",
    "GN_CRS2_LM",
    "GN_MLSL",
    "GN_MLSL_LDS",
    "GN_ISRES",
    "GN_ESCH",
    "GN_AGS",
    "LN_PRAXIS",
    "LN_COBYLA",
    "LN_NEWUOA",
    "LN_NEWUOA_BOUND",
    "LN_NELDERMEAD",
    "LN_SBPLX",
    "LN_BOBYQA",
};

constexpr std::uint64_t kNloptSeedPurpose = 0x6e6c6f7074ULL;  // "nlopt"

// The largest |fitness| NLopt is given. Beyond about sqrt(DBL_MAX) the quadratic-model methods overflow:
// measured with NLopt 2.7.1, a region of 1e200 or more makes LN_NEWUOA return NaN points and LN_BOBYQA and
// LN_COBYLA stall, and DBL_MAX or HUGE_VAL makes LN_NEWUOA_BOUND (and LN_COBYLA, for HUGE_VAL) loop forever
// inside NLopt without calling back. Up to 1e150 all of them behaved.
constexpr double kNloptFitnessLimit = 1e150;

// Whether this library build runs the algorithm: one that is not compiled in (GN_AGS in Debian's C library)
// returns NLOPT_INVALID_ARGS before its first evaluation. The probe runs with NloptRun's own copy of NLopt's
// thread-locals, so the caller's NLopt random state is not touched.
bool built_in(const char* algorithm) {
  NloptRunSettings s;
  s.algorithm = algorithm;
  s.local_algorithm = "LN_BOBYQA";
  s.lower = Eigen::VectorXd::Zero(2);
  s.upper = Eigen::VectorXd::Ones(2);
  s.start = Eigen::VectorXd::Constant(2, 0.5);
  s.initial_step = Eigen::VectorXd::Constant(2, 0.25);
  try {
    NloptRun run(s);
    return !run.finished();
  } catch (const std::exception&) {
    return false;
  }
}

std::string description(const std::string& algorithm) {
  for (int a = 0; a < NLOPT_NUM_ALGORITHMS; ++a) {
    const char* text = nlopt_algorithm_to_string(static_cast<nlopt_algorithm>(a));
    if (text != nullptr && algorithm == text) return nlopt_algorithm_name(static_cast<nlopt_algorithm>(a));
  }
  return algorithm;
}

// FNV-1a over the bits of every coordinate: a saved state checks its replay point by point without storing
// every point (a long run of a large genotype would make the state file huge).
std::uint64_t point_hash(const Genotype& x) {
  std::uint64_t h = kFnv1aStart;
  for (Eigen::Index i = 0; i < x.size(); ++i) h = fnv1a(std::bit_cast<std::uint64_t>(x[i]), h);
  return h;
}

// A saved hash: exactly 16 lower-case hex digits (std::stoull would take "-1", " 12" or "12zz").
std::uint64_t parse_hex(const nlohmann::json& j, const std::string& what) {
  const std::optional<std::uint64_t> h = j.is_string() ? hash_from_text(j.get<std::string>()) : std::nullopt;
  if (!h) throw StateError(what + " = " + j.dump().substr(0, 40) + ": must be 16 hex digits");
  return *h;
}

// A saved 64-bit seed: decimal digits only, within range.
std::uint64_t parse_decimal(const nlohmann::json& j, const std::string& what) {
  const std::string text = j.is_string() ? j.get<std::string>() : j.dump();
  const bool digits = !text.empty() && text.size() <= 20 && text.find_first_not_of("0123456789") == std::string::npos;
  if (!digits || (text.size() == 20 && text > "18446744073709551615"))
    throw StateError(what + " = " + text.substr(0, 40) + ": must be a decimal integer in [0, 2^64)");
  return std::stoull(text);
}

StopReason stop_for(int result) {
  switch (result) {
    case NLOPT_MAXEVAL_REACHED:
      return StopReason::max_evaluations;
    case NLOPT_MAXTIME_REACHED:
      return StopReason::wall_time;
    // NLopt counts ROUNDOFF_LIMITED as a failure, but it means "no further progress at machine precision",
    // which is convergence for our purposes (its documentation: "typically returns a useful result").
    case NLOPT_ROUNDOFF_LIMITED:
      return StopReason::converged;
    default:
      return result > 0 ? StopReason::converged : StopReason::optimizer_failed;
  }
}

}  // namespace

// The parameters' one field list (core/fields.hpp): JSON both ways, unknown keys, ranges.
template <typename V>
void visit(NloptParameters& p, V&& v) {
  const Rule tolerance{[](double x) { return std::isfinite(x) && x >= 0.0; }, "must be a finite number >= 0"};
  v("xtol_rel", p.xtol_rel, tolerance);
  v("xtol_abs", p.xtol_abs, tolerance);
  v("ftol_rel", p.ftol_rel, tolerance);
  v("ftol_abs", p.ftol_abs, tolerance);
  v("maxeval", p.maxeval, at_least(0, "must be >= 0 (0: no limit of NLopt's own)"));
  v("initial_step", p.initial_step,
    Rule{[](double x) { return std::isfinite(x) && x > 0.0; },
         "must be > 0 (a fraction of the initial region's width)"});
  v("population", p.population, at_least(0, "must be >= 0 (0: NLopt's default)"));
  v("local_algorithm", p.local_algorithm);
  v("start", p.start);
  v("global_box", p.global_box, Rule{[](double x) { return std::isfinite(x) && x >= 1.0; }, "must be >= 1"});
}

void NloptParameters::validate(const std::string& owner) const {
  check_fields(*this, owner);
  const std::vector<std::string> all = NloptOptimizer::algorithms();
  require(local_algorithm.rfind("LN_", 0) == 0 && std::find(all.begin(), all.end(), local_algorithm) != all.end(),
          owner + ".local_algorithm", local_algorithm, "must be a derivative-free local NLopt algorithm (LN_*)");
  require(start == "uniform" || start == "center", owner + ".start", start, "must be \"uniform\" or \"center\"");
}

NloptParameters NloptParameters::from_json(const std::string& owner, const nlohmann::json& overrides) {
  NloptParameters p;
  read_fields(overrides, owner, p);
  p.validate(owner);
  return p;
}

nlohmann::json NloptParameters::to_json() const { return fields_to_json(*this); }

std::vector<std::string> NloptOptimizer::algorithms() {
  static const std::vector<std::string> available = [] {
    std::vector<std::string> names;
    for (const char* a : kCandidates)
      if (built_in(a)) names.emplace_back(a);
    return names;
  }();
  return available;
}

bool NloptOptimizer::is_global(const std::string& algorithm) { return algorithm.rfind("GN_", 0) == 0; }

NloptOptimizer::NloptOptimizer(std::string algorithm, SearchSpace space, NloptParameters parameters, std::uint64_t seed)
    : Optimizer(std::move(space), seed), algorithm_(std::move(algorithm)), parameters_(std::move(parameters)) {
  const std::vector<std::string> known = algorithms();
  if (std::find(known.begin(), known.end(), algorithm_) == known.end()) {
    std::string list;
    for (const auto& a : known) list += (list.empty() ? "" : ", ") + a;
    throw ConfigError("nlopt.algorithm", "'" + algorithm_ + "'",
                      "not a derivative-free NLopt algorithm of this build; known: " + list);
  }
  parameters_.validate(name());

  const SearchSpace& s = this->space();
  lower_ = s.lower;
  upper_ = s.upper;
  if (is_global(algorithm_)) {
    for (Eigen::Index i = 0; i < lower_.size(); ++i) {
      if (std::isfinite(s.lower[i]) && std::isfinite(s.upper[i])) continue;
      const double centre = 0.5 * (s.init_lower[i] + s.init_upper[i]);
      const double half = 0.5 * (s.init_upper[i] - s.init_lower[i]) * parameters_.global_box;
      // min/max with the initial region itself: rounding in centre +- half must not cut it.
      lower_[i] = std::max(s.lower[i], std::min(s.init_lower[i], centre - half));
      upper_[i] = std::min(s.upper[i], std::max(s.init_upper[i], centre + half));
    }
  }
  step_ = parameters_.initial_step * (s.init_upper - s.init_lower);
  nlopt_seed_ = rng().split(kNloptSeedPurpose).next();
  start_ = parameters_.start == "center" ? Genotype(0.5 * (s.init_lower + s.init_upper)) : sample_initial_region();

  run_ = start_run(nlopt_seed_, start_);
  if (run_->finished()) {
    std::string why = "NLopt refused to start (" + run_->result_name();
    if (!run_->message().empty()) why += ": " + run_->message();
    why += ")";
    throw ConfigError(name(), "dimension " + std::to_string(s.dimension()), why);
  }
  check_run();
}

NloptOptimizer::~NloptOptimizer() = default;

std::unique_ptr<NloptRun> NloptOptimizer::start_run(std::uint64_t nlopt_seed, const Genotype& start) const {
  NloptRunSettings s;
  s.algorithm = algorithm_;
  s.local_algorithm = parameters_.local_algorithm;
  s.lower = lower_;
  s.upper = upper_;
  s.start = start;
  s.initial_step = step_;
  s.xtol_rel = parameters_.xtol_rel;
  s.xtol_abs = parameters_.xtol_abs;
  s.ftol_rel = parameters_.ftol_rel;
  s.ftol_abs = parameters_.ftol_abs;
  s.maxeval = parameters_.maxeval;
  s.population = static_cast<unsigned>(parameters_.population);
  s.seed = nlopt_seed;
  return std::make_unique<NloptRun>(s);
}

// After every step of NLopt: has it ended, or asked for something we cannot evaluate?
void NloptOptimizer::check_run() {
  if (run_->finished()) {
    outcome_ = run_->result_name();
    if (!run_->message().empty()) outcome_ += ": " + run_->message();
    stop(stop_for(run_->result()));
  } else if (!run_->point().allFinite()) {
    outcome_ = "NLopt asked for a point with a non-finite coordinate";
    stop(StopReason::optimizer_failed);
  }
}

Population NloptOptimizer::do_ask() { return {space().clip(run_->point())}; }

// A non-finite evaluation (kWorstFitness by now) becomes "worse than the worst finite fitness so far"
// rather than a huge number (see kNloptFitnessLimit); the penalty does not feed the worst, so a run of
// failures does not escalate it. A pure function of the sequence told, so a replay repeats it.
double NloptOptimizer::to_nlopt(double fitness, std::optional<double>& worst) {
  if (fitness == kWorstFitness) {
    const double penalty = worst ? *worst + std::abs(*worst) + 1.0 : 1.0;
    return std::min(penalty, kNloptFitnessLimit);
  }
  const double clamped = std::clamp(fitness, -kNloptFitnessLimit, kNloptFitnessLimit);
  if (!worst || clamped > *worst) worst = clamped;
  return clamped;
}

void NloptOptimizer::do_tell(const Population& candidates, const std::vector<double>& fitness) {
  if (candidates.size() != 1 || candidates[0] != space().clip(run_->point()))
    throw std::invalid_argument(name() + ": tell() must get exactly the one candidate ask() returned");
  told_.push_back(fitness[0]);
  point_hash_.push_back(point_hash(run_->point()));
  try {
    run_->answer(to_nlopt(fitness[0], worst_));
  } catch (...) {
    outcome_ = "an exception inside NLopt's objective callback";
    stop(StopReason::optimizer_failed);
    throw;
  }
  check_run();
}

std::string NloptOptimizer::log_entry(std::size_t i) const {
  return nlohmann::json::array({double_to_json(told_.at(i)), hash_text(point_hash_.at(i))}).dump();
}

void NloptOptimizer::keep_log_outside(std::vector<std::string> entries) {
  log_outside_ = true;
  outside_entries_ = std::move(entries);
}

nlohmann::json NloptOptimizer::do_save_state() const {
  nlohmann::json state = {{"algorithm", algorithm_},
                          {"parameters", parameters_.to_json()},
                          {"nlopt_seed", std::to_string(nlopt_seed_)},
                          {"start", vector_to_json(start_)}};
  if (log_outside_) {
    state["log_length"] = told_.size();
    return state;
  }
  nlohmann::json fitness = nlohmann::json::array();
  nlohmann::json hashes = nlohmann::json::array();
  for (double f : told_) fitness.push_back(double_to_json(f));
  for (std::uint64_t h : point_hash_) hashes.push_back(hash_text(h));
  state["fitness"] = std::move(fitness);
  state["point_hash"] = std::move(hashes);
  return state;
}

void NloptOptimizer::do_load_state(const nlohmann::json& state) {
  if (state.at("algorithm").get<std::string>() != algorithm_)
    throw StateError(name() + ": the state is of NLopt algorithm " + state.at("algorithm").dump());
  if (state.at("parameters") != parameters_.to_json())
    throw StateError(name() + ": the state was saved with other parameters: " + state.at("parameters").dump());
  const Genotype start = vector_from_json(state.at("start"), "start");
  state_checks::require_shape(start, space().dimension(), 1, name(), "start");
  for (Eigen::Index i = 0; i < start.size(); ++i)
    state_checks::require(start[i] >= space().init_lower[i] && start[i] <= space().init_upper[i], name(),
                          "start[" + std::to_string(i) + "]", value_text(start[i]),
                          "must be inside the initial region (it is its centre or a sample of it)");
  std::vector<double> fitness;
  std::vector<std::uint64_t> hashes;
  if (state.contains("log_length")) {  // the entries are in the checkpoint's log file (keep_log_outside)
    const std::uint64_t n = count_from_json(state.at("log_length"), "log_length");
    if (!log_outside_ || outside_entries_.size() != n)
      throw StateError(name() + ": the state counts " + std::to_string(n) + " log entries, " +
                       std::to_string(outside_entries_.size()) + " were read back");
    for (std::size_t k = 0; k < n; ++k) {
      const std::string at = "log[" + std::to_string(k) + "]";
      const nlohmann::json entry = nlohmann::json::parse(outside_entries_[k]);
      if (!entry.is_array() || entry.size() != 2) throw StateError(name() + ": saved '" + at + "' must be [f, hash]");
      fitness.push_back(double_from_json(entry[0], at));
      hashes.push_back(parse_hex(entry[1], name() + ": saved '" + at + "'"));
    }
  } else {
    for (const auto& f : state.at("fitness")) fitness.push_back(double_from_json(f, "fitness"));
    for (const auto& h : state.at("point_hash")) hashes.push_back(parse_hex(h, name() + ": saved 'point_hash'"));
  }
  // tell() passes NLopt finite fitnesses only (kWorstFitness for a non-finite evaluation).
  state_checks::require_finite(
      Eigen::Map<const Eigen::VectorXd>(fitness.data(), static_cast<Eigen::Index>(fitness.size())), name(), "fitness");
  if (hashes.size() != fitness.size() || fitness.size() != evaluations())
    throw StateError(name() + ": the state has " + std::to_string(fitness.size()) + " fitnesses, " +
                     std::to_string(hashes.size()) + " point hashes and " + std::to_string(evaluations()) +
                     " evaluations; they must agree");

  const std::uint64_t nlopt_seed = parse_decimal(state.at("nlopt_seed"), name() + ": saved 'nlopt_seed'");

  // Replayed into locals, so that a diverging replay leaves this optimiser's NLopt side as it was.
  std::optional<double> worst;
  std::unique_ptr<NloptRun> run = start_run(nlopt_seed, start);
  for (std::size_t k = 0; k < fitness.size(); ++k) {
    const std::string at = std::to_string(k + 1) + " of " + std::to_string(fitness.size());
    if (run->finished()) throw StateError(name() + ": replay diverged: NLopt ended before recorded evaluation " + at);
    if (point_hash(run->point()) != hashes[k])
      throw StateError(name() + ": replay diverged: NLopt asked for another point at recorded evaluation " + at);
    run->answer(to_nlopt(fitness[k], worst));
  }
  nlopt_seed_ = nlopt_seed;
  start_ = start;
  worst_ = worst;
  run_ = std::move(run);
  told_ = std::move(fitness);
  point_hash_ = std::move(hashes);
  outside_entries_.clear();
  outcome_.clear();
  check_run();
}

std::vector<OptimizerInfo> nlopt_optimizer_infos() {
  std::vector<OptimizerInfo> infos;
  for (const std::string& algorithm : NloptOptimizer::algorithms()) {
    const std::string name = "nlopt:" + algorithm;
    infos.push_back({name, "NLopt " + description(algorithm),
                     [algorithm, name](const SearchSpace& space, const nlohmann::json& p,
                                       std::uint64_t seed) -> std::unique_ptr<Optimizer> {
                       return std::make_unique<NloptOptimizer>(algorithm, space, NloptParameters::from_json(name, p),
                                                               seed);
                     }});
  }
  return infos;
}

}  // namespace compctl
