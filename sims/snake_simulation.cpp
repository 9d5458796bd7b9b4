#include "snake_simulation.hpp"

#include <box2d/box2d.h>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <numbers>
#include <stdexcept>
#include <string>

#include "wheel_friction.hpp"

namespace compctl {
namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;

// Negative: segments never collide with one another (they only touch at the joints, where Box2D's contacts
// would fight the joint limits). There is nothing else in the world.
constexpr int16 kSnakeGroup = -1;

class Fnv1a {
 public:
  template <typename T>
  void add(const T& value) {
    unsigned char bytes[sizeof(T)];
    std::memcpy(bytes, &value, sizeof(T));
    for (unsigned char b : bytes) {
      hash_ ^= b;
      hash_ *= 1099511628211ULL;
    }
  }
  std::uint64_t value() const { return hash_; }

 private:
  std::uint64_t hash_ = 14695981039346656037ULL;
};

}  // namespace

struct SnakeSimulation::Impl {
  SnakeDefinition definition;
  WheelFriction friction;
  b2World world{b2Vec2(0.0f, 0.0f)};
  std::vector<b2Body*> segments;         // head first
  std::vector<b2RevoluteJoint*> joints;  // joint i: bodyA = segment i + 1 (tail side), bodyB = segment i
  std::vector<double> targets;
  std::vector<double> unwrapped_angles;  // per segment, accumulated from Box2D's angle substep by substep
  std::vector<double> raw_angles;        // Box2D's angle at the last accumulation
  std::int64_t substeps = 0;

  explicit Impl(const SnakeDefinition& d) : definition(d) {
    friction = {d.normal_friction, d.tangential_friction, d.gravity};
    // A still snake must not be put to sleep: it starts at rest, and a sleeping body ignores its motors.
    world.SetAllowSleeping(false);

    const int n = d.segment_count;
    const double ux = std::cos(d.initial_heading);
    const double uy = std::sin(d.initial_heading);
    b2PolygonShape box;
    box.SetAsBox(static_cast<float>(d.segment_length / 2.0), static_cast<float>(d.segment_width / 2.0));
    b2MassData mass;
    mass.mass = static_cast<float>(d.segment_mass);
    mass.center.SetZero();
    mass.I = static_cast<float>(d.segment_mass *
                                (d.segment_length * d.segment_length + d.segment_width * d.segment_width) / 12.0);
    for (int i = 0; i < n; ++i) {
      // The centre of mass of the straight body is at the initial position, the head in front.
      const double along = (0.5 * (n - 1) - i) * d.segment_length;
      b2BodyDef body;
      body.type = b2_dynamicBody;
      body.position.Set(static_cast<float>(d.initial_x + along * ux), static_cast<float>(d.initial_y + along * uy));
      body.angle = static_cast<float>(d.initial_heading);
      body.allowSleep = false;
      b2Body* segment = world.CreateBody(&body);
      b2FixtureDef fixture;
      fixture.shape = &box;
      fixture.density = 1.0f;  // replaced by the exact mass below
      fixture.filter.groupIndex = kSnakeGroup;
      segment->CreateFixture(&fixture);
      // The box's own mass would include Box2D's polygon skin; the definition's mass is exact.
      segment->SetMassData(&mass);
      segments.push_back(segment);
    }
    for (int i = 0; i + 1 < n; ++i) {
      const double along = (0.5 * (n - 1) - i - 0.5) * d.segment_length;
      const b2Vec2 anchor(static_cast<float>(d.initial_x + along * ux), static_cast<float>(d.initial_y + along * uy));
      b2RevoluteJointDef joint;
      joint.Initialize(segments[i + 1], segments[i], anchor);
      joint.collideConnected = false;
      joint.enableLimit = true;
      joint.lowerAngle = static_cast<float>(-d.joint_limit);
      joint.upperAngle = static_cast<float>(d.joint_limit);
      joint.enableMotor = true;
      joint.maxMotorTorque = static_cast<float>(d.max_motor_torque);
      joint.motorSpeed = 0.0f;
      joints.push_back(static_cast<b2RevoluteJoint*>(world.CreateJoint(&joint)));
    }
    targets.assign(joints.size(), 0.0);
    for (b2Body* segment : segments) {
      raw_angles.push_back(segment->GetAngle());
      unwrapped_angles.push_back(segment->GetAngle());
    }
  }

