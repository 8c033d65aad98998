#pragma once
// Planar geometry for the APF (paper Sec. III.C, Fig. 5): convex polygons, segments and the minimum
// distance between them with the two closest points.

#include <Eigen/Core>
#include <array>
#include <span>

namespace wardfleet::controller {

using Vec2 = Eigen::Vector2d;

/// A pose in the plane: position (m, world frame) and heading (rad from +x, counter-clockwise).
struct Pose2 {
  double x = 0.0;
  double y = 0.0;
  double heading = 0.0;
};

/// A line segment in the world frame (a wall piece).
struct Segment {
  Vec2 a = Vec2::Zero();
  Vec2 b = Vec2::Zero();
};

/// A convex polygon with at most kMaxVertices vertices, stored counter-clockwise. Fixed capacity so
/// that footprints and obstacles are built in the control loop without allocation.
class ConvexPolygon {
 public:
  static constexpr int kMaxVertices = 16;

  ConvexPolygon() = default;
  /// Builds from vertices in either winding; throws std::invalid_argument when there are fewer
  /// than 3 or more than kMaxVertices, a coordinate is not finite, or the polygon is not strictly
  /// convex (collinear or repeated vertices, self-intersection) or has zero area.
  static ConvexPolygon FromVertices(std::span<const Vec2> vertices);
  /// The rectangle centred at (x, y), `length` along `heading`, `width` across it. Throws
  /// std::invalid_argument when length or width is not positive and finite.
  static ConvexPolygon Rectangle(const Pose2& centre, double length, double width);

  int size() const { return count_; }
  const Vec2& vertex(int i) const { return vertices_[static_cast<std::size_t>(i)]; }
  std::span<const Vec2> vertices() const {
    return {vertices_.data(), static_cast<std::size_t>(count_)};
  }
  /// The polygon moved rigidly: rotated by `pose.heading` about the origin, then shifted by
  /// (pose.x, pose.y). A polygon given around its own centre thus becomes the shape at that pose.
  ConvexPolygon Transformed(const Pose2& pose) const;
  Vec2 Centroid() const;
  /// Radius of the circle about Centroid() that contains every vertex.
  double BoundingRadius() const;
  bool Contains(const Vec2& p) const;

 private:
  std::array<Vec2, kMaxVertices> vertices_{};
  int count_ = 0;
};

/// Result of a distance query between shapes A and B.
struct DistanceResult {
  double distance = 0.0;        ///< m; 0 when the shapes touch or overlap
  Vec2 point_a = Vec2::Zero();  ///< closest point on A (Fig. 5: the red cross on the robot)
  Vec2 point_b = Vec2::Zero();  ///< closest point on B (Fig. 5: the blue cross on the obstacle)
  bool overlap = false;         ///< interiors intersect (or touch)
  /// Unit direction from B towards A: (point_a - point_b)/distance when apart; when overlapping,
  /// the separating axis of least penetration, oriented from B to A.
  Vec2 normal = Vec2::UnitX();
  double penetration = 0.0;  ///< m; overlap depth along `normal` (0 when apart)
};

/// Minimum distance between two convex polygons (separating-axis overlap test, then the minimum of
/// the vertex-to-edge distances).
DistanceResult Distance(const ConvexPolygon& a, const ConvexPolygon& b);
/// Minimum distance between a convex polygon and a segment.
DistanceResult Distance(const ConvexPolygon& a, const Segment& b);
/// Distance from a point to a segment, and the closest point on the segment.
double PointSegmentDistance(const Vec2& p, const Segment& s, Vec2* closest = nullptr);

}  // namespace wardfleet::controller
