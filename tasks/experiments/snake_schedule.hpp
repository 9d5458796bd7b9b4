#pragma once
/// Steering a trained snake: one episode whose style changes while it moves, by a schedule or by a rule heading
/// for a goal. Design (blending, frames, the goal rule): docs/snake.md.
#include <Eigen/Core>
#include <compctl/sims/snake_simulation.hpp>
#include <compctl/sims/vec2.hpp>
#include <functional>
#include <numbers>
#include <optional>
#include <string>
#include <vector>

#include <compctl/tasks/controllers/compositional_controller.hpp>
#include <compctl/tasks/controllers/cpg_table.hpp>
#include <compctl/tasks/snake_episode.hpp>
#include <compctl/tasks/snake_locomotion.hpp>

namespace compctl {

/// One piece of a schedule: a style held for a duration (s).
struct SnakeScheduleEntry {
  SnakeStyle style = SnakeStyle::straight;
  double duration = 0.0;
  friend bool operator==(const SnakeScheduleEntry&, const SnakeScheduleEntry&) = default;
};

/// "straight:2,left:3,right:3" (style:seconds). Throws ConfigError(field) for an empty list, an unknown
/// style, or a duration that is not a finite number > 0.
std::vector<SnakeScheduleEntry> parse_snake_schedule(const std::string& text, const std::string& field = "schedule");

/// The bearing rule of the goal seeker (docs/snake.md); angles in radians.
struct SnakeGoalRule {
  double turn_on = 20.0 * std::numbers::pi / 180.0;    ///< start turning when |bearing| exceeds this
  double turn_off = 5.0 * std::numbers::pi / 180.0;    ///< back to straight when |bearing| is below this
  int decision_steps = 1;                              ///< decide every this many control steps
  double max_turn = 210.0 * std::numbers::pi / 180.0;  ///< escape after turning this much (0: never)
  int escape_steps = 160;                              ///< control steps straight when escaping (8 s)

  /// Throws ConfigError ("goal.turn_on", ...) unless 0 <= turn_off < turn_on <= pi, decision_steps >= 1,
  /// max_turn >= 0 and escape_steps >= 1.
  void validate() const;
  /// The style to use next, given the one in use and the bearing (rad, left positive).
  SnakeStyle decide(SnakeStyle current, double bearing) const;
};

/// Where to go and when to give up.
struct SnakeGoal {
  Vec2 position;             ///< m, the snake's initial frame
  double radius = 0.3;       ///< m: arrived when the head is this close
  double time_limit = 60.0;  ///< s
  SnakeGoalRule rule;

  /// Throws ConfigError ("goal.position", "goal.radius", "goal.time_limit", the rule's fields).
  void validate() const;
};

/// angle of (goal - head) - angle of (head - centre of mass), wrapped to (-pi, pi].
double snake_goal_bearing(Vec2 head, Vec2 centre_of_mass, Vec2 goal);

/// One control step of a steered run (record 0 is the start, before the first step; record i > 0 is the
/// state after step i with the style, weights and table step i ran with).
struct SnakeSteeringRecord {
  double time = 0.0;  ///< s
  Vec2 head;
  Vec2 centre_of_mass;
  double heading = 0.0;                     ///< rad, unwrapped, left positive
  SnakeStyle style = SnakeStyle::straight;  ///< the target style (the row being blended towards)
  double blend = 1.0;                       ///< a: 1 when the row is the target's own
  Eigen::VectorXd weights;                  ///< the gating weights in use (the controller's task_count())
  CpgTable table;                           ///< the table given to the CPG
  std::vector<SegmentPose> segments;        ///< head first, initial frame, angle relative to the initial heading
};

/// A change of target style.
struct SnakeSwitch {
  int step = 0;  ///< the first control step (1-based, as records) run towards the new style
  double time = 0.0;
  SnakeStyle from = SnakeStyle::straight;
  SnakeStyle to = SnakeStyle::straight;
};

/// What a steered run did.
struct SnakeSteeredRun {
  std::vector<SnakeSteeringRecord> records;  ///< steps + 1
  std::vector<SnakeSwitch> switches;
  int steps = 0;
  double control_step = 0.05;        ///< s
  std::optional<SnakeGoal> goal;     ///< for goal runs
  bool arrived = false;              ///< goal runs: the head came within the radius
  double arrival_time = 0.0;         ///< s, when arrived
  double final_goal_distance = 0.0;  ///< m, goal runs
};

/// Chooses the target style before each control step from the latest record (the state so far) and the
/// 0-based index of the step about to run.
using SnakeStyleChooser = std::function<SnakeStyle(const SnakeSteeringRecord& latest, int step)>;
/// Ends the run after a step when it returns true.
using SnakeStopRule = std::function<bool(const SnakeSteeringRecord& latest)>;

/// The general steered run: at most max_steps control steps, style from choose, blend (s) as in docs/snake.md, stop
/// after a step when stop says so. Each style's row is the controller row named after it. Throws ConfigError ("blend",
/// "steps") for blend < 0 or not finite, max_steps < 1; StateError when the controller does not fit or lacks a row for
/// a chosen style.
SnakeSteeredRun run_snake_steered(const SnakeLocomotion& objective, const CompositionalController& controller,
                                  int max_steps, double blend, const SnakeStyleChooser& choose,
                                  const SnakeStopRule& stop = {});

/// A schedule: entry i starts at control step round(sum of earlier durations / control_step); the run lasts
/// round(total / control_step) steps. Throws as run_snake_steered, ConfigError ("schedule") when empty, a
/// duration is not > 0, or the whole schedule is shorter than one control step.
SnakeSteeredRun run_snake_schedule(const SnakeLocomotion& objective, const CompositionalController& controller,
                                   const std::vector<SnakeScheduleEntry>& schedule, double blend = 0.0);

/// One style held for `steps` control steps; if stop_at_turn_limit, ends where run_snake_episode ends a
/// turning episode (heading at the objective's turn limit towards the turn). Its records replay the episode
/// objective.episode() runs, bit for bit.
SnakeSteeredRun run_snake_style(const SnakeLocomotion& objective, const CompositionalController& controller,
                                SnakeStyle style, int steps, bool stop_at_turn_limit);

/// Goal seeking by the rule (docs/snake.md), starting straight. Throws as run_snake_steered and
/// SnakeGoal::validate.
SnakeSteeredRun run_snake_goal(const SnakeLocomotion& objective, const CompositionalController& controller,
                               const SnakeGoal& goal, double blend = 0.0);

/// {"control_step", "steps", "styles": row names, "switches": [{"step", "time", "from", "to"}], "records": [{"t",
/// "head", "com", "heading", "style", "blend", "weights", "amplitudes", "offsets", "segments": [[x, y, angle]...]}],
/// and for goal runs "goal": {"position", "radius", "time_limit", "turn_on", "turn_off", "decision_steps"},
/// "arrived", "arrival_time", "final_goal_distance"}; doubles exact.
nlohmann::json to_json(const SnakeSteeredRun& run, const CompositionalController& controller);

}  // namespace compctl
