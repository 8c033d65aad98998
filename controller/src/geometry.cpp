#include "wardfleet/controller/geometry.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace wardfleet::controller {

namespace {

double Cross(const Vec2& a, const Vec2& b) { return a.x() * b.y() - a.y() * b.x(); }

// A shape given by its vertices: a closed convex polygon, or an open chain of one edge (segment).
struct Shape {
  std::span<const Vec2> v;
  bool closed;
  int edges() const { return closed ? static_cast<int>(v.size()) : static_cast<int>(v.size()) - 1; }
  const Vec2& p(int i) const { return v[static_cast<std::size_t>(i)]; }
  const Vec2& q(int i) const { return v[static_cast<std::size_t>((i + 1) % v.size())]; }
};

void Project(const Shape& s, const Vec2& axis, double* lo, double* hi) {
  *lo = std::numeric_limits<double>::infinity();
  *hi = -*lo;
  for (const Vec2& p : s.v) {
    const double d = p.dot(axis);
    *lo = std::min(*lo, d);
    *hi = std::max(*hi, d);
  }
}

// Separating-axis test over the edge normals of `axes_of`. Returns false as soon as an axis
// separates; otherwise tracks the axis of least penetration (oriented from b towards a).
bool OverlapOnAxesOf(const Shape& axes_of, const Shape& a, const Shape& b, double* best_depth,
                     Vec2* best_normal) {
  for (int i = 0; i < axes_of.edges(); ++i) {
    const Vec2 e = axes_of.q(i) - axes_of.p(i);
    const double len = e.norm();
    if (len <= 0.0) continue;
    const Vec2 n(e.y() / len, -e.x() / len);
    double alo, ahi, blo, bhi;
    Project(a, n, &alo, &ahi);
    Project(b, n, &blo, &bhi);
    if (ahi < blo || bhi < alo) return false;
    const double push_plus = bhi - alo;   // move a along +n
    const double push_minus = ahi - blo;  // move a along -n
    if (push_plus < *best_depth) {
      *best_depth = push_plus;
      *best_normal = n;
    }
    if (push_minus < *best_depth) {
      *best_depth = push_minus;
      *best_normal = -n;
    }
  }
  return true;
}

Vec2 ClosestOnSegment(const Vec2& p, const Vec2& a, const Vec2& b) {
  const Vec2 ab = b - a;
  const double len2 = ab.squaredNorm();
  const double t = len2 > 0.0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return a + t * ab;
}

DistanceResult ShapeDistance(const Shape& a, const Shape& b) {
  DistanceResult r;
  double depth = std::numeric_limits<double>::infinity();
  Vec2 normal = Vec2::UnitX();
  const bool overlap =
      OverlapOnAxesOf(a, a, b, &depth, &normal) && OverlapOnAxesOf(b, a, b, &depth, &normal);
  // A segment has a single axis of its own; with a closed polygon that is enough for SAT in 2D
  // because the separating axis is always normal to an edge of one of the two shapes.
  if (overlap) {
    r.overlap = true;
    r.distance = 0.0;
    r.normal = normal;
    r.penetration = depth;
    // The deepest point of A along -normal, and where it would touch B after separation.
    double lo = std::numeric_limits<double>::infinity();
    for (const Vec2& p : a.v) {
      if (p.dot(normal) < lo) {
        lo = p.dot(normal);
        r.point_a = p;
      }
    }
    r.point_b = r.point_a + depth * normal;
    return r;
  }
  double best = std::numeric_limits<double>::infinity();
  for (const Vec2& p : a.v) {
    for (int i = 0; i < b.edges(); ++i) {
      const Vec2 c = ClosestOnSegment(p, b.p(i), b.q(i));
      const double d2 = (p - c).squaredNorm();
      if (d2 < best) {
        best = d2;
        r.point_a = p;
        r.point_b = c;
      }
    }
  }
  for (const Vec2& p : b.v) {
    for (int i = 0; i < a.edges(); ++i) {
      const Vec2 c = ClosestOnSegment(p, a.p(i), a.q(i));
      const double d2 = (p - c).squaredNorm();
      if (d2 < best) {
        best = d2;
        r.point_a = c;
        r.point_b = p;
      }
    }
  }
  r.distance = std::sqrt(best);
  r.normal = r.distance > 0.0 ? Vec2((r.point_a - r.point_b) / r.distance) : Vec2::UnitX();
  return r;
}

}  // namespace

