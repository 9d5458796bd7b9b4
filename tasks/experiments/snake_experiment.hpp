#pragma once
/// Every setting of the snake training: the locomotion settings, the learner (rbm-es by default) and tau, read from
/// and written to JSON. Design: docs/snake.md.
#include <nlohmann/json.hpp>

#include <compctl/tasks/snake_locomotion_settings.hpp>
#include "incremental_learner.hpp"

namespace compctl {

/// Every setting of the training (JSON: the SnakeLocomotionSettings fields, plus "tau" and "learner"; errors
/// name "tau", "learner.<field>" and the locomotion fields as SnakeLocomotionSettings does).
struct SnakeExperiment {
  SnakeLocomotionSettings locomotion;
  LearnerSettings learner = default_learner();
  double tau = 4.0;  ///< the gating's inverse temperature

  /// rbm-es, max_evaluations 600 (episodes per style), max_epochs 0, no threshold, table genes in [-2, 2],
  /// gating coefficients in the learner's default region, history recorded.
  static LearnerSettings default_learner();
  /// Throws ConfigError naming the field.
  void validate() const;
  /// Every setting, and descriptive fields ("episode_budget", "task_seed", "initial_regions") that from_json()
  /// accepts back.
  nlohmann::json to_json() const;
  /// Reads an object over the defaults (learner fields over default_learner()). Throws ConfigError naming an
  /// unknown, ill-typed or invalid field.
  static SnakeExperiment from_json(const nlohmann::json& j);
};

}  // namespace compctl
