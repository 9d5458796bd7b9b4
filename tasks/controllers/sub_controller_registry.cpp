#include "sub_controller_registry.hpp"

#include <compctl/core/error.hpp>
#include <compctl/core/json.hpp>
#include <compctl/core/registry.hpp>

#include "recurrent_network.hpp"
#include "table_sub_controller.hpp"

namespace compctl {
namespace {

std::vector<SubControllerInfo> builtin_sub_controllers() {
  std::vector<SubControllerInfo> all;
  all.push_back({"rnn", "fully connected tanh recurrent network without biases (the paper's eq. 2)",
                 [](const nlohmann::json& s) -> std::unique_ptr<SubController> {
                   return std::make_unique<RecurrentNetwork>(RecurrentNetworkSettings::from_json(s));
                 }});
  all.push_back({"table", "a constant table decoded from its genes (CPG amplitudes and offsets)",
                 [](const nlohmann::json& s) -> std::unique_ptr<SubController> {
                   return std::make_unique<TableSubController>(TableSubController::from_settings(s));
                 }});
  return all;
}

Registry<SubControllerInfo>& registry() {
  // Never destroyed: controllers may be loaded while other static objects are torn down.
  static auto* instance = new Registry<SubControllerInfo>(&SubControllerInfo::kind, "register_sub_controller", "a kind",
                                                          builtin_sub_controllers());
  return *instance;
}

}  // namespace

void register_sub_controller(SubControllerInfo info) { registry().add(std::move(info)); }

std::vector<SubControllerInfo> registered_sub_controllers() { return registry().all(); }

std::unique_ptr<SubController> make_sub_controller(const std::string& kind, const nlohmann::json& settings) {
  const std::optional<SubControllerInfo> info = registry().find(kind);
  if (!info) throw ConfigError("sub_controller.kind", "'" + kind + "'", "unknown sub-controller kind");
  return info->make(settings.is_null() ? nlohmann::json::object() : settings);
}

nlohmann::json sub_controller_to_json(const SubController& sub) {
  return {{"kind", sub.kind()}, {"settings", sub.settings()}, {"parameters", vector_to_json(sub.parameters())}};
}

std::unique_ptr<SubController> sub_controller_from_json(const nlohmann::json& j, const std::string& field) {
  if (!j.is_object()) throw StateError("'" + field + "' must be an object, got " + j.dump());
  for (const char* key : {"kind", "settings", "parameters"})
    if (!j.contains(key)) throw StateError("'" + field + "." + key + "' is missing");
  if (!j["kind"].is_string()) throw StateError("'" + field + ".kind' must be a string, got " + j["kind"].dump());
  std::unique_ptr<SubController> sub;
  try {
    sub = make_sub_controller(j["kind"].get<std::string>(), j["settings"]);
  } catch (const ConfigError& e) {
    if (e.field() == "sub_controller.kind") throw StateError("'" + field + ".kind': " + e.what());
    throw StateError("'" + field + ".settings' is invalid: " + e.what());
  }
  const Eigen::VectorXd p = vector_from_json(j["parameters"], field + ".parameters");
  if (p.size() != sub->parameter_count())
    throw StateError("'" + field + ".parameters' has " + std::to_string(p.size()) + " values, the " + sub->kind() +
                     " needs " + std::to_string(sub->parameter_count()));
  sub->set_parameters(p);
  return sub;
}

}  // namespace compctl
