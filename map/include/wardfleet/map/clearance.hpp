#pragma once
// Exact footprint clearance against the facility's solid pieces (walls, door leaves, fixtures),
// computed with polygon distances rather than on a grid: what simulations and tests use as ground
// truth for "did it touch a wall".

#include <vector>

#include "wardfleet/controller/geometry.hpp"
#include "wardfleet/map/facility.hpp"

namespace wardfleet::map {

class ExactClearance {
 public:
  explicit ExactClearance(const Facility& facility);

  /// m; the least distance from an oriented rectangle (length x width, centred on `pose`) to any
  /// solid piece; 0 when it overlaps one.
  double At(const Pose2& pose, double length, double width) const;
  /// The same for any convex outline.
  double At(const controller::ConvexPolygon& outline) const;

 private:
  std::vector<controller::ConvexPolygon> pieces_;
  std::vector<Vec2> centres_;
  std::vector<double> radii_;
};

}  // namespace wardfleet::map
