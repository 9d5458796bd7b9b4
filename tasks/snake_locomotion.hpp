#pragma once
/// Snake locomotion, the paper's second experiment: a compositional controller of CPG tables learns the styles
/// straight, left and right in sequence (SnakeLocomotion, train_snake). Design: docs/snake.md.
#include <compctl/core/evaluator.hpp>
#include <compctl/sims/snake_definition.hpp>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "compositional_controller.hpp"
#include "controller_objective.hpp"
#include "cpg.hpp"
#include "cpg_table.hpp"
#include "incremental_learner.hpp"
#include "snake_episode.hpp"
#include "table_sub_controller.hpp"

namespace compctl {

/// Everything the objective runs with (JSON: {"snake", "cpg", "episode", "table", "styles"}, all optional).
struct SnakeLocomotionSettings {
  SnakeDefinition snake;
  CpgSettings cpg;
  SnakeEpisodeSettings episode;  ///< E, R_dist, R_side, turn limit, reward mode
  CpgTableRange table;           ///< R_max, X_max
  std::vector<SnakeStyle> styles = {SnakeStyle::straight, SnakeStyle::left, SnakeStyle::right};

  /// Throws ConfigError naming the field: "snake.<field>", "cpg.<field>", "episode.<field>", "table.<field>",
  /// "styles" (empty, or a style twice: rows are named after their styles).
  void validate() const;
  /// Every field; styles by name.
  nlohmann::json to_json() const;
  /// Reads an object over the defaults and validates. Throws ConfigError naming an unknown, ill-typed or
  /// invalid field ("styles[1]" for an unknown style name).
  static SnakeLocomotionSettings from_json(const nlohmann::json& j);
  /// The sub-controller every style trains: {n x logistic, scale R_max} then {n x tanh, scale X_max}.
  TableSubController prototype() const;
};

/// "straight,left" or a JSON array of names into styles. Throws ConfigError (field) naming a bad name.
std::vector<SnakeStyle> parse_snake_styles(const std::vector<std::string>& names, const std::string& field);

/// The objective: task j is the style styles[j], loss = -reward of one episode of the mixed table (docs/snake.md).
class SnakeLocomotion final : public OpenLoopObjective {
 public:
  /// Throws ConfigError for invalid settings.
  explicit SnakeLocomotion(SnakeLocomotionSettings settings = {});

  std::size_t task_count() const override { return settings_.styles.size(); }
  /// The style's name. Throws ConfigError ("task") when out of range.
  std::string task_name(std::size_t task) const override;
  std::unique_ptr<ControllerObjective> clone() const override { return std::make_unique<SnakeLocomotion>(*this); }
  /// {"name": "snake-locomotion", the settings, "sub_controller": prototype settings, "loss": ...}.
  nlohmann::json describe() const override;
  /// 0 x 1 for every task: one step, no inputs.
  const Eigen::MatrixXd& inputs(std::size_t) const override { return inputs_; }
  /// -reward of the episode the mixed table (outputs: 2 n x 1, amplitudes first) drives in the task's style.
  /// NaN (the optimiser's worst fitness) when the table has a non-finite value or a negative amplitude, which
  /// only non-finite genes can cause. Throws ConfigError when outputs is not 2 n x 1 or task is out of range.
  double output_loss(std::size_t task, const Eigen::Ref<const Eigen::MatrixXd>& outputs) const override;

  /// The style of task j. Throws ConfigError ("task") when out of range.
  SnakeStyle style(std::size_t task) const;
  /// Row `row`'s mixed table. Throws ConfigError ("row") when the row is out of range, StateError when the
  /// controller does not fit (check_controller()).
  CpgTable mixed_table(const CompositionalController& controller, std::size_t row) const;
  /// The whole episode (trajectories included) of row `row` driven in `style`, for reports and replays.
  /// Throws as mixed_table(), and std::invalid_argument when the mixed table has a non-finite value or a
  /// negative amplitude.
  SnakeEpisodeResult episode(const CompositionalController& controller, std::size_t row, SnakeStyle style) const;
  /// Throws StateError ("'tasks[k].sub_controller': ...") unless every sub-controller takes no inputs and
  /// gives 2 n outputs (a snake controller for this snake).
  void check_controller(const CompositionalController& controller) const;

  const SnakeLocomotionSettings& settings() const { return settings_; }

 private:
  SnakeLocomotionSettings settings_;
  Eigen::MatrixXd inputs_;
};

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

/// The file compctl snake writes: controller.to_json() plus "snake_locomotion": the settings, so that a
/// replay runs the same snake. CompositionalController::from_json() reads it (it ignores the extra member).
nlohmann::json snake_controller_json(const CompositionalController& controller,
                                     const SnakeLocomotionSettings& settings);

}  // namespace compctl
