#pragma once
/// SnakeSimulation: the planar snake in a top-down Box2D world (Box2D behind a pimpl), one world per object, so
/// threads are independent and runs bit-reproducible. Design: docs/snake.md.
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "snake_definition.hpp"
#include "vec2.hpp"

namespace compctl {

/// Where a segment is: its centre of mass (m) and the angle of its long axis, pointing towards the head
/// (rad, counter-clockwise from +x, unwrapped: it keeps counting past +-pi).
struct SegmentPose {
  Vec2 position;
  double angle = 0.0;
  friend bool operator==(const SegmentPose&, const SegmentPose&) = default;
};

/// One planar snake in its own Box2D world. Movable, not copyable (it owns the world).
class SnakeSimulation {
 public:
  /// Builds the world with the snake straight at its initial pose, at rest, all targets 0.
  /// Throws SnakeDefinitionError (from SnakeDefinition::validate) naming the bad field.
  explicit SnakeSimulation(const SnakeDefinition& definition);
  ~SnakeSimulation();
  SnakeSimulation(SnakeSimulation&&) noexcept;
  SnakeSimulation& operator=(SnakeSimulation&&) noexcept;
  SnakeSimulation(const SnakeSimulation&) = delete;
  SnakeSimulation& operator=(const SnakeSimulation&) = delete;

  const SnakeDefinition& definition() const;
  int segment_count() const { return definition().segment_count; }
  int joint_count() const { return definition().joint_count(); }

  /// Joint set-points (rad), one per joint, head first; each is clamped to +-joint_limit (a servo is not
  /// commanded past its range). They hold until the next call. Throws std::invalid_argument when the count
  /// differs from joint_count() or a value is not finite.
  void set_joint_targets(std::span<const double> targets);
  /// One physics substep of definition().substep_duration(): wheel friction impulses, servo motor speeds
  /// from the current angles, then b2World::Step.
  void substep();
  /// One control step: definition().substeps substeps with the current targets.
  void step();
  /// set_joint_targets(targets), then step().
  void step(std::span<const double> targets);

  /// Substeps taken since construction.
  std::int64_t substep_count() const;
  /// Simulated time (s) = substep_count() * substep duration.
  double time() const;

  /// Every segment's pose, head first.
  std::vector<SegmentPose> segment_poses() const;
  /// Joint angles (rad), head first: head-side segment angle minus tail-side segment angle.
  std::vector<double> joint_angles() const;
  /// The current set-points after clamping, head first.
  std::vector<double> joint_targets() const;
  /// Centre of mass of the head segment (m).
  Vec2 head_position() const;
  /// The head segment's angle (rad), unwrapped over the whole simulation (a full circle left reads 2 pi).
  double head_heading() const;
  /// Centre of mass of the whole snake (m).
  Vec2 centre_of_mass() const;
  /// Linear velocity of the whole snake's centre of mass (m/s).
  Vec2 centre_of_mass_velocity() const;

  /// A 64-bit FNV-1a hash of the exact bytes of every body's position, angle and velocities and the
  /// joint targets: equal hashes after many substeps mean bit-identical simulations.
  std::uint64_t state_hash() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace compctl
