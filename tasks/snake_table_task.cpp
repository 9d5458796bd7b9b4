#include "snake_table_task.hpp"

#include <cmath>
#include <stdexcept>

#include <compctl/core/error.hpp>
#include <compctl/core/fields.hpp>

#include "snake_settings_json.hpp"

namespace compctl {
// The settings' own fields (core/fields.hpp); the parts have their own lists (snake_settings_json.hpp).
template <typename V>
void visit(SnakeTableSettings& s, V&& v) {
  v("init_lower", s.init_lower);
  v("init_upper", s.init_upper);
}

void SnakeTableSettings::validate() const {
  validate_snake_definition(snake);
  cpg.validate();
  episode.validate();
  table.validate();
  if (!(std::isfinite(init_lower) && std::isfinite(init_upper) && init_lower < init_upper))
    throw ConfigError(
        "init_lower", value_text(init_lower),
        "the initial region must be finite with init_lower < init_upper (" + value_text(init_upper) + ")");
}

SnakeTableTask::SnakeTableTask(SnakeStyle style, SnakeTableSettings settings)
    : style_(style), settings_(std::move(settings)) {
  settings_.validate();
}

std::string SnakeTableTask::name() const { return "snake-table:" + to_string(style_); }

SearchSpace SnakeTableTask::search_space() const {
  return SearchSpace::unbounded(2 * settings_.snake.joint_count(), settings_.init_lower, settings_.init_upper);
}

CpgTable SnakeTableTask::table(const Genotype& x) const {
  const Eigen::Index expected = 2 * settings_.snake.joint_count();
  if (x.size() != expected) {
    std::string message = name();
    message += ": genotype of dimension ";
    message += std::to_string(x.size());
    message += ", expected ";
    message += std::to_string(expected);
    throw std::invalid_argument(message);
  }
  return decode_cpg_table(x, settings_.table);
}

SnakeEpisodeResult SnakeTableTask::episode(const Genotype& x) const {
  return run_snake_episode(settings_.snake, settings_.cpg, settings_.episode, table(x), style_);
}

double SnakeTableTask::evaluate(const Genotype& x, const EvalContext&) const {
  SnakeEpisodeSettings quick = settings_.episode;
  quick.record_trajectories = false;
  return -run_snake_episode(settings_.snake, settings_.cpg, quick, table(x), style_).reward;
}

nlohmann::json SnakeTableTask::describe() const {
  nlohmann::json j = fields_to_json(settings_);
  j["name"] = name();
  j["snake"] = to_json(settings_.snake);
  j["cpg"] = to_json(settings_.cpg);
  j["episode"] = to_json(settings_.episode);
  j["table"] = to_json(settings_.table);
  return j;
}

std::vector<TaskInfo> snake_table_task_infos() {
  std::vector<TaskInfo> all;
  for (SnakeStyle style : {SnakeStyle::straight, SnakeStyle::left, SnakeStyle::right}) {
    const std::string name = "snake-table:" + to_string(style);
    std::string summary = "planar snake, one CPG table (2 genes per joint), style ";
    summary += to_string(style);
    summary += ", fitness = -reward of one 6 s episode";
    all.push_back({name, summary, [style, name](const nlohmann::json& s) -> std::unique_ptr<Task> {
                     SnakeTableSettings settings;
                     read_fields(s, name, settings, {"snake", "cpg", "episode", "table"});
                     if (s.contains("snake")) settings.snake = snake_definition_from_json(s["snake"]);
                     if (s.contains("cpg")) settings.cpg = cpg_settings_from_json(s["cpg"]);
                     if (s.contains("episode")) settings.episode = snake_episode_settings_from_json(s["episode"]);
                     if (s.contains("table")) settings.table = cpg_table_range_from_json(s["table"]);
                     return std::make_unique<SnakeTableTask>(style, settings);
                   }});
  }
  return all;
}

}  // namespace compctl
