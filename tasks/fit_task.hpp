#pragma once
/// The registry's tasks "fit:<target>": learning one fitting target as a new row of a controller, so that any
/// optimiser can be run and compared on it.
#include <compctl/core/task.hpp>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include <compctl/tasks/experiments/incremental_learner.hpp>
#include "registry.hpp"

namespace compctl {

/// The Task "fit:<NAME>": learning one target as a new row of a controller, the genotype being
/// [56 network parameters, g_0..g_k] (IncrementalTask's layout). Settings (all optional): "network",
/// "samples", "tau", the learner's region and bound fields ("init_lower", ..., "gating_upper"), and
/// "pretrained": the path of a saved controller (e.g. B1..B3) the target is learnt on top of (its tau is
/// used); without it the controller is empty (scratch).
class FitTask final : public Task {
 public:
  /// Throws ConfigError naming a bad setting, or when the pretrained file cannot be read; StateError when it
  /// is malformed.
  FitTask(const std::string& target, const nlohmann::json& settings);

  std::string name() const override { return "fit:" + target_; }
  SearchSpace search_space() const override { return task_->search_space(); }
  double evaluate(const Genotype& x, const EvalContext& context) const override { return task_->evaluate(x, context); }
  std::unique_ptr<Task> clone() const override { return std::make_unique<FitTask>(*this); }
  nlohmann::json describe() const override { return description_; }

  const IncrementalTask& incremental_task() const { return *task_; }

 private:
  std::string target_;
  nlohmann::json description_;
  std::shared_ptr<const IncrementalTask> task_;
};

/// "fit:B1" ... "fit:T4", "fit:T2-cubed-argument", for the task registry.
std::vector<TaskInfo> fit_task_infos();

}  // namespace compctl
