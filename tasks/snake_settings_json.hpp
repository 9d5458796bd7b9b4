#pragma once
/// JSON for the snake's settings structs, so that snake tasks can describe themselves and be rebuilt from
/// the task registry. Every field is optional when reading (missing fields keep the struct's default);
/// unknown fields and wrong types are errors. Angles are radians, as in the structs.
#include <cstddef>
#include <initializer_list>
#include <nlohmann/json.hpp>
#include <string>

#include <compctl/sims/snake_definition.hpp>

#include <compctl/tasks/controllers/cpg.hpp>
#include <compctl/tasks/controllers/cpg_table.hpp>
#include "snake_episode.hpp"

namespace compctl {

/// Every field of the struct, by its C++ name (enums by name: "reward_mode": "paper").
nlohmann::json to_json(const SnakeDefinition& definition);
nlohmann::json to_json(const CpgSettings& settings);
nlohmann::json to_json(const SnakeEpisodeSettings& settings);
nlohmann::json to_json(const CpgTableRange& range);

/// Each reads an object over the defaults and validates the result. Throws ConfigError naming
/// "snake.<field>" (resp. "cpg.", "episode.", "table.") for an unknown field, a wrong type or a bad value.
SnakeDefinition snake_definition_from_json(const nlohmann::json& j);
/// SnakeDefinition::validate(), its error as a ConfigError (sims/ throws standard exceptions only).
void validate_snake_definition(const SnakeDefinition& definition);
CpgSettings cpg_settings_from_json(const nlohmann::json& j);
SnakeEpisodeSettings snake_episode_settings_from_json(const nlohmann::json& j);
CpgTableRange cpg_table_range_from_json(const nlohmann::json& j);

}  // namespace compctl
