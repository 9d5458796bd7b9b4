#include "snake_experiment.hpp"

#include <cmath>
#include <compctl/core/error.hpp>
#include <compctl/core/fields.hpp>
#include <compctl/core/json.hpp>

#include <compctl/tasks/snake_settings_json.hpp>

namespace compctl {

// ---------------------------------------------------------------------------------------------------------
// SnakeExperiment

LearnerSettings SnakeExperiment::default_learner() {
  LearnerSettings s;
  s.optimizer = "rbm-es";
  s.threshold.reset();
  s.max_epochs = 0;
  s.max_evaluations = 600;
  s.init_lower = -2.0;
  s.init_upper = 2.0;
  s.record_history = true;
  return s;
}

void SnakeExperiment::validate() const {
  locomotion.validate();
  learner.validate("learner");
  if (!std::isfinite(tau) || tau < 0.0) throw ConfigError("tau", value_text(tau), "must be finite and >= 0");
}

nlohmann::json SnakeExperiment::to_json() const {
  nlohmann::json j = locomotion.to_json();
  j["learner"] = learner.to_json();
  j["tau"] = double_to_json(tau);
  j["episode_budget"] = "learner.max_evaluations episodes per style (one evaluation = one episode)";
  j["task_seed"] = "IncrementalLearner::task_seed(seed, index in styles)";
  j["initial_regions"] =
      "table genes uniform in [learner.init_lower, learner.init_upper], gating coefficients in "
      "[learner.gating_init_lower, learner.gating_init_upper]";
  return j;
}

SnakeExperiment SnakeExperiment::from_json(const nlohmann::json& j) {
  if (!j.is_object()) throw ConfigError("snake settings", j.dump(), "must be a JSON object");
  reject_unknown_keys(j, "",
                      {"snake", "cpg", "episode", "table", "styles", "learner", "tau", "episode_budget", "task_seed",
                       "initial_regions"});
  SnakeExperiment e;
  nlohmann::json locomotion = nlohmann::json::object();
  for (const char* key : {"snake", "cpg", "episode", "table", "styles"})
    if (j.contains(key)) locomotion[key] = j[key];
  e.locomotion = SnakeLocomotionSettings::from_json(locomotion);
  if (j.contains("learner")) {
    const nlohmann::json& overrides = j["learner"];
    if (!overrides.is_object()) throw ConfigError("learner", overrides.dump(), "must be a JSON object");
    // LearnerSettings reads over its own defaults; the snake's differ, so they go in first.
    nlohmann::json merged = default_learner().to_json();
    for (const auto& [key, value] : overrides.items()) merged[key] = value;
    e.learner = LearnerSettings::from_json(merged, "learner");
  }
  if (j.contains("tau")) {
    if (!j["tau"].is_number()) throw ConfigError("tau", j["tau"].dump(), "must be a number");
    e.tau = j["tau"].get<double>();
  }
  e.validate();
  return e;
}

}  // namespace compctl
