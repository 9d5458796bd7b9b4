#pragma once
/// SnakeDefinition: every dimension, mass, gain and coefficient of the planar snake, a plain struct you fill in
/// and pass to SnakeSimulation. Conventions (segment 0 is the head, joint angle signs): docs/snake.md.
#include <numbers>
#include <stdexcept>
#include <string>

namespace compctl {

/// The snake and its ground, Box2D style: fill in, then pass to SnakeSimulation (which validates it).
struct SnakeDefinition {
  // Body. The real ACM-R5H is about 1.7 m long; 9 x 0.18 m keeps its proportions at a smaller scale.
  int segment_count = 9;         ///< rigid segments in a line; segment_count - 1 joints
  double segment_length = 0.18;  ///< m, joint to joint
  double segment_width = 0.06;   ///< m
  double segment_mass = 0.5;     ///< kg, each

  // Servos: revolute joints with limits, driven as position servos.
  double joint_limit = std::numbers::pi / 3.0;  ///< rad, symmetric: the joints stay in [-60, +60] degrees
  double servo_gain = 10.0;                     ///< 1/s: motor speed = servo_gain * (set-point - angle)
  double max_motor_torque = 5.0;                ///< N m

  // Passive wheels: per segment, Coulomb friction of the ground, split into the sideways (normal to the
  // segment) and the rolling (along the segment) direction. mu_n >> mu_t makes the friction anisotropic,
  // which a planar snake needs to propel itself (Liljeback et al., IEEE TAC 2011).
  double normal_friction = 1.0;      ///< mu_n: sideways, the wheels resist skidding up to mu_n m g
  double tangential_friction = 0.1;  ///< mu_t: rolling resistance along the segment, mu_t m g
  double gravity = 9.81;             ///< m/s^2, only for the friction limits: the world itself is top-down

  // Time. One control step of 50 ms (the paper's) split into physics substeps of 5 ms, where Box2D is
  // stable with these masses and gains.
  double control_step = 0.05;   ///< s
  int substeps = 10;            ///< physics substeps per control step
  int velocity_iterations = 8;  ///< Box2D solver iterations per substep
  int position_iterations = 3;

  // Initial pose: the body straight, its centre of mass here, the head pointing along initial_heading.
  double initial_x = 0.0;        ///< m
  double initial_y = 0.0;        ///< m
  double initial_heading = 0.0;  ///< rad

  /// segment_count - 1.
  int joint_count() const { return segment_count - 1; }
  /// control_step / substeps (s).
  double substep_duration() const { return control_step / substeps; }
  /// Throws SnakeDefinitionError naming the first bad field ("snake.segment_length") and its value.
  void validate() const;
};

/// A field of a SnakeDefinition out of its range: "'snake.<field>' = <value>: <rule>".
class SnakeDefinitionError : public std::invalid_argument {
 public:
  SnakeDefinitionError(std::string field, std::string value, const std::string& rule);
  const std::string& field() const { return field_; }  ///< "snake.segment_length"
  const std::string& value() const { return value_; }  ///< the value, as text that reads back exactly
  const std::string& rule() const { return rule_; }    ///< "must be finite and > 0"

 private:
  std::string field_, value_, rule_;
};

}  // namespace compctl
