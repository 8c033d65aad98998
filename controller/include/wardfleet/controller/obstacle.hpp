#pragma once
// Obstacles as the controller sees them, and their prediction over the horizon with constant
// velocity and turn rate (CVTR, paper Sec. III.C).

#include "wardfleet/controller/geometry.hpp"

namespace wardfleet::controller {

/// A convex obstacle moving in the plane. The velocity is a world-frame vector that rotates at
/// `turn_rate`; the shape's heading rotates at the same rate and need not match the direction of
/// motion (paper-scenarios.md).
struct Obstacle {
  int id = 0;
  /// The outline in the obstacle's own frame: origin at `pose`, x axis along `pose.heading`.
  ConvexPolygon shape;
  Pose2 pose;                    ///< current reference point (m) and heading (rad), world frame
  Vec2 velocity = Vec2::Zero();  ///< m/s, world frame
  double turn_rate = 0.0;        ///< rad/s, counter-clockwise

  /// Convenience: an oriented box of `length` x `width` centred on `pose`.
  static Obstacle Box(int id, const Pose2& pose, double length, double width,
                      const Vec2& velocity = Vec2::Zero(), double turn_rate = 0.0);
};

/// The CVTR-predicted pose after `dt` seconds (dt >= 0): position integrates the rotating velocity
/// vector in closed form, heading advances by turn_rate * dt.
Pose2 PredictPose(const Obstacle& obstacle, double dt);
/// The CVTR-predicted world-frame velocity after `dt` seconds.
Vec2 PredictVelocity(const Obstacle& obstacle, double dt);
/// The outline in the world frame after `dt` seconds.
ConvexPolygon PredictShape(const Obstacle& obstacle, double dt);

}  // namespace wardfleet::controller
