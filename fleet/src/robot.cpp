#include "wardfleet/fleet/robot.hpp"

#include <cmath>
#include <stdexcept>

#include "wardfleet/controller/model.hpp"

namespace wardfleet::fleet {

RobotModel RobotModel::Of(RobotKind kind) {
  const controller::RobotSpec& spec = controller::Spec(kind);
  RobotModel m;
  m.kind = kind;
  m.geometry = spec.geometry;
  m.emergency_deceleration = spec.emergency_deceleration;
  m.either_end_leads = spec.either_end_leads && controller::EitherEndMayLead(spec.geometry);
  return m;
}

planner::Footprint RobotModel::footprint() const {
  return planner::Footprint{geometry.length, geometry.width, controller::Spec(kind).head_first,
                            geometry.l_f, geometry.l_r};
}

double RobotModel::circumradius() const {
  return 0.5 * std::hypot(geometry.length, geometry.width);
}

}  // namespace wardfleet::fleet