ConvexPolygon ConvexPolygon::FromVertices(std::span<const Vec2> vertices) {
  const int n = static_cast<int>(vertices.size());
  if (n < 3 || n > kMaxVertices) {
    std::ostringstream os;
    os << "convex polygon needs 3 to " << kMaxVertices << " vertices, got " << n;
    throw std::invalid_argument(os.str());
  }
  for (const Vec2& p : vertices) {
    if (!p.allFinite()) throw std::invalid_argument("convex polygon has a non-finite vertex");
  }
  double area2 = 0.0;
  for (int i = 0; i < n; ++i) area2 += Cross(vertices[i], vertices[(i + 1) % n]);
  if (!(std::abs(area2) > 1e-12)) throw std::invalid_argument("convex polygon has zero area");
  const double sign = area2 > 0.0 ? 1.0 : -1.0;
  ConvexPolygon poly;
  poly.count_ = n;
  for (int i = 0; i < n; ++i) {
    poly.vertices_[i] = sign > 0.0 ? vertices[i] : vertices[n - 1 - i];
  }
  // Strict convexity: every turn is to the left, and the boundary winds around once.
  double turning = 0.0;
  for (int i = 0; i < n; ++i) {
    const Vec2 e0 = poly.vertices_[(i + 1) % n] - poly.vertices_[i];
    const Vec2 e1 = poly.vertices_[(i + 2) % n] - poly.vertices_[(i + 1) % n];
    const double c = Cross(e0, e1);
    if (!(c > 1e-12 * e0.norm() * e1.norm())) {
      std::ostringstream os;
      os << "polygon is not strictly convex at vertex " << (i + 1) % n << " ("
         << poly.vertices_[(i + 1) % n].x() << ", " << poly.vertices_[(i + 1) % n].y() << ")";
      throw std::invalid_argument(os.str());
    }
    turning += std::atan2(c, e0.dot(e1));
  }
  if (std::abs(turning - 2.0 * M_PI) > 1e-6) {
    throw std::invalid_argument("polygon winds more than once (self-intersecting)");
  }
  return poly;
}

ConvexPolygon ConvexPolygon::Rectangle(const Pose2& centre, double length, double width) {
  if (!(length > 0.0) || !(width > 0.0) || !std::isfinite(length) || !std::isfinite(width)) {
    std::ostringstream os;
    os << "rectangle needs a positive finite length and width, got " << length << " x " << width;
    throw std::invalid_argument(os.str());
  }
  ConvexPolygon poly;
  poly.count_ = 4;
  const double c = std::cos(centre.heading), s = std::sin(centre.heading);
  const Vec2 ax(c * 0.5 * length, s * 0.5 * length), ay(-s * 0.5 * width, c * 0.5 * width);
  const Vec2 o(centre.x, centre.y);
  poly.vertices_[0] = o + ax - ay;
  poly.vertices_[1] = o + ax + ay;
  poly.vertices_[2] = o - ax + ay;
  poly.vertices_[3] = o - ax - ay;
  return poly;
}

ConvexPolygon ConvexPolygon::Transformed(const Pose2& pose) const {
  ConvexPolygon out;
  out.count_ = count_;
  const double c = std::cos(pose.heading), s = std::sin(pose.heading);
  for (int i = 0; i < count_; ++i) {
    const Vec2& p = vertices_[i];
    out.vertices_[i] = Vec2(pose.x + c * p.x() - s * p.y(), pose.y + s * p.x() + c * p.y());
  }
  return out;
}

Vec2 ConvexPolygon::Centroid() const {
  double area2 = 0.0;
  Vec2 c = Vec2::Zero();
  for (int i = 0; i < count_; ++i) {
    const Vec2& p = vertices_[i];
    const Vec2& q = vertices_[(i + 1) % count_];
    const double w = Cross(p, q);
    area2 += w;
    c += w * (p + q);
  }
  return c / (3.0 * area2);
}

double ConvexPolygon::BoundingRadius() const {
  const Vec2 c = Centroid();
  double r2 = 0.0;
  for (int i = 0; i < count_; ++i) r2 = std::max(r2, (vertices_[i] - c).squaredNorm());
  return std::sqrt(r2);
}

bool ConvexPolygon::Contains(const Vec2& p) const {
  for (int i = 0; i < count_; ++i) {
    if (Cross(vertices_[(i + 1) % count_] - vertices_[i], p - vertices_[i]) < 0.0) return false;
  }
  return true;
}

DistanceResult Distance(const ConvexPolygon& a, const ConvexPolygon& b) {
  return ShapeDistance({a.vertices(), true}, {b.vertices(), true});
}

DistanceResult Distance(const ConvexPolygon& a, const Segment& b) {
  const std::array<Vec2, 2> v{b.a, b.b};
  return ShapeDistance({a.vertices(), true}, {std::span<const Vec2>(v), false});
}

double PointSegmentDistance(const Vec2& p, const Segment& s, Vec2* closest) {
  const Vec2 c = ClosestOnSegment(p, s.a, s.b);
  if (closest != nullptr) *closest = c;
  return (p - c).norm();
}

}  // namespace wardfleet::controller
