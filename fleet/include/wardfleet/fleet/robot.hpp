#pragma once
// What a robot of the fleet is: a bed or a material cart, both with the same two independently
// driven and steered modules (the paper's drive, Eq. 1-9), differing in their geometry.

#include <string>
#include <string_view>

#include "wardfleet/controller/settings.hpp"
#include "wardfleet/planner/planner.hpp"

namespace wardfleet::fleet {

enum class RobotKind { kBed, kCart };

const char* ToString(RobotKind kind);
/// Parses "bed" or "cart"; throws std::invalid_argument naming the text otherwise.
RobotKind ParseRobotKind(std::string_view text);

/// A robot's geometry and the limits the fleet needs to know about it.
struct RobotModel {
  RobotKind kind = RobotKind::kBed;
  controller::VehicleGeometry geometry;
  /// m/s^2; what the robot's firmware watchdog brakes at when commands stop (may exceed the MPC's
  /// comfort limit u_max).
  double emergency_deceleration = 1.5;

  /// The paper's bed: 2.6 m x 1.0 m, l_f = l_r = 1.2 m, emergency braking at 1.5 m/s^2.
  static RobotModel Bed();
  /// A material cart: 1.2 m x 0.7 m, l_f = l_r = 0.45 m, emergency braking at 2.0 m/s^2.
  static RobotModel Cart();
  static RobotModel Of(RobotKind kind) { return kind == RobotKind::kBed ? Bed() : Cart(); }

  /// The planner's footprint: the same rectangle, head first for both kinds (docs/fleet.md).
  planner::Footprint footprint() const;
  /// m; half the footprint's diagonal.
  double circumradius() const;
};

}  // namespace wardfleet::fleet
