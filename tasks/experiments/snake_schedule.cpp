#include "snake_schedule.hpp"

#include <algorithm>
#include <cmath>
#include <compctl/core/error.hpp>
#include <compctl/core/json.hpp>
#include <cstdlib>
#include <sstream>

#include <compctl/tasks/controllers/cpg.hpp>

namespace compctl {
namespace {

double wrap_angle(double a) {
  a = std::remainder(a, 2.0 * std::numbers::pi);  // [-pi, pi]
  return a <= -std::numbers::pi ? a + 2.0 * std::numbers::pi : a;
}

SnakeSteeringRecord observe(const SnakeSimulation& sim, const SnakeStartFrame& frame) {
  SnakeSteeringRecord r;
  r.time = sim.time();
  r.head = frame.to_local(sim.head_position());
  r.centre_of_mass = frame.to_local(sim.centre_of_mass());
  r.heading = sim.head_heading() - frame.heading0;
  for (const SegmentPose& p : sim.segment_poses())
    r.segments.push_back(SegmentPose{frame.to_local(p.position), p.angle - frame.heading0});
  return r;
}

nlohmann::json point(Vec2 p) { return nlohmann::json::array({double_to_json(p.x), double_to_json(p.y)}); }

}  // namespace

std::vector<SnakeScheduleEntry> parse_snake_schedule(const std::string& spec, const std::string& field) {
  std::vector<SnakeScheduleEntry> entries;
  std::stringstream in(spec);
  std::string item;
  while (std::getline(in, item, ',')) {
    const std::size_t colon = item.find(':');
    if (colon == std::string::npos)
      throw ConfigError(field, "'" + item + "'", "each entry is style:seconds, e.g. straight:2,left:3");
    SnakeScheduleEntry e;
    try {
      e.style = parse_snake_style(item.substr(0, colon));
    } catch (const ConfigError&) {
      throw ConfigError(field, "'" + item + "'", "the style must be straight, left or right");
    }
    const std::string number = item.substr(colon + 1);
    char* end = nullptr;
    e.duration = std::strtod(number.c_str(), &end);
    if (number.empty() || end != number.c_str() + number.size() || !std::isfinite(e.duration) || e.duration <= 0.0)
      throw ConfigError(field, "'" + item + "'", "the duration must be a number of seconds > 0");
    entries.push_back(e);
  }
  if (entries.empty()) throw ConfigError(field, "'" + spec + "'", "needs at least one style:seconds entry");
  return entries;
}

void SnakeGoalRule::validate() const {
  if (!(std::isfinite(turn_on) && turn_on > 0.0 && turn_on <= std::numbers::pi))
    throw ConfigError("goal.turn_on", value_text(turn_on), "must be in (0, pi] radians");
  if (!(std::isfinite(turn_off) && turn_off >= 0.0 && turn_off < turn_on))
    throw ConfigError("goal.turn_off", value_text(turn_off), "must be >= 0 and < goal.turn_on (hysteresis)");
  if (decision_steps < 1) throw ConfigError("goal.decision_steps", std::to_string(decision_steps), "must be >= 1");
  if (!(std::isfinite(max_turn) && max_turn >= 0.0))
    throw ConfigError("goal.max_turn", value_text(max_turn), "must be >= 0 radians (0: no escape)");
  if (escape_steps < 1) throw ConfigError("goal.escape_steps", std::to_string(escape_steps), "must be >= 1");
}

SnakeStyle SnakeGoalRule::decide(SnakeStyle current, double bearing) const {
  if (bearing > turn_on) return SnakeStyle::left;
  if (bearing < -turn_on) return SnakeStyle::right;
  if (std::abs(bearing) < turn_off) return SnakeStyle::straight;
  return current;
}

void SnakeGoal::validate() const {
  if (!(std::isfinite(position.x) && std::isfinite(position.y)))
    throw ConfigError("goal.position", value_text(position.x) + "," + value_text(position.y), "must be finite");
  if (!(std::isfinite(radius) && radius > 0.0)) throw ConfigError("goal.radius", value_text(radius), "must be > 0 (m)");
  if (!(std::isfinite(time_limit) && time_limit > 0.0 && time_limit <= 3600.0))
    throw ConfigError("goal.time_limit", value_text(time_limit), "must be in (0, 3600] seconds");
  rule.validate();
}

double snake_goal_bearing(Vec2 head, Vec2 centre_of_mass, Vec2 goal) {
  const double body = std::atan2(head.y - centre_of_mass.y, head.x - centre_of_mass.x);
  return wrap_angle(std::atan2(goal.y - head.y, goal.x - head.x) - body);
}

SnakeSteeredRun run_snake_steered(const SnakeLocomotion& objective, const CompositionalController& controller,
                                  int max_steps, double blend, const SnakeStyleChooser& choose,
                                  const SnakeStopRule& stop) {
  if (!(std::isfinite(blend) && blend >= 0.0)) throw ConfigError("blend", value_text(blend), "must be >= 0 seconds");
  if (max_steps < 1 || max_steps > 10000000)
    throw ConfigError("steps", std::to_string(max_steps), "must be between 1 and 10000000 control steps");
  objective.check_controller(controller);
  const SnakeLocomotionSettings& settings = objective.settings();
  const SnakeDefinition& definition = settings.snake;

  // Each style's row (the first row named after it) and its mixed table, computed once.
  struct Row {
    bool present = false;
    Eigen::VectorXd weights;
    CpgTable table;
  };
  Row rows[3];
  for (std::size_t k = 0; k < controller.task_count(); ++k) {
    for (SnakeStyle s : {SnakeStyle::straight, SnakeStyle::left, SnakeStyle::right}) {
      Row& r = rows[static_cast<int>(s)];
      if (controller.task_name(k) != to_string(s) || r.present) continue;
      r.present = true;
      r.weights = controller.gating_weights(k);
      r.table = objective.mixed_table(controller, k);
    }
  }
  auto row = [&](SnakeStyle s) -> const Row& {
    const Row& r = rows[static_cast<int>(s)];
    if (!r.present) throw StateError("the controller has no row named '" + to_string(s) + "'");
    return r;
  };

  SnakeSimulation sim(definition);
  Cpg cpg(sim.joint_count(), settings.cpg);
  const double dt = definition.substep_duration();
  const double heading0 = sim.head_heading();
  const SnakeStartFrame frame(sim.centre_of_mass(), heading0);
  const int blend_steps = static_cast<int>(std::lround(blend / definition.control_step));

  SnakeSteeredRun run;
  run.control_step = definition.control_step;
  run.records.reserve(static_cast<std::size_t>(std::min(max_steps, 100000)) + 1);
  run.records.push_back(observe(sim, frame));

  SnakeStyle target = choose(run.records.back(), 0);
  Eigen::VectorXd from_weights = row(target).weights;
  CpgTable from_table = row(target).table;
  int since_switch = blend_steps;  // control steps run towards the target: the first style is in at once
  Eigen::VectorXd weights = from_weights;
  CpgTable table = from_table;
  run.records.back().style = target;
  run.records.back().weights = weights;
  run.records.back().table = table;

  std::vector<double> targets(static_cast<std::size_t>(sim.joint_count()));
  for (int step = 0; step < max_steps; ++step) {
    if (step > 0) {
      const SnakeStyle next = choose(run.records.back(), step);
      if (next != target) {
        run.switches.push_back(SnakeSwitch{step + 1, step * definition.control_step, target, next});
        target = next;
        from_weights = weights;  // the row in use, even in mid-blend
        from_table = table;
        since_switch = 0;
      }
    }
    const Row& to = row(target);
    ++since_switch;
    double a = 1.0;
    if (blend_steps > 0 && since_switch < blend_steps) a = static_cast<double>(since_switch) / blend_steps;
    if (a >= 1.0) {
      weights = to.weights;
      table = to.table;
    } else {
      weights = (1.0 - a) * from_weights + a * to.weights;
      for (std::size_t i = 0; i < table.amplitudes.size(); ++i) {
        table.amplitudes[i] = (1.0 - a) * from_table.amplitudes[i] + a * to.table.amplitudes[i];
        table.offsets[i] = (1.0 - a) * from_table.offsets[i] + a * to.table.offsets[i];
      }
    }
    cpg.set_table(table.amplitudes, table.offsets);
    for (int k = 0; k < definition.substeps; ++k) {
      cpg.advance(dt);
      cpg.outputs(targets);
      sim.set_joint_targets(targets);
      sim.substep();
    }
    run.steps = step + 1;
    SnakeSteeringRecord r = observe(sim, frame);
    r.style = target;
    r.blend = a;
    r.weights = weights;
    r.table = table;
    run.records.push_back(std::move(r));
    if (stop && stop(run.records.back())) break;
  }
  return run;
}

SnakeSteeredRun run_snake_schedule(const SnakeLocomotion& objective, const CompositionalController& controller,
                                   const std::vector<SnakeScheduleEntry>& schedule, double blend) {
  if (schedule.empty()) throw ConfigError("schedule", "[]", "needs at least one entry");
  const double control_step = objective.settings().snake.control_step;
  std::vector<int> starts;  // the 0-based step at which each entry begins
  double elapsed = 0.0;
  for (const SnakeScheduleEntry& e : schedule) {
    if (!(std::isfinite(e.duration) && e.duration > 0.0))
      throw ConfigError("schedule", to_string(e.style) + ":" + value_text(e.duration), "durations must be > 0 seconds");
    starts.push_back(static_cast<int>(std::lround(elapsed / control_step)));
    elapsed += e.duration;
  }
  const int steps = static_cast<int>(std::lround(elapsed / control_step));
  if (steps < 1) throw ConfigError("schedule", value_text(elapsed) + " s", "is shorter than one control step");
  const SnakeStyleChooser choose = [&](const SnakeSteeringRecord&, int step) {
    std::size_t i = 0;
    while (i + 1 < starts.size() && starts[i + 1] <= step) ++i;
    return schedule[i].style;
  };
  return run_snake_steered(objective, controller, steps, blend, choose);
}

SnakeSteeredRun run_snake_style(const SnakeLocomotion& objective, const CompositionalController& controller,
                                SnakeStyle style, int steps, bool stop_at_turn_limit) {
  const double sign = side_sign(style);
  const double limit = objective.settings().episode.turn_limit;
  SnakeStopRule stop;
  if (stop_at_turn_limit && sign != 0.0)
    stop = [sign, limit](const SnakeSteeringRecord& r) { return sign * r.heading >= limit; };
  return run_snake_steered(
      objective, controller, steps, 0.0, [style](const SnakeSteeringRecord&, int) { return style; }, stop);
}

SnakeSteeredRun run_snake_goal(const SnakeLocomotion& objective, const CompositionalController& controller,
                               const SnakeGoal& goal, double blend) {
  goal.validate();
  const double control_step = objective.settings().snake.control_step;
  const int steps = std::max(1, static_cast<int>(std::lround(goal.time_limit / control_step)));
  SnakeStyle current = SnakeStyle::straight;
  double turn_start = 0.0;  // heading when the current turn began
  int escape_left = 0;      // control steps still to go straight, escaping
  const SnakeStyleChooser choose = [&](const SnakeSteeringRecord& r, int step) {
    if (escape_left > 0) {
      --escape_left;
      return current;
    }
    if (current != SnakeStyle::straight && goal.rule.max_turn > 0.0 &&
        std::abs(r.heading - turn_start) > goal.rule.max_turn) {
      current = SnakeStyle::straight;
      escape_left = goal.rule.escape_steps - 1;
      return current;
    }
    if (step % goal.rule.decision_steps == 0) {
      const SnakeStyle next = goal.rule.decide(current, snake_goal_bearing(r.head, r.centre_of_mass, goal.position));
      if (next != current) turn_start = r.heading;
      current = next;
    }
    return current;
  };
  const SnakeStopRule stop = [&](const SnakeSteeringRecord& r) {
    return std::hypot(r.head.x - goal.position.x, r.head.y - goal.position.y) <= goal.radius;
  };
  SnakeSteeredRun run = run_snake_steered(objective, controller, steps, blend, choose, stop);
  run.goal = goal;
  const SnakeSteeringRecord& last = run.records.back();
  run.final_goal_distance = std::hypot(last.head.x - goal.position.x, last.head.y - goal.position.y);
  run.arrived = run.final_goal_distance <= goal.radius;
  run.arrival_time = run.arrived ? last.time : 0.0;
  return run;
}

nlohmann::json to_json(const SnakeSteeredRun& run, const CompositionalController& controller) {
  nlohmann::json names = nlohmann::json::array();
  for (std::size_t k = 0; k < controller.task_count(); ++k) names.push_back(controller.task_name(k));
  nlohmann::json switches = nlohmann::json::array();
  for (const SnakeSwitch& s : run.switches)
    switches.push_back(
        {{"step", s.step}, {"time", double_to_json(s.time)}, {"from", to_string(s.from)}, {"to", to_string(s.to)}});
  nlohmann::json records = nlohmann::json::array();
  for (const SnakeSteeringRecord& r : run.records) {
    nlohmann::json segments = nlohmann::json::array();
    for (const SegmentPose& p : r.segments)
      segments.push_back({double_to_json(p.position.x), double_to_json(p.position.y), double_to_json(p.angle)});
    nlohmann::json amplitudes = nlohmann::json::array(), offsets = nlohmann::json::array();
    for (double v : r.table.amplitudes) amplitudes.push_back(double_to_json(v));
    for (double v : r.table.offsets) offsets.push_back(double_to_json(v));
    records.push_back({{"t", double_to_json(r.time)},
                       {"head", point(r.head)},
                       {"com", point(r.centre_of_mass)},
                       {"heading", double_to_json(r.heading)},
                       {"style", to_string(r.style)},
                       {"blend", double_to_json(r.blend)},
                       {"weights", vector_to_json(r.weights)},
                       {"amplitudes", amplitudes},
                       {"offsets", offsets},
                       {"segments", segments}});
  }
  nlohmann::json j = {{"control_step", double_to_json(run.control_step)},
                      {"steps", run.steps},
                      {"styles", names},
                      {"switches", switches},
                      {"records", records}};
  if (run.goal) {
    const SnakeGoal& g = *run.goal;
    j["goal"] = {{"position", point(g.position)},
                 {"radius", double_to_json(g.radius)},
                 {"time_limit", double_to_json(g.time_limit)},
                 {"turn_on", double_to_json(g.rule.turn_on)},
                 {"turn_off", double_to_json(g.rule.turn_off)},
                 {"decision_steps", g.rule.decision_steps},
                 {"max_turn", double_to_json(g.rule.max_turn)},
                 {"escape_steps", g.rule.escape_steps}};
    j["arrived"] = run.arrived;
    j["arrival_time"] = double_to_json(run.arrival_time);
    j["final_goal_distance"] = double_to_json(run.final_goal_distance);
  }
  return j;
}

}  // namespace compctl
