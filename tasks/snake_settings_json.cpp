#include "snake_settings_json.hpp"

#include <string>
#include <type_traits>
#include <vector>

#include <compctl/core/error.hpp>

namespace compctl {
namespace {

// Reads the fields of an object into a struct, rejecting what it does not know. Each field() call names
// one field; finish() throws for any field of the object that no call named.
class Reader {
 public:
  Reader(const nlohmann::json& j, std::string owner) : j_(j), owner_(std::move(owner)) {
    if (!j_.is_null() && !j_.is_object()) throw ConfigError(owner_, j_.dump(), "must be a JSON object");
  }

  template <typename T>
  void field(const char* name, T& target) {
    known_.push_back(name);
    if (j_.is_null()) return;
    const auto it = j_.find(name);
    if (it == j_.end()) return;
    const bool ok = std::is_same_v<T, bool> ? it->is_boolean()
                    : std::is_integral_v<T> ? it->is_number_integer()
                                            : it->is_number();
    if (!ok) throw ConfigError(owner_ + "." + name, it->dump(), "has the wrong type");
    target = it->template get<T>();
  }

  /// A field read by other means, so finish() does not call it unknown.
  void allow(const char* name) { known_.push_back(name); }

  void finish() const {
    if (j_.is_null()) return;
    for (const auto& [key, value] : j_.items()) {
      bool found = false;
      for (const std::string& k : known_) found = found || k == key;
      if (!found) {
        std::string known_list;
        for (const std::string& k : known_) known_list += (known_list.empty() ? "" : ", ") + k;
        throw ConfigError(owner_ + "." + key, value.dump(), "unknown setting; known: " + known_list);
      }
    }
  }

 private:
  const nlohmann::json& j_;
  std::string owner_;
  std::vector<std::string> known_;
};

// One list of fields serves both directions.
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
  v("frequency", s.frequency);
  v("coupling", s.coupling);
  v("amplitude_gain", s.amplitude_gain);
  v("body_waves", s.body_waves);
}

template <typename Visit>
void visit(SnakeEpisodeSettings& s, Visit&& v) {
  v("control_steps", s.control_steps);
  v("distance_reward", s.distance_reward);
  v("side_reward", s.side_reward);
  v("turn_limit", s.turn_limit);
  v("record_trajectories", s.record_trajectories);
}

template <typename Visit>
void visit(CpgTableRange& r, Visit&& v) {
  v("amplitude_max", r.amplitude_max);
  v("offset_max", r.offset_max);
}

template <typename T>
nlohmann::json write(T copy) {
  nlohmann::json j = nlohmann::json::object();
  visit(copy, [&j](const char* name, const auto& value) { j[name] = value; });
  return j;
}

}  // namespace

nlohmann::json to_json(const SnakeDefinition& definition) { return write(definition); }
nlohmann::json to_json(const CpgSettings& settings) { return write(settings); }
nlohmann::json to_json(const CpgTableRange& range) { return write(range); }

nlohmann::json to_json(const SnakeEpisodeSettings& settings) {
  nlohmann::json j = write(settings);
  j["reward_mode"] = to_string(settings.reward_mode);
  return j;
}

SnakeDefinition snake_definition_from_json(const nlohmann::json& j) {
  SnakeDefinition d;
  Reader reader(j, "snake");
  visit(d, [&reader](const char* name, auto& field) { reader.field(name, field); });
  reader.finish();
  d.validate();
  return d;
}

CpgSettings cpg_settings_from_json(const nlohmann::json& j) {
  CpgSettings s;
  Reader reader(j, "cpg");
  visit(s, [&reader](const char* name, auto& field) { reader.field(name, field); });
  reader.finish();
  s.validate();
  return s;
}

SnakeEpisodeSettings snake_episode_settings_from_json(const nlohmann::json& j) {
  SnakeEpisodeSettings s;
  Reader reader(j, "episode");
  visit(s, [&reader](const char* name, auto& field) { reader.field(name, field); });
  reader.allow("reward_mode");  // an enum, written by name
  reader.finish();
  if (j.is_object()) {
    if (const auto it = j.find("reward_mode"); it != j.end()) {
      if (!it->is_string()) throw ConfigError("episode.reward_mode", it->dump(), "must be \"paper\" or \"forward\"");
      s.reward_mode = parse_snake_reward_mode(it->get<std::string>());
    }
  }
  s.validate();
  return s;
}

CpgTableRange cpg_table_range_from_json(const nlohmann::json& j) {
  CpgTableRange r;
  Reader reader(j, "table");
  visit(r, [&reader](const char* name, auto& field) { reader.field(name, field); });
  reader.finish();
  r.validate();
  return r;
}

}  // namespace compctl
