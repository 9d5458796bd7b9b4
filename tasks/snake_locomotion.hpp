#pragma once
/// Snake locomotion's objective, the paper's second experiment: a compositional controller of CPG tables drives
/// the snake in each style, loss = -reward of one episode. Design: docs/snake.md.
#include <cstddef>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include <compctl/tasks/controllers/compositional_controller.hpp>
#include <compctl/tasks/controllers/cpg_table.hpp>
#include "controller_objective.hpp"
#include "snake_episode.hpp"
#include "snake_locomotion_settings.hpp"

namespace compctl {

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

}  // namespace compctl