  void substep() {
    const double dt = definition.substep_duration();
    const double mass = definition.segment_mass;
    for (b2Body* segment : segments) {
      const b2Vec2& v = segment->GetLinearVelocity();
      const Vec2 impulse = wheel_friction_impulse(friction, mass, {v.x, v.y}, segment->GetAngle(), dt);
      segment->ApplyLinearImpulseToCenter(b2Vec2(static_cast<float>(impulse.x), static_cast<float>(impulse.y)), true);
    }
    for (std::size_t j = 0; j < joints.size(); ++j) {
      const double speed = definition.servo_gain * (targets[j] - joints[j]->GetJointAngle());
      joints[j]->SetMotorSpeed(static_cast<float>(speed));
    }
    world.Step(static_cast<float>(dt), definition.velocity_iterations, definition.position_iterations);
    ++substeps;
    for (std::size_t i = 0; i < segments.size(); ++i) {
      const double raw = segments[i]->GetAngle();
      unwrapped_angles[i] += std::remainder(raw - raw_angles[i], kTwoPi);
      raw_angles[i] = raw;
    }
  }
};

SnakeSimulation::SnakeSimulation(const SnakeDefinition& definition) {
  definition.validate();
  impl_ = std::make_unique<Impl>(definition);
}

SnakeSimulation::~SnakeSimulation() = default;
SnakeSimulation::SnakeSimulation(SnakeSimulation&&) noexcept = default;
SnakeSimulation& SnakeSimulation::operator=(SnakeSimulation&&) noexcept = default;

const SnakeDefinition& SnakeSimulation::definition() const { return impl_->definition; }

void SnakeSimulation::set_joint_targets(std::span<const double> targets) {
  if (targets.size() != impl_->targets.size())
    throw std::invalid_argument("SnakeSimulation::set_joint_targets: " + std::to_string(targets.size()) +
                                " targets for " + std::to_string(impl_->targets.size()) + " joints");
  const double limit = impl_->definition.joint_limit;
  for (std::size_t j = 0; j < targets.size(); ++j) {
    if (!std::isfinite(targets[j])) {
      std::string message = "SnakeSimulation::set_joint_targets: target ";
      message += std::to_string(j);
      message += " is not finite";
      throw std::invalid_argument(message);
    }
    impl_->targets[j] = std::clamp(targets[j], -limit, limit);
  }
}

void SnakeSimulation::substep() { impl_->substep(); }

void SnakeSimulation::step() {
  for (int k = 0; k < impl_->definition.substeps; ++k) impl_->substep();
}

void SnakeSimulation::step(std::span<const double> targets) {
  set_joint_targets(targets);
  step();
}

std::int64_t SnakeSimulation::substep_count() const { return impl_->substeps; }

double SnakeSimulation::time() const {
  return static_cast<double>(impl_->substeps) * impl_->definition.substep_duration();
}

std::vector<SegmentPose> SnakeSimulation::segment_poses() const {
  std::vector<SegmentPose> poses;
  poses.reserve(impl_->segments.size());
  for (std::size_t i = 0; i < impl_->segments.size(); ++i) {
    const b2Vec2& p = impl_->segments[i]->GetWorldCenter();
    poses.push_back({{p.x, p.y}, impl_->unwrapped_angles[i]});
  }
  return poses;
}

std::vector<double> SnakeSimulation::joint_angles() const {
  std::vector<double> angles;
  angles.reserve(impl_->joints.size());
  for (const b2RevoluteJoint* joint : impl_->joints) angles.push_back(joint->GetJointAngle());
  return angles;
}

std::vector<double> SnakeSimulation::joint_targets() const { return impl_->targets; }

Vec2 SnakeSimulation::head_position() const {
  const b2Vec2& p = impl_->segments.front()->GetWorldCenter();
  return {p.x, p.y};
}

double SnakeSimulation::head_heading() const { return impl_->unwrapped_angles.front(); }

Vec2 SnakeSimulation::centre_of_mass() const {
  double m = 0.0, x = 0.0, y = 0.0;
  for (const b2Body* segment : impl_->segments) {
    const double mi = segment->GetMass();
    m += mi;
    x += mi * segment->GetWorldCenter().x;
    y += mi * segment->GetWorldCenter().y;
  }
  return {x / m, y / m};
}

Vec2 SnakeSimulation::centre_of_mass_velocity() const {
  double m = 0.0, x = 0.0, y = 0.0;
  for (const b2Body* segment : impl_->segments) {
    const double mi = segment->GetMass();
    m += mi;
    x += mi * segment->GetLinearVelocity().x;
    y += mi * segment->GetLinearVelocity().y;
  }
  return {x / m, y / m};
}

std::uint64_t SnakeSimulation::state_hash() const {
  Fnv1a hash;
  for (const b2Body* segment : impl_->segments) {
    hash.add(segment->GetPosition().x);
    hash.add(segment->GetPosition().y);
    hash.add(segment->GetAngle());
    hash.add(segment->GetLinearVelocity().x);
    hash.add(segment->GetLinearVelocity().y);
    hash.add(segment->GetAngularVelocity());
  }
  for (double target : impl_->targets) hash.add(target);
  hash.add(impl_->substeps);
  return hash.value();
}

}  // namespace compctl
