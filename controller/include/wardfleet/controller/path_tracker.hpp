#pragma once
// Exact path tracking for the tight stretches of a route (through a door at an angle, round a
// corner with centimetres to spare), at the execution level beside the paper's MPC
// (docs/controller.md, "Tight stretches"). The linear MPC tracks a route to a few decimetres and
// holds the walls' fields balanced (Eq. 21-22): where the planner's route keeps less than that
// from a wall, it stalls skewed in the opening. A drive with two independently steered wheels can
// make any planar motion: the front wheel's velocity is v + w x l_f, the rear's v - w x l_r (body
// velocity v, yaw rate w), and each wheel is steered along its own. This tracker does that:
//
//   carrot:  the route's point `lookahead` ahead of the robot's nearest point (distance in the
//            plane plus heading change times max(l_f, l_r));
//   motion:  body velocity and yaw rate `gain` times the pose error to the carrot, scaled so that
//            neither wheel is faster than `speed` (and a wheel rolling backwards no faster than
//            Eq. 25's creep);
//   wheels:  each steered along its velocity within Eq. (24)'s bounds and Eq. (23)'s rate (a
//            velocity just beyond +-pi/2 is steered to the bound), both speeds scaled down while a
//            wheel still turns towards its direction, accelerations within Eq. (24) and half of
//            Eq. (23) on a_f, a_r.
//
// It is stateless (the input in force carries the steering), knows nothing of obstacles (its
// caller holds it while anything is in the way) and follows the route exactly: the route must be
// collision-free, as the planner's are.
//
// Core: deterministic, no threads or clocks.

#include <span>
#include <vector>

#include "wardfleet/controller/settings.hpp"
#include "wardfleet/controller/types.hpp"
#include "wardfleet/controller/wheel_limits.hpp"

namespace wardfleet::controller {

struct TrackSettings {
  /// m/s; the faster wheel's top speed; (0, 1].
  double speed = 0.25;
  /// m/s^2; the wheels' acceleration, capped by u_min/u_max and half of du_min/du_max; (0, 10].
  double acceleration = 0.2;
  /// m; how far ahead along the route the carrot is; (0, 2].
  double lookahead = 0.2;
  /// 1/s; body velocity and yaw rate per m and rad of error to the carrot; (0, 10].
  double gain = 2.0;
  /// rad; a wheel still this far from its direction stops both (linearly less below it); (0, pi].
  double steer_slowdown = 0.3;

  /// Throws std::invalid_argument naming the field and the offending value.
  void Validate() const;
};

class PathTracker {
 public:
  /// Bounds and rate limits from `mpc`. Throws std::invalid_argument for invalid geometry or
  /// settings.
  PathTracker(VehicleGeometry geometry, const MpcSettings& mpc, TrackSettings settings = {});

  /// The command for state x (previous_input the input in force) along `path`, the route from
  /// about the robot's progress point on (at least one point). `hold`: brake to rest where it is.
  Input Command(const State& x, const Input& previous_input, std::span<const ReferencePoint> path,
                bool hold) const;

  /// The states zeta(k+1..k+steps) from x after `command`, tracking on (rigid-body model, RK4):
  /// the plan other robots see.
  std::vector<State> Predict(const State& x, const Input& command,
                             std::span<const ReferencePoint> path, int steps, bool hold) const;

  /// The index of the point of `path` nearest x (plane plus heading times max(l_f, l_r)) among
  /// the first `window` from `from`.
  std::size_t Nearest(const State& x, std::span<const ReferencePoint> path, std::size_t from = 0,
                      std::size_t window = 200) const;

  const TrackSettings& settings() const { return s_; }

 private:
  Input CommandFrom(const State& x, const Input& previous_input,
                    std::span<const ReferencePoint> path, std::size_t nearest, bool hold) const;

  VehicleGeometry g_;
  TrackSettings s_;
  WheelLimits lim_;
  double arm_ = 1.0;  // max(l_f, l_r): metres per radian in the path metric
};

}  // namespace wardfleet::controller
