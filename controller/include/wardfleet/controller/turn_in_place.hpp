#pragma once
// A turn in place at the execution level, beside the paper's MPC (docs/controller.md, "Turning
// in place"). The planner's routes out of a room or an alcove start with a turn in place (157
// degrees out of bay_05); the linear MPC, linearised at standstill about the held input, cannot
// see how to make it: with the wheels straight and at rest, Eq. (1)-(3) give no yaw for any small
// change of the inputs (the bilinear terms v sin(delta) vanish), so it crabs or waits. This
// manoeuvre makes the turn with a fixed recipe in the paper's input u = (a_f, a_r, delta_f,
// delta_r) at T_s, within u_min/u_max (Eq. 24) and du_min/du_max (Eq. 23) at every step:
//
//  1. steer in: at rest, both wheels turned at the rate limit to the turning configuration,
//     front at s pi/2 and rear at -s pi/2 (s the sign of the turn), which puts the instantaneous
//     centre of rotation on the C.G.;
//  2. turn: both wheels roll forward with the yaw rate's trapezoidal profile (turn_rate and the
//     wheel acceleration) in feedback on the heading, ending at rest at the target heading;
//  3. steer out: at rest, both wheels turned to the steering of the reference's next motion
//     (straight when none is known); then the MPC takes over (the caller resets it so that it
//     starts from the input the robot was actually given).
//
// Core: deterministic, no threads or clocks; one object per robot.

#include <optional>
#include <span>
#include <utility>
#include <vector>

#include "wardfleet/controller/settings.hpp"
#include "wardfleet/controller/types.hpp"

namespace wardfleet::controller {

struct TurnInPlaceSettings {
  /// rad; a reference whose heading changes by at least this (accumulated along it, signed)
  /// while its C.G. stays within max_translation of the robot starts a turn in place; (0, 2 pi].
  /// The default is the MPC's max_heading_error: a larger turn than that cannot be tracked.
  double min_turn = 0.6;
  /// m; how far the reference's C.G. may move from the robot while it turns and still count as a
  /// turn in place; (0, 1].
  double max_translation = 0.25;
  /// m/s; the robot must be at rest (both wheel speeds below this) to start; (0, 0.5].
  double rest_speed = 0.05;
  /// rad/s; the most the yaw rate reaches (the planner's SpeedSettings::turn_rate); (0, 2].
  double turn_rate = 0.35;
  /// m/s^2; the wheel acceleration the yaw rate ramps with. Used as at most the bounds
  /// u_min/u_max on a_f, a_r and half their rate limits (so that a ramp up can meet a ramp down
  /// in one step); (0, 10].
  double wheel_acceleration = 0.4;
  /// rad; the wheels' angle while turning (front +, rear - for a counter-clockwise turn), clamped
  /// to the steering bounds. At pi/2 the turn is exact: both wheels' velocities are perpendicular
  /// to the body and the rigid-body form of Eq. (1)-(3) gives no translation (Eq. 3 as printed is
  /// singular there, tan(pi/2), and is not used). Below pi/2 the C.G. moves forward by
  /// turn * (l_f + l_r)/2 * cot(angle) (that is why the default is exact); [pi/4, pi/2].
  double steering_angle = 1.5707963267948966;
  /// rad; the turn ends within this of the target heading; (0, 0.2].
  double heading_tolerance = 0.01;
  /// m/s; and with both wheels slower than this; (0, rest_speed].
  double stop_speed = 0.01;
  /// rad; the wheels count as steered (in or out) within this of their target; (0, 0.1].
  double steering_tolerance = 1e-3;
  /// rad; at rest, where the reference rests too and its first motion is not a turn in place
  /// but needs a wheel steered farther than this from where it is (a crab into or out of an
  /// alcove: 90 degrees), both wheels are first steered there at rest, then the MPC drives;
  /// (0, pi]. Small re-steering at rest the MPC does itself.
  double align_angle = 0.8;
  /// m; the reference's first motion is read over its first this much (C.G. plus heading change
  /// times l_f); (0, 1].
  double align_distance = 0.1;
  /// The manoeuvre gives up (hands over to the MPC) after this many steps plus twice its
  /// nominal duration, so that a robot held by something cannot stay in it, and then starts no
  /// new one for this many steps; [0, 10000].
  int extra_steps = 50;

