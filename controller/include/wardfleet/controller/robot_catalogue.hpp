#pragma once
// The robot catalogue (issue 16): the kinds of robot the fleet has and each kind's geometry and
// braking, written once. The planner's footprint, the fleet's robot model and the simulated robot
// all read it; a new kind of robot is a new entry here.
//
// Both kinds have the paper's drive: two independently driven and steered modules (Eq. 1-9).
#include <string_view>

#include "wardfleet/controller/settings.hpp"

namespace wardfleet::controller {

enum class RobotKind {
  kBed,   ///< a motorised patient bed
  kCart,  ///< a material cart
};
/// "bed", "cart".
const char* ToString(RobotKind kind);
/// The inverse of ToString; throws std::invalid_argument "unknown robot kind 'X' (expected bed or
/// cart)" otherwise.
RobotKind ParseRobotKind(std::string_view text);

/// One kind of robot as the catalogue has it.
struct RobotSpec {
  RobotKind kind = RobotKind::kBed;
  /// The footprint (length along the heading, width) and the drive modules' distances from the
  /// reference point (l_f, l_r of the paper).
  VehicleGeometry geometry;
  /// m/s^2; what the firmware watchdog brakes at when commands stop (may exceed the MPC's comfort
  /// limit u_max).
  double emergency_deceleration = 1.5;
  /// Its routes are planned head first, sideways legs costing more. True for both kinds: a cart
  /// may crab, but the MPC tracks a sideways leg poorly (its wheels need 0.6 s at the steering
  /// rate limit to turn through 90 degrees, and meanwhile it drives on in its heading), so its
  /// routes turn it instead (docs/fleet.md).
  bool head_first = true;
  /// Its drive modules are the same at both ends (l_f == l_r) and its firmware drives them
  /// backwards as fast as forwards: either end may lead (fleet::RobotModel::either_end_leads).
  /// True for both kinds: a symmetric bed with two driven and steered wheels, a cart likewise.
  bool either_end_leads = true;
};

/// The catalogue's entry for `kind`:
/// - bed: 2.6 m x 1.0 m, l_f = l_r = 1.2 m (the paper's), emergency braking at 1.5 m/s^2;
/// - cart: 1.2 m x 0.7 m, l_f = l_r = 0.45 m, emergency braking at 2.0 m/s^2.
const RobotSpec& Spec(RobotKind kind);

}  // namespace wardfleet::controller
