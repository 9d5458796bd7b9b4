#include "registry.hpp"

#include <compctl/core/error.hpp>
#include <compctl/core/registry.hpp>

#include "bbob_task.hpp"
#include "fit_task.hpp"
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
  nlohmann::json settings = description;
  settings.erase("name");
  return make_task(description["name"].get<std::string>(), settings);
}

}  // namespace compctl
