#include "wardfleet/fleet/robot.hpp"

#include <cmath>
#include <stdexcept>

namespace wardfleet::fleet {

const char* ToString(RobotKind kind) { return kind == RobotKind::kBed ? "bed" : "cart"; }

RobotKind ParseRobotKind(std::string_view text) {
  if (text == "bed") return RobotKind::kBed;
  if (text == "cart") return RobotKind::kCart;
  throw std::invalid_argument("unknown robot kind '" + std::string(text) +
                              "' (expected bed or cart)");
}

RobotModel RobotModel::Bed() {
  RobotModel m;
  m.kind = RobotKind::kBed;
  m.geometry = controller::VehicleGeometry{1.2, 1.2, 2.6, 1.0};
  m.emergency_deceleration = 1.5;
  return m;
}

RobotModel RobotModel::Cart() {
  RobotModel m;
  m.kind = RobotKind::kCart;
  m.geometry = controller::VehicleGeometry{0.45, 0.45, 1.2, 0.7};
  m.emergency_deceleration = 2.0;
  return m;
}

// Both kinds plan head first: a cart may crab, but the MPC tracks a sideways leg of a route poorly
// (its wheels need 0.6 s at the steering rate limit to turn through 90 degrees, and meanwhile it
// drives on in its heading), so its routes turn it instead (docs/fleet.md).
planner::Footprint RobotModel::footprint() const {
  return planner::Footprint{geometry.length, geometry.width, true, geometry.l_f,
                            geometry.l_r};
}

double RobotModel::circumradius() const { return 0.5 * std::hypot(geometry.length, geometry.width); }

}  // namespace wardfleet::fleet
