#pragma once
/// Training the snake: the styles straight, left and right in sequence on one controller (train_snake), its
/// results, and its state part-way for checkpoints and resuming. Design: docs/snake.md.
#include <compctl/core/evaluator.hpp>
#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <vector>

#include <compctl/tasks/controllers/compositional_controller.hpp>
#include <compctl/tasks/snake_episode.hpp>
#include "incremental_learner.hpp"
#include "snake_experiment.hpp"

namespace compctl {

/// What training one style gave.
struct SnakeStyleResult {
  SnakeStyle style = SnakeStyle::straight;
  TaskResult training;         ///< row, episodes (evaluations), epochs, loss = -reward, gating row, history
  SnakeEpisodeResult episode;  ///< the kept controller's episode, trajectories included; reward == -loss
  /// The style's reward re-evaluated on the controller after every style was trained: the same bits as
  /// episode.reward, since later rows never touch earlier ones (no forgetting).
  double reward_after_all = 0.0;
  /// {"style", "row", "reward", "distance", "side", "forward", "heading_degrees", "steps", "turn_reached",
  ///  "episodes", "epochs", "gating_weights", "gating_coefficients", "mixed_table", "head_trajectory",
  ///  "centre_of_mass_trajectory", "reward_after_all", "training"}.
  nlohmann::json to_json(bool with_timings = true) const;
};

/// One training run: the styles in sequence on one controller.
struct SnakeTrainingResult {
  std::uint64_t seed = 0;
  CompositionalController controller;
  std::vector<SnakeStyleResult> styles;  ///< in training order (the controller's rows)
  /// {"seed", "styles": [...], "gating_table": rows of weights, "task_names"}.
  nlohmann::json to_json(bool with_timings = true) const;
};

/// A training part-way, for checkpoints: the styles finished so far and the one under way. train_snake() given
/// it goes on exactly where the interrupted training was and ends with the uninterrupted result, bit for bit.
/// A finished style keeps its TaskResult only: its episode is replayed from the controller on resume, which
/// gives the same bits as right after its training (later rows never touch earlier ones), and keeps the
/// trajectories out of every checkpoint write.
struct SnakeTrainingState {
  std::uint64_t seed = 0;
  /// The finished styles' rows (none before the first style ends), with the experiment's tau.
  CompositionalController controller;
  std::vector<TaskResult> done;         ///< the finished styles' training, in order (row k is styles[k])
  std::optional<TaskProgress> current;  ///< the style under way, once it has begun
  bool finished = false;                ///< every style done, or a callback stopped the training

  /// Throws StateError unless this is a state of the training of experiment and seed: its seed, its tau, its
  /// styles in order, rows that fit the snake, the style under way the next one.
  void check(const SnakeExperiment& experiment, std::uint64_t seed) const;
  /// {"seed", "controller", "done": [...], "current": TaskProgress or null, "finished"}.
  nlohmann::json to_json() const;
  /// Inverse of to_json(). Throws StateError or a JSON error on malformed content.
  static SnakeTrainingState from_json(const nlohmann::json& j);
};

/// How one training is watched, saved and resumed (all optional).
struct SnakeTrainingOptions {
  LearnerCallback callback;                    ///< after every generation; return false to stop
  const SnakeTrainingState* resume = nullptr;  ///< go on from this state (of the same experiment and seed)
  std::uint64_t save_every =
      0;  ///< also save every this many generations of the style under way (0: only after styles)
  std::function<void(const SnakeTrainingState&)> save;  ///< called after every finished style (and every save_every)
};

/// Trains experiment.locomotion.styles in order on a fresh controller (tau), style j seeded with
/// IncrementalLearner::task_seed(seed, j), candidates evaluated by evaluator (same bits for any thread count).
/// callback is called after every generation (return false to stop; the styles trained so far are kept).
/// Throws what IncrementalLearner throws.
SnakeTrainingResult train_snake(const SnakeExperiment& experiment, Evaluator& evaluator, std::uint64_t seed,
                                const LearnerCallback& callback = {});
/// train_snake() with checkpoints: the same result, bit for bit, also when resumed from any state that
/// options.save reported (on any thread count). Throws StateError when the resume state does not belong to this
/// experiment and seed (SnakeTrainingState::check()), and what IncrementalLearner throws.
SnakeTrainingResult train_snake(const SnakeExperiment& experiment, Evaluator& evaluator, std::uint64_t seed,
                                const SnakeTrainingOptions& options);

}  // namespace compctl
