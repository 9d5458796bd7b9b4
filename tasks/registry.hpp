#pragma once
/// The task registry: every task by name, built from a JSON object of settings, so that the command line
/// and remote evaluators can rebuild any task from Task::describe().
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include <compctl/core/task.hpp>

namespace compctl {

/// Builds a task from settings (a JSON object; missing fields take defaults). Throws ConfigError.
using TaskFactory = std::function<std::unique_ptr<Task>(const nlohmann::json& settings)>;

struct TaskInfo {
  std::string name;
  std::string summary;
  TaskFactory make;
};

/// Throws std::invalid_argument when the name is taken or empty.
void register_task(TaskInfo info);
/// Sorted by name.
std::vector<TaskInfo> registered_tasks();
/// Throws ConfigError ("task" = name) for an unknown name.
std::unique_ptr<Task> make_task(const std::string& name, const nlohmann::json& settings);
/// make_task(description["name"], description): the inverse of Task::describe(); also an "incremental:*" row
/// training over the snake objective (IncrementalTask), whose malformed members throw ConfigError "task.<member>".
std::unique_ptr<Task> task_from_description(const nlohmann::json& description);

}  // namespace compctl
