#pragma once
/// NloptOptimizer: NLopt's derivative-free algorithms ("nlopt:LN_BOBYQA", ...) as ask/tell optimisers, one
/// candidate per ask(). Design (hand-over, bounds, fitness clamping, state replay): docs/nlopt.md.
#include <compctl/core/optimizer.hpp>
#include <compctl/core/state_log.hpp>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <compctl/core/optimizer_registry.hpp>

namespace compctl {

class NloptRun;

/// Settings shared by all NLopt algorithms (one an algorithm has no use for is ignored). Tolerances are off:
/// the run loop's budget decides, and even xtol_rel = 1e-10 stopped GN_CRS2_LM early (docs/nlopt.md).
struct NloptParameters {
  double xtol_rel = 0.0;       ///< NLopt's relative x tolerance (0 = off)
  double xtol_abs = 0.0;       ///< absolute x tolerance, every coordinate (0 = off)
  double ftol_rel = 0.0;       ///< relative f tolerance (0 = off)
  double ftol_abs = 0.0;       ///< absolute f tolerance (0 = off)
  int maxeval = 0;             ///< NLopt's own evaluation limit (0 = none: the run loop's budget normally decides)
  double initial_step = 0.25;  ///< first step of local searches, as a fraction of the initial region's width
  int population = 0;          ///< CRS2, ISRES, ESCH, MLSL population; 0 = NLopt's default
  std::string local_algorithm = "LN_BOBYQA";  ///< MLSL's local optimiser (an LN_* algorithm)
  std::string start = "uniform";              ///< x0: "uniform" (a sample of the initial region) or "center"
  double global_box = 1.0;  ///< global algorithms on unbounded coordinates: the initial region scaled by this

  /// owner names the optimiser in errors ("nlopt:LN_BOBYQA"). Throws ConfigError naming field and value.
  void validate(const std::string& owner) const;
  /// Throws ConfigError for an unknown field, a wrong type or a bad value.
  static NloptParameters from_json(const std::string& owner, const nlohmann::json& overrides);
  nlohmann::json to_json() const;
};

class NloptOptimizer final : public Optimizer, public StateLog {
 public:
  /// algorithm: one of algorithms(), without the "nlopt:" prefix. Starts NLopt (see NloptRun). Throws
  /// ConfigError for an unknown algorithm, bad parameters, or a problem NLopt refuses (e.g. GN_AGS beyond
  /// its dimension limit), naming the setting.
  NloptOptimizer(std::string algorithm, SearchSpace space, NloptParameters parameters, std::uint64_t seed);
  /// Ends NLopt's run (it never hangs, whether NLopt waits for a fitness or has finished).
  ~NloptOptimizer() override;

  std::string name() const override { return "nlopt:" + algorithm_; }
  nlohmann::json parameters() const override { return parameters_.to_json(); }

  /// The derivative-free algorithms this build of NLopt offers, by NLopt's names ("GN_CRS2_LM", ...):
  /// gradient-based (LD_, GD_) and constraint-only (AUGLAG) ones are left out, and so is any this library
  /// build lacks (Debian's C library has no GN_AGS: that lives in libnlopt_cxx).
  static std::vector<std::string> algorithms();
  /// True for GN_* algorithms, which search a finite box.
  static bool is_global(const std::string& algorithm);

  /// One entry per evaluation told: [fitness, "point hash"].
  std::size_t log_length() const override { return told_.size(); }
  std::string log_entry(std::size_t i) const override;
  void keep_log_outside(std::vector<std::string> entries) override;

  /// How NLopt ended: its result name and message ("XTOL_REACHED", "FAILURE: ..."); empty while it runs.
  const std::string& outcome() const { return outcome_; }
  /// The box NLopt searches: lower corner.
  const Eigen::VectorXd& nlopt_lower() const { return lower_; }
  /// The box NLopt searches: upper corner.
  const Eigen::VectorXd& nlopt_upper() const { return upper_; }

 protected:
  /// One candidate: the point NLopt waits on (asking again before tell() gives it again).
  Population do_ask() override;
  /// Throws std::invalid_argument unless candidates is the single point asked.
  void do_tell(const Population& candidates, const std::vector<double>& fitness) override;
  nlohmann::json do_save_state() const override;
  /// Throws StateError when the parameters differ or the replay diverges (NLopt's side is then unchanged).
  void do_load_state(const nlohmann::json& state) override;

 private:
  std::unique_ptr<NloptRun> start_run(std::uint64_t nlopt_seed, const Genotype& start) const;
  void check_run();
  static double to_nlopt(double fitness, std::optional<double>& worst);

  std::string algorithm_;
  NloptParameters parameters_;
  Eigen::VectorXd lower_, upper_, step_;
  Genotype start_;
  std::uint64_t nlopt_seed_ = 0;
  std::unique_ptr<NloptRun> run_;
  std::vector<double> told_;                  // every fitness told, in order, as tell() received it
  std::vector<std::uint64_t> point_hash_;     // and a hash of the point it was for
  std::optional<double> worst_;               // the worst finite fitness NLopt was given
  bool log_outside_ = false;                  // keep_log_outside(): told_ and point_hash_ are saved elsewhere
  std::vector<std::string> outside_entries_;  // and read back from there, for the next load_state()
  std::string outcome_;
};

/// One registry entry per algorithm in NloptOptimizer::algorithms(), named "nlopt:<ALGORITHM>".
std::vector<OptimizerInfo> nlopt_optimizer_infos();

}  // namespace compctl
