#include "wardfleet/controller/robot_catalogue.hpp"

#include <stdexcept>
#include <string>

namespace wardfleet::controller {

const char* ToString(RobotKind kind) { return kind == RobotKind::kBed ? "bed" : "cart"; }

RobotKind ParseRobotKind(std::string_view text) {
  if (text == "bed") return RobotKind::kBed;
  if (text == "cart") return RobotKind::kCart;
  throw std::invalid_argument("unknown robot kind '" + std::string(text) +
                              "' (expected bed or cart)");
}

const RobotSpec& Spec(RobotKind kind) {
  static const RobotSpec kBed{RobotKind::kBed, VehicleGeometry{1.2, 1.2, 2.6, 1.0}, 1.5, true};
  static const RobotSpec kCart{RobotKind::kCart, VehicleGeometry{0.45, 0.45, 1.2, 0.7}, 2.0, true};
  return kind == RobotKind::kBed ? kBed : kCart;
}

}  // namespace wardfleet::controller
