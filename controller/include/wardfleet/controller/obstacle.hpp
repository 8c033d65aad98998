#pragma once
// Obstacles as the controller sees them, and their prediction over the horizon with constant
// velocity and turn rate (CVTR, paper Sec. III.C).

#include <vector>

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
  /// Optional: the obstacle's own predicted poses at dt = i * path_dt, i = 1, 2, ... (another
  /// robot's MPC plan, which the fleet knows better than any CVTR guess). When given, the
  /// prediction follows it (linear in position and heading between samples) and continues past
  /// its end with the velocity and turn rate of its last interval; `velocity` and `turn_rate` are
  /// then only what the obstacle does now.
  std::vector<Pose2> path;
  double path_dt = 0.1;  ///< s, > 0 when path is given
  /// m, >= 0: kept from this obstacle by the separation constraints on top of
  /// MpcSettings::obstacle_margin (the fleet's robot_clearance for another robot). The APF and
  /// the gap candidates see the outline as it is.
  double extra_margin = 0.0;

  /// Convenience: an oriented box of `length` x `width` centred on `pose`.
  static Obstacle Box(int id, const Pose2& pose, double length, double width,
                      const Vec2& velocity = Vec2::Zero(), double turn_rate = 0.0);
};

/// The predicted pose after `dt` seconds (dt >= 0). CVTR: position integrates the rotating
/// velocity vector in closed form, heading advances by turn_rate * dt. With a path: along it.
Pose2 PredictPose(const Obstacle& obstacle, double dt);
/// The predicted world-frame velocity after `dt` seconds (CVTR, or the path's).
Vec2 PredictVelocity(const Obstacle& obstacle, double dt);
/// The outline in the world frame after `dt` seconds.
ConvexPolygon PredictShape(const Obstacle& obstacle, double dt);

}  // namespace wardfleet::controller
