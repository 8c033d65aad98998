#pragma once
// What a robot of the fleet is: a bed or a material cart, both with the same two independently
// driven and steered modules (the paper's drive, Eq. 1-9), differing in their geometry.

#include <string>
#include <string_view>

#include "wardfleet/controller/robot_catalogue.hpp"
#include "wardfleet/controller/settings.hpp"
#include "wardfleet/planner/planner.hpp"

namespace wardfleet::fleet {

// The kinds are the catalogue's (controller/robot_catalogue.hpp).
using controller::ParseRobotKind;
using controller::RobotKind;
using controller::ToString;

/// A robot's geometry and the limits the fleet needs to know about it.
struct RobotModel {
  RobotKind kind = RobotKind::kBed;
  controller::VehicleGeometry geometry;
  /// m/s^2; what the robot's firmware watchdog brakes at when commands stop (may exceed the MPC's
  /// comfort limit u_max).
  double emergency_deceleration = 1.5;
  /// It drives with either end leading alike: its drive modules are the same at both ends
  /// (controller::EitherEndMayLead: l_f == l_r) and drive backwards as fast as forwards. Its
  /// routes may then be planned rear first (CoordinatorSettings::either_end_leads). The
  /// catalogue's bed and cart are such robots.
  bool either_end_leads = false;

  /// The catalogue's robot of `kind` (controller::Spec).
  static RobotModel Of(RobotKind kind);
  static RobotModel Bed() { return Of(RobotKind::kBed); }
  static RobotModel Cart() { return Of(RobotKind::kCart); }

  /// The planner's footprint: the same rectangle, head first as the catalogue says (both kinds,
  /// docs/fleet.md).
  planner::Footprint footprint() const;
  /// m; half the footprint's diagonal.
  double circumradius() const;
};

}  // namespace wardfleet::fleet
