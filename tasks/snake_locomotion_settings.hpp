#pragma once
/// Everything snake locomotion's objective runs with: the snake, its CPG, the episode, the table range and the
/// styles to learn, read from and written to JSON. Design: docs/snake.md.
#include <compctl/sims/snake_definition.hpp>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include <compctl/tasks/controllers/cpg.hpp>
#include <compctl/tasks/controllers/cpg_table.hpp>
#include <compctl/tasks/controllers/table_sub_controller.hpp>
#include "snake_episode.hpp"

namespace compctl {

/// Everything the objective runs with (JSON: {"snake", "cpg", "episode", "table", "styles"}, all optional).
struct SnakeLocomotionSettings {
  SnakeDefinition snake;
  CpgSettings cpg;
  SnakeEpisodeSettings episode;  ///< E, R_dist, R_side, turn limit, reward mode
  CpgTableRange table;           ///< R_max, X_max
  std::vector<SnakeStyle> styles = {SnakeStyle::straight, SnakeStyle::left, SnakeStyle::right};

  /// Throws ConfigError naming the field: "snake.<field>", "cpg.<field>", "episode.<field>", "table.<field>",
  /// "styles" (empty, or a style twice: rows are named after their styles).
  void validate() const;
  /// Every field; styles by name.
  nlohmann::json to_json() const;
  /// Reads an object over the defaults and validates. Throws ConfigError naming an unknown, ill-typed or
  /// invalid field ("styles[1]" for an unknown style name).
  static SnakeLocomotionSettings from_json(const nlohmann::json& j);
  /// The sub-controller every style trains: {n x logistic, scale R_max} then {n x tanh, scale X_max}.
  TableSubController prototype() const;
};

/// "straight,left" or a JSON array of names into styles. Throws ConfigError (field) naming a bad name.
std::vector<SnakeStyle> parse_snake_styles(const std::vector<std::string>& names, const std::string& field);

}  // namespace compctl
