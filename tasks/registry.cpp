#include "registry.hpp"

#include <compctl/core/error.hpp>
#include <compctl/core/registry.hpp>
#include <compctl/tasks/experiments/incremental_learner.hpp>

#include "bbob_task.hpp"
#include "fit_task.hpp"
#include "snake_locomotion.hpp"
#include "snake_table_task.hpp"
#include "test_functions.hpp"

namespace compctl {
namespace {

// The tasks that ship with compctl; each task's header offers its TaskInfo (or several).
std::vector<TaskInfo> builtin_tasks() {
  std::vector<TaskInfo> all;
  for (auto& info : test_function_infos()) all.push_back(std::move(info));
  for (auto& info : snake_table_task_infos()) all.push_back(std::move(info));
  for (auto& info : fit_task_infos()) all.push_back(std::move(info));
  for (auto& info : bbob_task_infos()) all.push_back(std::move(info));
  return all;
}

Registry<TaskInfo>& registry() {
  // Never destroyed: tasks may be looked up while other static objects are torn down.
  static auto* instance = new Registry<TaskInfo>(&TaskInfo::name, "register_task", "a task", builtin_tasks());
  return *instance;
}

// One row's training over the snake objective (IncrementalTask::describe()), as `compctl snake --evaluator mpi`
// sends it to the worker ranks; rebuilt only when its description comes out the same.
std::unique_ptr<Task> incremental_task(const nlohmann::json& description) {
  const nlohmann::json& objective = description.at("objective");
  if (objective.value("name", "") != "snake-locomotion")
    throw ConfigError("task", description["name"].dump(),
                      "an incremental task is rebuilt for the snake-locomotion objective only, not " +
                          objective.value("name", objective.dump()));
  nlohmann::json settings = objective;
  for (const char* key : {"name", "sub_controller", "mixing", "loss"}) settings.erase(key);
  const SnakeLocomotion snake(SnakeLocomotionSettings::from_json(settings));
  auto task = std::make_unique<IncrementalTask>(
      CompositionalController::from_json(description.at("frozen")), snake, description.at("task").get<std::size_t>(),
      snake.settings().prototype(), LearnerSettings::from_json(description.at("learner")));
  if (task->describe() != description)
    throw ConfigError("task", description["name"].dump(), "its description does not rebuild the same task");
  return task;
}

}  // namespace

void register_task(TaskInfo info) { registry().add(std::move(info)); }

std::vector<TaskInfo> registered_tasks() { return registry().all(); }

std::unique_ptr<Task> make_task(const std::string& name, const nlohmann::json& settings) {
  const std::optional<TaskInfo> info = registry().find(name);
  if (!info)
    throw ConfigError("task", "'" + name + "'",
                      "unknown task" + did_you_mean(name, registry().keys()) + "; `compctl list` shows them all");
  if (!settings.is_null() && !settings.is_object())
    throw ConfigError(name, settings.dump(), "task settings must be a JSON object");
  return info->make(settings.is_null() ? nlohmann::json::object() : settings);
}

std::unique_ptr<Task> task_from_description(const nlohmann::json& description) {
  if (!description.is_object() || !description.contains("name") || !description["name"].is_string())
    throw ConfigError("task", description.dump(), "a task description must be an object with a \"name\"");
  if (description["name"].get<std::string>().rfind("incremental:", 0) == 0) return incremental_task(description);
  nlohmann::json settings = description;
  settings.erase("name");
  return make_task(description["name"].get<std::string>(), settings);
}

}  // namespace compctl
