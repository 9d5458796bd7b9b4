#include "snake_table_task.hpp"

#include <cmath>
#include <stdexcept>

#include <compctl/core/error.hpp>

#include "snake_settings_json.hpp"

namespace compctl {
namespace {

double read_number(const nlohmann::json& s, const std::string& owner, const char* field, double fallback) {
  const auto it = s.find(field);
  if (it == s.end()) return fallback;
  if (!it->is_number()) throw ConfigError(owner + "." + field, it->dump(), "must be a number");
  return it->get<double>();
}

}  // namespace

void SnakeTableSettings::validate() const {
  snake.validate();
  cpg.validate();
  episode.validate();
  table.validate();
  if (!(std::isfinite(init_lower) && std::isfinite(init_upper) && init_lower < init_upper))
    throw ConfigError("init_lower", value_text(init_lower),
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
  return {{"name", name()},
          {"snake", to_json(settings_.snake)},
          {"cpg", to_json(settings_.cpg)},
          {"episode", to_json(settings_.episode)},
          {"table", to_json(settings_.table)},
          {"init_lower", settings_.init_lower},
          {"init_upper", settings_.init_upper}};
}

std::vector<TaskInfo> snake_table_task_infos() {
  std::vector<TaskInfo> all;
  for (SnakeStyle style : {SnakeStyle::straight, SnakeStyle::left, SnakeStyle::right}) {
    const std::string name = "snake-table:" + to_string(style);
    std::string summary = "planar snake, one CPG table (2 genes per joint), style ";
    summary += to_string(style);
    summary += ", fitness = -reward of one 6 s episode";
    all.push_back({name, summary, [style, name](const nlohmann::json& s) -> std::unique_ptr<Task> {
                     for (const auto& [key, value] : s.items())
                       if (key != "snake" && key != "cpg" && key != "episode" && key != "table" &&
                           key != "init_lower" && key != "init_upper")
                         throw ConfigError(
                             name + "." + key, value.dump(),
                             "unknown setting; known: snake, cpg, episode, table, init_lower, init_upper");
                     SnakeTableSettings settings;
                     if (s.contains("snake")) settings.snake = snake_definition_from_json(s["snake"]);
                     if (s.contains("cpg")) settings.cpg = cpg_settings_from_json(s["cpg"]);
                     if (s.contains("episode")) settings.episode = snake_episode_settings_from_json(s["episode"]);
                     if (s.contains("table")) settings.table = cpg_table_range_from_json(s["table"]);
                     settings.init_lower = read_number(s, name, "init_lower", settings.init_lower);
                     settings.init_upper = read_number(s, name, "init_upper", settings.init_upper);
                     return std::make_unique<SnakeTableTask>(style, settings);
                   }});
  }
  return all;
}

}  // namespace compctl
