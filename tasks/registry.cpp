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

// f(description[key]) with any failure of a malformed member as a ConfigError naming "task.<key>" (and the
// member's own field below it) and its value: a worker rank gets the description from rank 0, and a broken one
// should say where it is broken, not throw a JSON library's type_error.
template <typename F>
auto from_member(const nlohmann::json& description, const std::string& key, F&& f) {
  const std::string field = "task." + key;
  const auto it = description.find(key);
  if (it == description.end()) throw ConfigError(field, "(missing)", "an incremental task's description must have it");
  try {
    return f(*it);
  } catch (const ConfigError& e) {
    // The member's own field below task.<key> (LearnerSettings, given the owner task.learner, names it whole).
    std::string inner = e.field();
    if (inner.rfind(field, 0) != 0) inner = inner.empty() ? field : field + "." + inner;
    throw ConfigError(inner, e.value(), e.why());
  } catch (const nlohmann::json::exception& e) {
    throw ConfigError(field, it->dump(), std::string("malformed: ") + e.what());
  } catch (const StateError& e) {
    throw ConfigError(field, it->dump(), e.what());
  }
}

// One row's training over the snake objective (IncrementalTask::describe()), as `compctl snake --evaluator mpi`
// sends it to the worker ranks; rebuilt only when its description comes out the same.
std::unique_ptr<Task> incremental_task(const nlohmann::json& description) {
  const SnakeLocomotion snake = from_member(description, "objective", [&](const nlohmann::json& objective) {
    if (!objective.is_object()) throw ConfigError("", objective.dump(), "must be a JSON object");
    if (objective.value("name", nlohmann::json()) != "snake-locomotion")
      throw ConfigError("name", objective.value("name", nlohmann::json()).dump(),
                        "an incremental task is rebuilt for the snake-locomotion objective only");
    nlohmann::json settings = objective;
    for (const char* key : {"name", "sub_controller", "mixing", "loss"}) settings.erase(key);
    return SnakeLocomotion(SnakeLocomotionSettings::from_json(settings));
  });
  const CompositionalController frozen =
      from_member(description, "frozen", [](const nlohmann::json& j) { return CompositionalController::from_json(j); });
  const auto task = from_member(description, "task", [](const nlohmann::json& j) { return j.get<std::size_t>(); });
  const LearnerSettings learner = from_member(description, "learner", [](const nlohmann::json& j) {
    if (!j.is_object()) throw ConfigError("", j.dump(), "must be a JSON object");
    return LearnerSettings::from_json(j, "task.learner");
  });
  std::unique_ptr<Task> rebuilt;
  try {
    rebuilt = std::make_unique<IncrementalTask>(frozen, snake, task, snake.settings().prototype(), learner);
  } catch (const ConfigError& e) {  // "task" (the index) or "prototype", of the description
    throw ConfigError("task." + e.field(), e.value(), e.why());
  }
  if (rebuilt->describe() != description)
    throw ConfigError("task", description["name"].dump(), "its description does not rebuild the same task");
  return rebuilt;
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
