#include "registry.hpp"

#include <map>
#include <mutex>
#include <stdexcept>

#include <compctl/core/error.hpp>

#include "bbob_task.hpp"
#include "function_fitting.hpp"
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

struct Registry {
  std::mutex mutex;
  std::map<std::string, TaskInfo> by_name;
};

Registry& registry() {
  static Registry* instance = [] {
    auto* r = new Registry;
    for (auto& info : builtin_tasks()) r->by_name.emplace(info.name, std::move(info));
    return r;
  }();
  return *instance;
}

}  // namespace

void register_task(TaskInfo info) {
  if (info.name.empty() || !info.make) throw std::invalid_argument("register_task: a name and a factory are required");
  Registry& r = registry();
  std::lock_guard lock(r.mutex);
  const std::string name = info.name;
  if (!r.by_name.emplace(name, std::move(info)).second)
    throw std::invalid_argument("register_task: a task named '" + name + "' exists already");
}

std::vector<TaskInfo> registered_tasks() {
  Registry& r = registry();
  std::lock_guard lock(r.mutex);
  std::vector<TaskInfo> all;
  for (const auto& [name, info] : r.by_name) all.push_back(info);
  return all;
}

std::unique_ptr<Task> make_task(const std::string& name, const nlohmann::json& settings) {
  TaskFactory make;
  {
    Registry& r = registry();
    std::lock_guard lock(r.mutex);
    const auto it = r.by_name.find(name);
    if (it == r.by_name.end()) throw ConfigError("task", "'" + name + "'", "unknown task; `compctl list` shows them all");
    make = it->second.make;
  }
  if (!settings.is_null() && !settings.is_object()) throw ConfigError(name, settings.dump(), "task settings must be a JSON object");
  return make(settings.is_null() ? nlohmann::json::object() : settings);
}

std::unique_ptr<Task> task_from_description(const nlohmann::json& description) {
  if (!description.is_object() || !description.contains("name") || !description["name"].is_string())
    throw ConfigError("task", description.dump(), "a task description must be an object with a \"name\"");
  nlohmann::json settings = description;
  settings.erase("name");
  return make_task(description["name"].get<std::string>(), settings);
}

}  // namespace compctl
