#pragma once
/// The compositional task families of comparisons ("fit:<NAME>", "snake:<style>"): one new controller row learnt
/// on top of a basis that a fixed reference learner trains from the trial seed. Design: docs/compositional.md.
#include <compctl/core/task.hpp>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include <compctl/tasks/controllers/recurrent_network.hpp>
#include <compctl/tasks/experiments/incremental_learner.hpp>
#include <compctl/tasks/experiments/snake_experiment.hpp>
#include "fit_task.hpp"
#include "fitting_objective.hpp"
#include "snake_locomotion_settings.hpp"
#include "task_family.hpp"

namespace compctl {

/// "fit:<NAME>". Settings (all optional, errors name "fit:<NAME>.<field>"): "network", "samples", "tau", the new
/// row's region and bound fields ("init_lower", ..., "gating_upper", as FitTask), "basis_learner".
class FitFamily final : public TaskFamily {
 public:
  /// Throws ConfigError naming an unknown target or a bad setting (an unknown basis optimiser included).
  FitFamily(const std::string& target, const nlohmann::json& settings);

  std::string name() const override { return "fit:" + target_; }
  /// {"name", "family": "compositional", "basis": [names], "basis_learner", "network", "samples", "tau", the
  /// region fields, "threshold", "basis_seed": rule}.
  nlohmann::json describe() const override;
  SearchSpace search_space() const override;
  ProblemMeasure measure() const override { return ProblemMeasure::error; }
  /// The error threshold, 0.9.
  std::optional<double> threshold() const override { return threshold_; }
  /// The paper's 20000 epochs times the CMA-ES default population of the dimension, 4 + floor(3 ln d).
  std::optional<FamilyBudget> default_budget() const override;
  bool seeded() const override { return !basis_.empty(); }
  SeededProblem problem(std::uint64_t seed, Evaluator& evaluator, const BasisCallback& progress = {}) const override;

  /// The functions trained before the target, in order.
  const std::vector<std::string>& basis() const { return basis_; }

 private:
  std::string target_;
  std::vector<std::string> basis_;
  RecurrentNetworkSettings network_;
  FittingSamples samples_;
  double tau_ = 4.0;
  LearnerSettings basis_learner_;
  LearnerSettings row_learner_;  // only its regions and bounds matter
  double threshold_ = 0.9;
};

/// "snake:<style>". Settings (all optional): "snake", "cpg", "episode", "table" (SnakeLocomotionSettings), "tau",
/// the new row's region and bound fields (over the snake's defaults: genes [-2, 2], gating [-0.5, 0.5]),
/// "basis_learner" (over SnakeExperiment::default_learner(), history off).
class SnakeFamily final : public TaskFamily {
 public:
  /// Throws ConfigError naming an unknown style or a bad setting.
  SnakeFamily(const std::string& style, const nlohmann::json& settings);

  std::string name() const override { return "snake:" + to_string(style_); }
  nlohmann::json describe() const override;
  SearchSpace search_space() const override;
  ProblemMeasure measure() const override { return ProblemMeasure::reward; }
  std::optional<double> threshold() const override { return std::nullopt; }
  /// The paper's 600 episodes.
  std::optional<FamilyBudget> default_budget() const override;
  bool seeded() const override { return locomotion_.styles.size() > 1; }
  SeededProblem problem(std::uint64_t seed, Evaluator& evaluator, const BasisCallback& progress = {}) const override;

 private:
  SnakeStyle style_;
  SnakeLocomotionSettings locomotion_;  // styles: the basis, then the style
  double tau_ = 4.0;
  LearnerSettings basis_learner_;
  LearnerSettings row_learner_;
};

/// The fitting budget of a comparison: the paper's 20000 epochs times the CMA-ES default population of the
/// dimension, 4 + floor(3 ln d), in evaluations (320000 for fit:T4's 63 genes).
FamilyBudget fitting_budget(Eigen::Index dimension);
/// The paper's error threshold, 0.9.
double fitting_threshold();
/// The paper's 600 episodes per style.
FamilyBudget snake_budget();

/// The basis of "fit:<NAME>": every function before it in the paper's order. Throws ConfigError ("task") for an
/// unknown target.
std::vector<std::string> fit_basis_of(const std::string& target);
/// The basis of "snake:<style>".
std::vector<SnakeStyle> snake_basis_of(SnakeStyle style);

}  // namespace compctl
