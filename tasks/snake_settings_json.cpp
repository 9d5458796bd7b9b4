#include "snake_settings_json.hpp"

#include <cmath>

#include <compctl/core/error.hpp>
#include <compctl/core/fields.hpp>

namespace compctl {

// One list of fields per struct serves writing, reading and the unknown-key check (core/fields.hpp); found
// by argument-dependent lookup, so they live in namespace compctl itself.
template <typename Visit>
void visit(SnakeDefinition& d, Visit&& v) {
  v("segment_count", d.segment_count);
  v("segment_length", d.segment_length);
  v("segment_width", d.segment_width);
  v("segment_mass", d.segment_mass);
  v("joint_limit", d.joint_limit);
  v("servo_gain", d.servo_gain);
  v("max_motor_torque", d.max_motor_torque);
  v("normal_friction", d.normal_friction);
  v("tangential_friction", d.tangential_friction);
  v("gravity", d.gravity);
  v("control_step", d.control_step);
  v("substeps", d.substeps);
  v("velocity_iterations", d.velocity_iterations);
  v("position_iterations", d.position_iterations);
  v("initial_x", d.initial_x);
  v("initial_y", d.initial_y);
  v("initial_heading", d.initial_heading);
}

template <typename Visit>
void visit(CpgSettings& s, Visit&& v) {
  v("frequency", s.frequency, non_negative());
  v("coupling", s.coupling, non_negative());
  v("amplitude_gain", s.amplitude_gain, positive());
  v("body_waves", s.body_waves, finite());
}

template <typename Visit>
void visit(SnakeEpisodeSettings& s, Visit&& v) {
  v("control_steps", s.control_steps, between(1, 1000000));
  v("distance_reward", s.distance_reward, finite());
  v("side_reward", s.side_reward, finite());
  v("turn_limit", s.turn_limit,
    Rule{[](double x) { return std::isfinite(x) && x > 0.0; }, "must be finite and > 0 (radians)"});
  v("reward_mode", s.reward_mode,
    EnumNames<SnakeRewardMode>{{"paper", SnakeRewardMode::paper}, {"forward", SnakeRewardMode::forward}});
  v("record_trajectories", s.record_trajectories);
}

template <typename Visit>
void visit(CpgTableRange& r, Visit&& v) {
  v("amplitude_max", r.amplitude_max, positive());
  v("offset_max", r.offset_max, non_negative());
}

// The range checks of these structs are their field lists' rules.
void CpgSettings::validate() const { check_fields(*this, "cpg"); }
void SnakeEpisodeSettings::validate() const { check_fields(*this, "episode"); }
void CpgTableRange::validate() const { check_fields(*this, "table"); }

namespace {

void validate(const SnakeDefinition& definition) { validate_snake_definition(definition); }
template <typename T>
void validate(const T& settings) {
  settings.validate();
}

// Reads j over the defaults, then validates.
template <typename T>
T read(const nlohmann::json& j, const char* owner) {
  T t;
  read_fields(j, owner, t);
  validate(t);
  return t;
}

}  // namespace

void validate_snake_definition(const SnakeDefinition& definition) {
  try {
    definition.validate();
  } catch (const SnakeDefinitionError& e) {
    throw ConfigError(e.field(), e.value(), e.rule());
  }
}

nlohmann::json to_json(const SnakeDefinition& definition) { return fields_to_json(definition); }
nlohmann::json to_json(const CpgSettings& settings) { return fields_to_json(settings); }
nlohmann::json to_json(const CpgTableRange& range) { return fields_to_json(range); }
nlohmann::json to_json(const SnakeEpisodeSettings& settings) { return fields_to_json(settings); }

SnakeDefinition snake_definition_from_json(const nlohmann::json& j) { return read<SnakeDefinition>(j, "snake"); }
CpgSettings cpg_settings_from_json(const nlohmann::json& j) { return read<CpgSettings>(j, "cpg"); }
SnakeEpisodeSettings snake_episode_settings_from_json(const nlohmann::json& j) {
  return read<SnakeEpisodeSettings>(j, "episode");
}
CpgTableRange cpg_table_range_from_json(const nlohmann::json& j) { return read<CpgTableRange>(j, "table"); }

}  // namespace compctl
