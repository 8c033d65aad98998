#pragma once
// The scenario's reference route as a path with arc length: a polyline with circular fillets,
// projection of the robot onto it (its progress, never jumping back) and the N_p + lookahead
// window of reference points the controller tracks (paper-scenarios.md).

#include <span>
#include <vector>

#include "wardfleet/controller/types.hpp"
#include "wardfleet/runs/scenario.hpp"

namespace wardfleet::runs {

class ReferencePath {
 public:
  /// Throws std::invalid_argument for fewer than 2 distinct points or a fillet that does not fit.
  explicit ReferencePath(const ReferenceSpec& spec);

  double length() const { return stations_.back(); }
  /// The point at arc length s; beyond either end the path continues straight along the end leg.
  Vec2 PointAt(double s) const;
  /// The tangent direction (rad) at arc length s.
  double TangentAt(double s) const;
  /// Arc length of the point nearest to p among s in [s_from, s_from + search_window]; the
  /// result is never below s_from (progress never jumps back).
  double Project(const Vec2& p, double s_from, double search_window = 5.0) const;
  /// Signed distance of p from the path at arc length s, positive to the left.
  double LateralOffset(const Vec2& p, double s) const;

  /// reference[j] = the point (j + 1) * speed * dt ahead of arc length s, j = 0..count-1, with
  /// the heading of the spec's heading mode and both wheel speeds at the spec's speed.
  void Window(double s, double dt, std::span<controller::ReferencePoint> out) const;

  const std::vector<Vec2>& points() const { return points_; }

 private:
  ReferenceSpec spec_;
  std::vector<Vec2> points_;      // dense: straight legs and fillets sampled every ~2 cm
  std::vector<double> stations_;  // arc length at each point
};

/// Builds the dense polyline of a reference with fillets; throws like ReferencePath.
std::vector<Vec2> FilletPolyline(const std::vector<Vec2>& polyline, double radius);

}  // namespace wardfleet::runs
