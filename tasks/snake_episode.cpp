#include "snake_episode.hpp"
#include "snake_settings_json.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <compctl/core/error.hpp>
#include <compctl/core/json.hpp>
#include <compctl/sims/snake_simulation.hpp>

namespace compctl {

std::string to_string(SnakeStyle style) {
  switch (style) {
    case SnakeStyle::straight:
      return "straight";
    case SnakeStyle::left:
      return "left";
    case SnakeStyle::right:
      return "right";
  }
  return "straight";
}

SnakeStyle parse_snake_style(const std::string& name) {
  for (SnakeStyle style : {SnakeStyle::straight, SnakeStyle::left, SnakeStyle::right})
    if (to_string(style) == name) return style;
  throw ConfigError("style", "'" + name + "'", "must be straight, left or right");
}

std::string to_string(SnakeRewardMode mode) { return mode == SnakeRewardMode::forward ? "forward" : "paper"; }

SnakeRewardMode parse_snake_reward_mode(const std::string& name) {
  for (SnakeRewardMode mode : {SnakeRewardMode::paper, SnakeRewardMode::forward})
    if (to_string(mode) == name) return mode;
  throw ConfigError("episode.reward_mode", "'" + name + "'", "must be paper or forward");
}

double side_sign(SnakeStyle style) {
  switch (style) {
    case SnakeStyle::left:
      return 1.0;
    case SnakeStyle::right:
      return -1.0;
    case SnakeStyle::straight:
      return 0.0;
  }
  return 0.0;
}

double snake_reward(SnakeStyle style, double distance, double forward, double side,
                    const SnakeEpisodeSettings& settings) {
  const double progress = settings.reward_mode == SnakeRewardMode::forward ? std::max(forward, 0.0) : distance;
  return settings.distance_reward * std::log(progress + 1.0) + side_sign(style) * settings.side_reward * side;
}

SnakeEpisodeResult run_snake_episode(const SnakeDefinition& definition, const CpgSettings& cpg_settings,
                                     const SnakeEpisodeSettings& settings, std::span<const double> amplitudes,
                                     std::span<const double> offsets, SnakeStyle style) {
  settings.validate();
  validate_snake_definition(definition);  // a ConfigError (exit 2), not sims' std::invalid_argument
  SnakeSimulation sim(definition);
  Cpg cpg(sim.joint_count(), cpg_settings);
  cpg.set_table(amplitudes, offsets);

  const double dt = definition.substep_duration();
  const double heading0 = sim.head_heading();
  const SnakeStartFrame frame(sim.centre_of_mass(), heading0);
  const double turn_sign = side_sign(style);

  SnakeEpisodeResult result;
  if (settings.record_trajectories) {
    result.head_trajectory.reserve(static_cast<std::size_t>(settings.control_steps) + 1);
    result.centre_of_mass_trajectory.reserve(static_cast<std::size_t>(settings.control_steps) + 1);
    result.head_trajectory.push_back(frame.to_local(sim.head_position()));
    result.centre_of_mass_trajectory.push_back(frame.to_local(sim.centre_of_mass()));
  }
  std::vector<double> targets(static_cast<std::size_t>(sim.joint_count()));
  for (int step = 0; step < settings.control_steps; ++step) {
    for (int k = 0; k < definition.substeps; ++k) {
      cpg.advance(dt);
      cpg.outputs(targets);
      sim.set_joint_targets(targets);
      sim.substep();
    }
    result.steps = step + 1;
    if (settings.record_trajectories) {
      result.head_trajectory.push_back(frame.to_local(sim.head_position()));
      result.centre_of_mass_trajectory.push_back(frame.to_local(sim.centre_of_mass()));
    }
    if (turn_sign != 0.0 && turn_sign * (sim.head_heading() - heading0) >= settings.turn_limit) {
      result.turn_reached = true;
      break;
    }
  }

  const Vec2 displacement = frame.to_local(sim.centre_of_mass());
  result.forward = displacement.x;
  result.side = displacement.y;
  result.distance = std::hypot(displacement.x, displacement.y);
  result.heading_degrees = (sim.head_heading() - heading0) * (180.0 / std::numbers::pi);
  result.reward = snake_reward(style, result.distance, result.forward, result.side, settings);
  return result;
}

SnakeEpisodeResult run_snake_episode(const SnakeDefinition& definition, const CpgSettings& cpg,
                                     const SnakeEpisodeSettings& settings, const CpgTable& table, SnakeStyle style) {
  return run_snake_episode(definition, cpg, settings, table.amplitudes, table.offsets, style);
}

nlohmann::json to_json(const SnakeEpisodeResult& episode) {
  const auto points = [](const std::vector<Vec2>& path) {
    nlohmann::json a = nlohmann::json::array();
    for (const Vec2& p : path) a.push_back({p.x, p.y});
    return a;
  };
  return {{"reward", double_to_json(episode.reward)},
          {"distance", double_to_json(episode.distance)},
          {"side", double_to_json(episode.side)},
          {"forward", double_to_json(episode.forward)},
          {"heading_degrees", double_to_json(episode.heading_degrees)},
          {"steps", episode.steps},
          {"turn_reached", episode.turn_reached},
          {"head_trajectory", points(episode.head_trajectory)},
          {"centre_of_mass_trajectory", points(episode.centre_of_mass_trajectory)}};
}

}  // namespace compctl
