#pragma once
/// The sub-controller registry: every sub-controller kind by name (builtin "rnn" and "table"), so that a saved
/// controller loads whatever kinds it holds; a new kind calls register_sub_controller() once before loading.
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "sub_controller.hpp"

namespace compctl {

/// Builds a sub-controller (zero parameters) from its settings. Throws ConfigError naming a bad setting.
using SubControllerFactory = std::function<std::unique_ptr<SubController>(const nlohmann::json& settings)>;

struct SubControllerInfo {
  std::string kind;
  std::string summary;
  SubControllerFactory make;
};

/// Throws std::invalid_argument when the kind is taken or empty, or the factory missing.
void register_sub_controller(SubControllerInfo info);
/// Sorted by kind.
std::vector<SubControllerInfo> registered_sub_controllers();
/// Throws ConfigError ("sub_controller.kind") for an unknown kind, or the factory's ConfigError.
std::unique_ptr<SubController> make_sub_controller(const std::string& kind, const nlohmann::json& settings);

/// {"kind": ..., "settings": {...}, "parameters": [...]}; parameters round-trip bit for bit.
nlohmann::json sub_controller_to_json(const SubController& sub);
/// Inverse of sub_controller_to_json. Throws StateError naming field (e.g. "sub_controllers[2].parameters")
/// when a member is missing or malformed, the kind unknown or the settings invalid.
std::unique_ptr<SubController> sub_controller_from_json(const nlohmann::json& j, const std::string& field);

}  // namespace compctl
