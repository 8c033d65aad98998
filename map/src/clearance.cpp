#include "wardfleet/map/clearance.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace wardfleet::map {

ExactClearance::ExactClearance(const Facility& facility) : pieces_(facility.SolidPieces()) {
  for (const controller::ConvexPolygon& p : pieces_) {
    centres_.push_back(p.Centroid());
    radii_.push_back(p.BoundingRadius());
  }
}

double ExactClearance::At(const Pose2& pose, double length, double width) const {
  return At(controller::ConvexPolygon::Rectangle(pose, length, width));
}

double ExactClearance::At(const controller::ConvexPolygon& outline) const {
  const Vec2 centre = outline.Centroid();
  const double reach = outline.BoundingRadius();
  double least = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < pieces_.size(); ++i) {
    const double gap = (centres_[i] - centre).norm() - radii_[i] - reach;
    if (gap >= least) continue;
    least = std::min(least, controller::Distance(outline, pieces_[i]).distance);
  }
  return least;
}

}  // namespace wardfleet::map