  /// Throws std::invalid_argument naming the field and the offending value.
  void Validate() const;
};

/// kAlign: steering at rest to the reference's first motion, then the MPC (no turn).
enum class TurnPhase { kIdle, kSteerIn, kTurn, kSteerOut, kAlign };
const char* ToString(TurnPhase phase);

/// One step of the manoeuvre.
struct TurnStep {
  /// The command is the manoeuvre's (false: the MPC drives this step).
  bool active = false;
  /// The manoeuvre ended at this step (steered back at rest, or gave up): the caller's MPC
  /// drives this step and should forget its previous plan first (MpcController::Reset).
  bool ended = false;
  TurnPhase phase = TurnPhase::kIdle;  ///< the phase the command belongs to
  Input command = Input::Zero();       ///< u(k) when active
};

class TurnInPlace {
 public:
  /// Bounds and rate limits from `mpc` (u_min, u_max, du_min, du_max, wheel speed bounds, T_s).
  /// Throws std::invalid_argument for invalid geometry or settings.
  TurnInPlace(VehicleGeometry geometry, const MpcSettings& mpc, TurnInPlaceSettings settings = {});

  /// The turn in place `route_ahead` (the reference from the robot's progress point on, as long
  /// as it is known: a window of N_p points may hold only part of the turn) begins with: the
  /// signed heading change (rad, accumulated along the reference from the robot's heading to its
  /// last point within max_translation of the robot), when it is at least min_turn and the robot
  /// is at rest; otherwise nullopt.
  std::optional<double> Detect(const State& x, std::span<const ReferencePoint> route_ahead) const;

  /// The steering (delta_f, delta_r) the reference's first motion needs, when a wheel is farther
  /// than align_angle from it, the robot is at rest and so is the reference at its first point
  /// (the start of a route, a stop at a corner into a crab; not a robot held up on the way), and
  /// no turn in place is detected; otherwise nullopt.
  std::optional<std::pair<double, double>> DetectAlignment(
      const State& x, const Input& previous_input,
      std::span<const ReferencePoint> route_ahead) const;

  /// Starts steering at rest to (delta_f, delta_r).
  void StartAlignment(const std::pair<double, double>& steering);

  /// Starts a turn by `change` (rad, signed; counter-clockwise positive) from the robot's heading.
  void Start(const State& x, double change);

  /// The whole step: while idle, Detect and Start; while in a manoeuvre, its command for state x
  /// (x the state at the moment the command takes effect, previous_input the input in force).
  TurnStep Step(const State& x, const Input& previous_input,
                std::span<const ReferencePoint> route_ahead);

  /// The states zeta(k+1..k+steps) the manoeuvre would produce from x after Step(x, ...) returned
  /// `command` (rigid-body model, RK4): `command` over the first period, then the manoeuvre's
  /// own, inputs held at rest once it ends. The plan other robots see.
  std::vector<State> Predict(const State& x, const Input& command, int steps) const;

  bool active() const { return phase_ != TurnPhase::kIdle; }
  TurnPhase phase() const { return phase_; }
  /// rad, unwrapped: the heading the current manoeuvre ends at.
  double target_heading() const { return target_; }
  /// Abandons the manoeuvre (the caller takes over with the robot wherever it is).
  void Reset() {
    phase_ = TurnPhase::kIdle;
    hold_off_ = 0;
  }

  const TurnInPlaceSettings& settings() const { return s_; }

 private:
  Input Command(const State& x, const Input& previous_input,
                std::span<const ReferencePoint> route_ahead);
  std::optional<std::pair<double, double>> FirstMotionSteering(
      const Input& previous_input, std::span<const ReferencePoint> route_ahead) const;

  VehicleGeometry g_;
  TurnInPlaceSettings s_;
  Input u_min_, u_max_, du_min_, du_max_;
  double ts_;
  double v_min_, v_max_;
  double accel_;  // m/s^2, effective wheel acceleration
  TurnPhase phase_ = TurnPhase::kIdle;
  double sign_ = 1.0;                     // +1 counter-clockwise
  double align_f_ = 0.0, align_r_ = 0.0;  // rad, kAlign's steering
  double out_f_ = 0.0, out_r_ = 0.0;      // rad, kSteerOut's
  double target_ = 0.0;                   // rad, unwrapped
  double heading_ = 0.0;                  // rad, the robot's heading unwrapped by the manoeuvre
  int steps_ = 0;
  int max_steps_ = 0;
  int hold_off_ = 0;  // steps left in which no manoeuvre starts (after giving up)
};

}  // namespace wardfleet::controller
