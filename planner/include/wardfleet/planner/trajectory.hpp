#pragma once
// A route becomes the MPC's reference: a time-stamped trajectory of (X, Y, heading, v_f, v_r)
// sampled at the controller's T_s (Eq. 20's eta_Ref), at 5 km/h by default and slower in tight
// curves, while turning, through doors and in slow zones. The heading is the route's own (the one
// its footprint was validated with). RouteFollower takes the window of N_p points the MPC needs
// from the robot's progress along it.

#include <cstdint>
#include <functional>
#include <vector>

#include "wardfleet/controller/settings.hpp"
#include "wardfleet/controller/types.hpp"
#include "wardfleet/map/facility.hpp"
#include "wardfleet/map/grid.hpp"
#include "wardfleet/planner/planner.hpp"

namespace wardfleet::planner {

using controller::ReferencePoint;

struct SpeedSettings {
  double cruise_speed = 5.0 / 3.6;     ///< m/s, the reference point's speed in the open (5 km/h)
  double acceleration = 0.3;           ///< m/s^2, speeding up and slowing down along the route
  double lateral_acceleration = 0.25;  ///< m/s^2, in curves: v <= sqrt(a / curvature)
  double turn_rate = 0.35;             ///< rad/s, the most the heading changes
  double door_speed = 0.5;             ///< m/s, within door_distance of an open door's centre
  double door_distance = 1.5;          ///< m
  /// m/s, the most a wheel's speed may be when the route moves the robot backwards (the drive's
  /// eta_min of Eq. 25 allows only a creep).
  double reverse_speed = 0.1;
  /// rad; where the direction the C.G. moves in, in the body frame (ahead and back alike: the
  /// steering a translation needs), changes by more than this within steering_stop_window of
  /// footprint motion, the reference comes to rest and stays there steering_stop_dwell: a corner
  /// from driving ahead into a crab (a bed into a parking alcove, 90 degrees). The MPC cannot
  /// re-steer the wheels that far on the move; at rest controller::TurnInPlace does it. Only
  /// steps that are mostly translation count. 0: never; [0, pi/2].
  double steering_stop_angle = 1.0;
  double steering_stop_window = 0.3;  ///< m of footprint motion, each side of a node; (0, 5]
  double steering_stop_dwell = 1.0;   ///< s; [0, 10]
  double sample_time = 0.1;           ///< s, the controller's T_s

  void Validate() const;
};

/// Speed limit (m/s) at a position; +infinity where there is none.
using SpeedLimit = std::function<double(const Vec2&)>;
/// The facility's limits: its zones' speed limits and the door speed near open doors.
SpeedLimit FacilitySpeedLimit(const map::Facility& facility, const SpeedSettings& settings);

struct Trajectory {
  std::vector<ReferencePoint> points;  ///< at t = i * sample_time; the last at rest at the goal
  double sample_time = 0.1;
  double duration() const { return points.empty() ? 0.0 : (points.size() - 1) * sample_time; }
};

/// Time-parameterises a route (RoutePlanner's poses) for a vehicle with the drive modules of
/// `geometry`: starts and ends at rest, keeps every limit of `settings` and `limit`. The wheel
/// speeds are those of the rigid-body motion at each point (wheel velocity = body velocity +
/// omega x wheel position), signed positive when the wheel rolls forward.
Trajectory TimeParameterise(const std::vector<Pose2>& poses,
                            const controller::VehicleGeometry& geometry,
                            const SpeedSettings& settings, const SpeedLimit& limit = {});

/// Follows a trajectory: the robot's progress is the reference point nearest to it (position, and
/// heading times the footprint's circumradius), searched forward from the last progress only, so
/// that the window never jumps back along the route (nor ahead across a loop).
class RouteFollower {
 public:
  RouteFollower(Trajectory trajectory, double turn_radius);

  /// Advances the progress to the robot's pose and returns N_p = `steps` reference points from
  /// there, the last point repeated (at rest) past the end.
  std::vector<ReferencePoint> Window(const Pose2& robot, int steps);
  std::size_t progress() const { return progress_; }
  bool Finished(const Pose2& robot, double position_tolerance, double heading_tolerance) const;

  enum class Replan { kNo, kStrayed, kBlocked };
  /// Whether to plan again: the robot is farther than `max_offset` (m) from its progress point, or
  /// the rest of the route no longer keeps the planner's margin in the grid (checked only when the
  /// grid's revision changed since the last check). The first start_recovery of the route (where
  /// it may leave a start inside the margin) is not checked.
  Replan NeedsReplan(const Pose2& robot, const RoutePlanner& planner, const map::DistanceGrid& grid,
                     double max_offset);

  const Trajectory& trajectory() const { return trajectory_; }

 private:
  Trajectory trajectory_;
  double turn_radius_;
  std::size_t progress_ = 0;
  std::uint64_t checked_revision_ = 0;
  bool checked_ = false;
};

}  // namespace wardfleet::planner
