#include "snake_locomotion_settings.hpp"

#include <compctl/core/error.hpp>
#include <compctl/core/fields.hpp>
#include <compctl/core/names.hpp>

#include "snake_settings_json.hpp"

namespace compctl {
namespace {

nlohmann::json style_names(const std::vector<SnakeStyle>& styles) {
  nlohmann::json names = nlohmann::json::array();
  for (SnakeStyle s : styles) names.push_back(to_string(s));
  return names;
}

}  // namespace

// ---------------------------------------------------------------------------------------------------------
// SnakeLocomotionSettings

std::vector<SnakeStyle> parse_snake_styles(const std::vector<std::string>& names, const std::string& field) {
  std::vector<SnakeStyle> styles;
  for (std::size_t i = 0; i < names.size(); ++i) {
    try {
      styles.push_back(parse_snake_style(names[i]));
    } catch (const ConfigError&) {
      throw ConfigError(field, "'" + names[i] + "'", "must be straight, left or right");
    }
  }
  return styles;
}

void SnakeLocomotionSettings::validate() const {
  validate_snake_definition(snake);
  cpg.validate();
  episode.validate();
  table.validate();
  if (styles.empty()) throw ConfigError("styles", "[]", "at least one style is needed");
  for (std::size_t i = 0; i < styles.size(); ++i)
    for (std::size_t j = 0; j < i; ++j)
      if (styles[i] == styles[j])
        throw ConfigError("styles", style_names(styles).dump(),
                          "names '" + to_string(styles[i]) + "' twice; each style is one row, named after it");
}

nlohmann::json SnakeLocomotionSettings::to_json() const {
  return {{"snake", compctl::to_json(snake)},
          {"cpg", compctl::to_json(cpg)},
          {"episode", compctl::to_json(episode)},
          {"table", compctl::to_json(table)},
          {"styles", style_names(styles)}};
}

SnakeLocomotionSettings SnakeLocomotionSettings::from_json(const nlohmann::json& j) {
  if (!j.is_object()) throw ConfigError("locomotion", j.dump(), "must be a JSON object");
  reject_unknown_keys(j, "", {"snake", "cpg", "episode", "table", "styles"});
  SnakeLocomotionSettings s;
  if (j.contains("snake")) s.snake = snake_definition_from_json(j["snake"]);
  if (j.contains("cpg")) s.cpg = cpg_settings_from_json(j["cpg"]);
  if (j.contains("episode")) s.episode = snake_episode_settings_from_json(j["episode"]);
  if (j.contains("table")) s.table = cpg_table_range_from_json(j["table"]);
  if (j.contains("styles")) {
    const nlohmann::json& a = j["styles"];
    if (!a.is_array()) throw ConfigError("styles", a.dump(), "must be an array of style names");
    s.styles.clear();
    for (std::size_t i = 0; i < a.size(); ++i) {
      if (!a[i].is_string()) throw ConfigError(indexed("styles", i), a[i].dump(), "must be straight, left or right");
      s.styles.push_back(parse_snake_styles({a[i].get<std::string>()}, indexed("styles", i)).front());
    }
  }
  s.validate();
  return s;
}

TableSubController SnakeLocomotionSettings::prototype() const {
  const int n = snake.joint_count();
  TableDecode decode;
  decode.segments.push_back(TableSegment{n, TableTransform::logistic, table.amplitude_max, 0.0});
  decode.segments.push_back(TableSegment{n, TableTransform::tanh, table.offset_max, 0.0});
  return TableSubController(std::move(decode), 0);
}

}  // namespace compctl
