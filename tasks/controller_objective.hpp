#pragma once
/// ControllerObjective: the tasks a compositional controller is scored on, task j through one gating row;
/// OpenLoopObjective, fixed inputs per task, lets the learner cache frozen outputs. Design: docs/compositional.md.
#include <compctl/core/task.hpp>
#include <cstddef>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include <compctl/tasks/controllers/compositional_controller.hpp>

namespace compctl {

class OpenLoopObjective;

class ControllerObjective {
 public:
  virtual ~ControllerObjective() = default;

  /// Number of tasks.
  virtual std::size_t task_count() const = 0;
  /// A short name per task ("B1", "left").
  virtual std::string task_name(std::size_t task) const = 0;
  /// The loss (to minimise) of the controller's gating row `row` on task `task`. May throw; must be a pure
  /// function of its arguments (the same bits every time, on any thread).
  virtual double loss(const CompositionalController& controller, std::size_t row, std::size_t task) const = 0;
  /// How loss() may be called from several threads; basic means one clone() per thread.
  virtual ThreadSafety thread_safety() const { return ThreadSafety::constant; }
  virtual std::unique_ptr<ControllerObjective> clone() const = 0;
  /// Every setting, written next to results.
  virtual nlohmann::json describe() const = 0;
  /// This objective as an open-loop one, or null.
  virtual const OpenLoopObjective* open_loop() const { return nullptr; }
};

class OpenLoopObjective : public ControllerObjective {
 public:
  /// The input sequence of a task: input_size x T, column t the input at step t (T >= 1).
  virtual const Eigen::MatrixXd& inputs(std::size_t task) const = 0;
  /// The loss of an output sequence (output_size x T) on a task.
  virtual double output_loss(std::size_t task, const Eigen::Ref<const Eigen::MatrixXd>& outputs) const = 0;

  /// output_loss(task, the row's response to inputs(task)).
  double loss(const CompositionalController& controller, std::size_t row, std::size_t task) const override;
  const OpenLoopObjective* open_loop() const override { return this; }
};

}  // namespace compctl
