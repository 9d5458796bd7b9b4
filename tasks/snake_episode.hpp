#pragma once
/// One snake episode as a pure function: a fresh SnakeSimulation driven by a Cpg with a fixed table (R, X), scored
/// with the paper's reward. Frames, reward and forward mode: docs/snake.md.
#include <cmath>
#include <nlohmann/json.hpp>
#include <numbers>
#include <span>
#include <string>
#include <vector>

#include <compctl/sims/snake_definition.hpp>
#include <compctl/sims/vec2.hpp>

#include <compctl/tasks/controllers/cpg.hpp>
#include <compctl/tasks/controllers/cpg_table.hpp>

namespace compctl {

/// The three locomotion styles of the paper; they differ only in beta and the turn ending.
enum class SnakeStyle { straight, left, right };
/// Which distance the reward counts.
enum class SnakeRewardMode {
  paper,    ///< R_dist log(d + 1) + beta R_side s
  forward,  ///< R_dist log(max(f, 0) + 1) + beta R_side s
};

/// "straight", "left", "right".
std::string to_string(SnakeStyle style);
/// Throws ConfigError (field "style") for another name.
SnakeStyle parse_snake_style(const std::string& name);
/// "paper", "forward".
std::string to_string(SnakeRewardMode mode);
/// Throws ConfigError (field "episode.reward_mode") for another name.
SnakeRewardMode parse_snake_reward_mode(const std::string& name);
/// beta: +1 left, -1 right, 0 straight.
double side_sign(SnakeStyle style);

/// The frame an episode reports positions in: origin at the snake's centre of mass at the start, x along the
/// head's initial heading, y to its left (docs/snake.md).
struct SnakeStartFrame {
  SnakeStartFrame(Vec2 origin, double heading0)
      : origin(origin), heading0(heading0), c(std::cos(heading0)), s(std::sin(heading0)) {}
  /// p, a world position, in this frame.
  Vec2 to_local(Vec2 p) const {
    const double dx = p.x - origin.x;
    const double dy = p.y - origin.y;
    return {c * dx + s * dy, -s * dx + c * dy};
  }
  Vec2 origin;      ///< the centre of mass at the start (world)
  double heading0;  ///< the head's initial heading (rad, world)
  double c, s;      ///< cos and sin of heading0
};

/// The episode's length and reward constants; the paper's values by default.
struct SnakeEpisodeSettings {
  int control_steps = 120;                           ///< E: 120 x 50 ms = 6 s
  double distance_reward = 10.0;                     ///< R_dist
  double side_reward = 20.0;                         ///< R_side
  double turn_limit = 2.0 * std::numbers::pi / 3.0;  ///< rad (120 degrees): turning episodes end there
  SnakeRewardMode reward_mode = SnakeRewardMode::paper;
  bool record_trajectories = true;  ///< fill the result's trajectories (cheap)

  /// Throws ConfigError naming the bad field ("episode.control_steps") and its value.
  void validate() const;
};

/// What an episode measured. Compared with == for bit-for-bit determinism tests.
struct SnakeEpisodeResult {
  double reward = 0.0;           ///< the reward (to maximise; SnakeTableTask minimises -reward)
  double distance = 0.0;         ///< d (m)
  double side = 0.0;             ///< s (m), left positive
  double forward = 0.0;          ///< f (m), along the initial heading
  double heading_degrees = 0.0;  ///< final head heading against the initial one, unwrapped, left positive
  int steps = 0;                 ///< control steps run (fewer than control_steps when the turn ended it)
  bool turn_reached = false;     ///< a turning episode ended at turn_limit
  /// The head's and the centre of mass's positions in the initial frame, one point per control step with
  /// the start first (steps + 1 points); empty unless record_trajectories.
  std::vector<Vec2> head_trajectory;
  std::vector<Vec2> centre_of_mass_trajectory;
  friend bool operator==(const SnakeEpisodeResult&, const SnakeEpisodeResult&) = default;
};

/// reward, distance, side, forward, heading_degrees, steps, turn_reached and both trajectories as [[x, y], ...].
nlohmann::json to_json(const SnakeEpisodeResult& episode);

/// The reward of a displacement (d, f, s in metres) for a style under settings' mode and constants.
double snake_reward(SnakeStyle style, double distance, double forward, double side,
                    const SnakeEpisodeSettings& settings);

/// Runs one episode. amplitudes (R_i >= 0) and offsets (X_i) in radians, one per joint, head first.
/// Throws ConfigError for invalid definition or settings (naming the field), std::invalid_argument when a
/// table's size differs from the joint count or a value is not finite (or an amplitude negative).
SnakeEpisodeResult run_snake_episode(const SnakeDefinition& definition, const CpgSettings& cpg,
                                     const SnakeEpisodeSettings& settings, std::span<const double> amplitudes,
                                     std::span<const double> offsets, SnakeStyle style);
/// The same with a CpgTable.
SnakeEpisodeResult run_snake_episode(const SnakeDefinition& definition, const CpgSettings& cpg,
                                     const SnakeEpisodeSettings& settings, const CpgTable& table, SnakeStyle style);

}  // namespace compctl
