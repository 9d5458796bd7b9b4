#include "fit_task.hpp"

#include <compctl/core/error.hpp>
#include <compctl/core/fields.hpp>
#include <compctl/core/json.hpp>

#include <compctl/tasks/controllers/compositional_controller.hpp>
#include <compctl/tasks/controllers/recurrent_network.hpp>
#include "fitting_objective.hpp"

namespace compctl {

// ---------------------------------------------------------------------------------------------------------
// FitTask

FitTask::FitTask(const std::string& target, const nlohmann::json& settings) : target_(target) {
  const std::string owner = "fit:" + target;
  fitting_target(target);
  if (!settings.is_object()) throw ConfigError(owner, settings.dump(), "task settings must be a JSON object");
  static constexpr const char* kRegion[] = {"init_lower", "init_upper", "gating_init_lower", "gating_init_upper",
                                            "lower",      "upper",      "gating_lower",      "gating_upper"};
  reject_unknown_keys(settings, owner,
                      {"network", "samples", "tau", "pretrained", "init_lower", "init_upper", "gating_init_lower",
                       "gating_init_upper", "lower", "upper", "gating_lower", "gating_upper"});
  nlohmann::json region = nlohmann::json::object();
  for (const char* key : kRegion)
    if (settings.contains(key)) region[key] = settings[key];
  const LearnerSettings learner = LearnerSettings::from_json(region, owner);
  const RecurrentNetworkSettings network =
      RecurrentNetworkSettings::from_json(settings.value("network", nlohmann::json::object()), owner + ".network");
  if (network.inputs != 1)
    throw ConfigError(owner + ".network.inputs", std::to_string(network.inputs),
                      "the cosine is the one input: must be 1");
  const FittingSamples samples = FittingSamples::from_json(settings.value("samples", nlohmann::json::object()));

  CompositionalController controller;
  std::string pretrained;
  if (settings.contains("pretrained")) {
    if (!settings["pretrained"].is_string())
      throw ConfigError(owner + ".pretrained", settings["pretrained"].dump(), "must be the path of a saved controller");
    pretrained = settings["pretrained"].get<std::string>();
    if (settings.contains("tau"))
      throw ConfigError(owner + ".tau", settings["tau"].dump(), "a pretrained controller brings its own tau");
    controller = CompositionalController::load(pretrained);
  } else if (settings.contains("tau")) {
    if (!settings["tau"].is_number()) throw ConfigError(owner + ".tau", settings["tau"].dump(), "must be a number");
    controller = CompositionalController(settings["tau"].get<double>());
  }
  const RecurrentNetwork prototype(network);
  task_ =
      std::make_shared<const IncrementalTask>(controller, FunctionFitting({target}, samples), 0, prototype, learner);

  description_ = {{"name", name()},
                  {"network", network.to_json()},
                  {"samples", {{"steps", samples.steps}, {"period", samples.period}}}};
  const nlohmann::json resolved = learner.to_json();
  for (const char* key : kRegion) description_[key] = resolved[key];
  if (pretrained.empty())
    description_["tau"] = double_to_json(controller.tau());
  else
    description_["pretrained"] = pretrained;
}

std::vector<TaskInfo> fit_task_infos() {
  std::vector<TaskInfo> all;
  for (const auto& t : fitting_targets()) {
    const std::string name = t.name;
    all.push_back({"fit:" + name, "learn " + t.formula + " from a cosine as a new row of a compositional controller",
                   [name](const nlohmann::json& settings) -> std::unique_ptr<Task> {
                     return std::make_unique<FitTask>(name, settings);
                   }});
  }
  return all;
}

}  // namespace compctl
