#pragma once
// Docking: the last metres into a tight place, or the first out of it, at the execution level
// beside the paper's MPC (docs/controller.md, "Docking"). A bed parks in an alcove 0.3 m deeper
// than it is wide by moving sideways into it, both wheels steered to 90 degrees; the MPC, linear
// about its operating point and holding the walls' fields balanced, cannot bring the bed to the
// few centimetres such a move needs (it came to rest 0.47 m off and 13 degrees skewed), and cannot
// make the sideways move from rest with the wheels straight (the bilinear terms v sin(delta) of
// Eq. 1-3 vanish there). A drive with two independently steered wheels moves along either body
// axis when both wheels point the same way; this manoeuvre uses exactly that:
//
//   turn:  (when allowed, and the heading is more than turn_threshold off) a turn in place
//          (controller::TurnInPlace) to the target's heading;
//   legs:  one straight move along the body's x axis and one along its y axis, in the order
//          given, each: come to rest, steer both wheels at rest to the axis (0, or +-pi/2 the way
//          the move goes), then roll with a trapezoidal speed profile in feedback on the distance
//          left, to rest within position_tolerance. On a sideways leg the heading is trimmed by
//          running the two wheels at different speeds (no steering: at +-pi/2 a speed difference
//          is a pure yaw rate, Eq. 3 in its rigid-body form);
//   rounds: what is still out of tolerance after both legs is done again, up to max_rounds.
//
// Every command is the paper's input u = (a_f, a_r, delta_f, delta_r) at T_s, within u_min/u_max
// (Eq. 24), du_min/du_max (Eq. 23) and the wheel speed bounds (Eq. 25). The manoeuvre knows
// nothing of obstacles: its caller holds it (Step's `hold`) while anything is in its way, and
// chooses targets whose straight moves are clear of walls (a place and its approach pose).
//
// Core: deterministic, no threads or clocks; one object per robot.

#include <vector>

#include "wardfleet/controller/geometry.hpp"
#include "wardfleet/controller/settings.hpp"
#include "wardfleet/controller/turn_in_place.hpp"
#include "wardfleet/controller/types.hpp"
#include "wardfleet/controller/wheel_limits.hpp"

namespace wardfleet::controller {

struct DockSettings {
  /// m/s; the C.G.'s top speed on a leg (and at most the wheel speed bounds); (0, 1].
  double speed = 0.2;
  /// m/s^2; the wheels' acceleration on a leg, capped by u_min/u_max and half of du_min/du_max;
  /// (0, 10].
  double acceleration = 0.15;
  /// m; each leg ends at rest within this of the target along its axis; (0, 0.5].
  double position_tolerance = 0.03;
  /// rad; a heading error larger than this at the start of a round is turned in place first,
  /// when the caller allows turning; otherwise the sideways leg trims it. The docking counts as
  /// reached only within it; [0.005, pi].
  double turn_threshold = 0.08;
  /// 1/s; on a sideways leg the yaw rate is this times the heading error (within the wheel speed
  /// bounds); [0, 10].
  double heading_gain = 1.0;
  /// m/s; a wheel counts as at rest below this; (0, 0.1].
  double stop_speed = 0.01;
  /// rad; a wheel counts as steered within this of its target; (0, 0.1].
  double steering_tolerance = 1e-3;
  /// Rounds (both legs) before it gives up; [1, 10].
  int max_rounds = 3;
  /// Steps allowed beyond twice the nominal duration before it gives up; [0, 10000]. Steps
  /// spent held do not count.
  int extra_steps = 100;
  /// The turn in place of the first phase.
  TurnInPlaceSettings turn;

  /// Throws std::invalid_argument naming the field and the offending value.
  void Validate() const;
};

enum class DockPhase { kIdle, kTurn, kSteer, kMove };
const char* ToString(DockPhase phase);

/// Which straight move comes first: ahead (along the body's x axis) then sideways, as into an
/// alcove from the corridor in front of it; or sideways then ahead, as out of it.
enum class DockOrder { kAheadFirst, kSidewaysFirst };

struct DockStep {
  bool active = false;   ///< the command is the manoeuvre's
  bool ended = false;    ///< it ended at this step (the command holds the robot at rest)
  bool reached = false;  ///< with ended: within the tolerances of the target
  DockPhase phase = DockPhase::kIdle;
  Input command = Input::Zero();
};

class Dock {
 public:
  /// Bounds and rate limits from `mpc`. Throws std::invalid_argument for invalid geometry or
  /// settings (TurnInPlace's conditions included).
  Dock(VehicleGeometry geometry, const MpcSettings& mpc, DockSettings settings = {});

  /// Starts the manoeuvre from x to `target` (its heading included). `may_turn`: whether a turn
  /// in place is allowed where the robot stands (not inside an alcove).
  void Start(const State& x, const Pose2& target, DockOrder order, bool may_turn);

  /// The command for state x (at the moment it takes effect; previous_input the input in force).
  /// `hold`: something is in the way: the wheels are braked to rest and the manoeuvre waits where
  /// it is (a turn in place, once started, runs to its end).
  DockStep Step(const State& x, const Input& previous_input, bool hold);

  /// The states zeta(k+1..k+steps) the manoeuvre would produce from x after Step(x, ...) returned
  /// `command` (rigid-body model, RK4), held at rest once it ends (or throughout, with `hold`):
  /// the plan other robots see.
  std::vector<State> Predict(const State& x, const Input& command, int steps,
                             bool hold = false) const;

  /// The target's offsets from x in the target's frame (m, m) and its heading error (rad).
  Eigen::Vector3d Error(const State& x) const;

  bool active() const { return phase_ != DockPhase::kIdle; }
  DockPhase phase() const { return phase_; }
  const Pose2& target() const { return target_; }
  /// Whether the current leg (or the next, when steering) is sideways.
  bool sideways() const { return axis_ == 1; }
  void Reset() { phase_ = DockPhase::kIdle; }
  const DockSettings& settings() const { return s_; }

 private:
  Input Command(const State& x, const Input& previous_input, bool hold);
  // Starts the first leg from `leg` on that still has a distance to go; ends the round when none.
  void BeginLeg(const State& x, int leg);
  void BeginRound(const State& x);

  VehicleGeometry g_;
  DockSettings s_;
  TurnInPlace turn_;
  WheelLimits lim_;
  Pose2 target_;
  DockOrder order_ = DockOrder::kAheadFirst;
  bool may_turn_ = false;
  DockPhase phase_ = DockPhase::kIdle;
  int round_ = 0;
  int leg_ = 0;       // 0 or 1, in order_
  int axis_ = 0;      // 0: ahead (body x), 1: sideways (body y)
  double sign_ = 1.0; // the direction the wheels roll forward in along the axis
  double steer_f_ = 0.0, steer_r_ = 0.0;
  int steps_ = 0, max_steps_ = 0;
  bool finished_ = false, reached_ = false;
};

}  // namespace wardfleet::controller
