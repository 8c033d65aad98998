#include "wardfleet/controller/geometry.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <stdexcept>
#include <vector>

namespace wardfleet::controller {
namespace {

// Independent references: boundaries sampled densely, each sample's exact distance to the other
// shape's edges; overlap from edge intersections and containment (not the separating axis test).
double PointToEdges(const Vec2& p, std::span<const Vec2> v, bool closed) {
  double best = 1e300;
  const std::size_t edges = closed ? v.size() : v.size() - 1;
  for (std::size_t i = 0; i < edges; ++i) {
    best = std::min(best, PointSegmentDistance(p, Segment{v[i], v[(i + 1) % v.size()]}));
  }
  return best;
}

double BruteDistance(std::span<const Vec2> a, bool a_closed, std::span<const Vec2> b, bool b_closed,
                     int samples_per_edge) {
  double best = 1e300;
  auto sweep = [&](std::span<const Vec2> from, bool closed, std::span<const Vec2> to,
                   bool to_closed) {
    const std::size_t edges = closed ? from.size() : from.size() - 1;
    for (std::size_t i = 0; i < edges; ++i) {
      const Vec2 p = from[i], q = from[(i + 1) % from.size()];
      for (int k = 0; k <= samples_per_edge; ++k) {
        const Vec2 s = p + (q - p) * (static_cast<double>(k) / samples_per_edge);
        best = std::min(best, PointToEdges(s, to, to_closed));
      }
    }
  };
  sweep(a, a_closed, b, b_closed);
  sweep(b, b_closed, a, a_closed);
  return best;
}

bool SegmentsIntersect(const Vec2& p1, const Vec2& p2, const Vec2& q1, const Vec2& q2) {
  auto orient = [](const Vec2& a, const Vec2& b, const Vec2& c) {
    return (b - a).x() * (c - a).y() - (b - a).y() * (c - a).x();
  };
  const double d1 = orient(q1, q2, p1), d2 = orient(q1, q2, p2);
  const double d3 = orient(p1, p2, q1), d4 = orient(p1, p2, q2);
  return ((d1 > 0) != (d2 > 0)) && ((d3 > 0) != (d4 > 0));
}

bool BruteOverlap(const ConvexPolygon& a, const ConvexPolygon& b) {
  for (const Vec2& p : a.vertices())
    if (b.Contains(p)) return true;
  for (const Vec2& p : b.vertices())
    if (a.Contains(p)) return true;
  for (int i = 0; i < a.size(); ++i) {
    for (int j = 0; j < b.size(); ++j) {
      if (SegmentsIntersect(a.vertex(i), a.vertex((i + 1) % a.size()), b.vertex(j),
                            b.vertex((j + 1) % b.size()))) {
        return true;
      }
    }
  }
  return false;
}

ConvexPolygon RandomConvex(std::mt19937& rng, const Vec2& centre, double radius) {
  // Points on a circle at sorted random angles are in convex position.
  std::uniform_real_distribution<double> ang(0.0, 2.0 * M_PI);
  std::uniform_int_distribution<int> count(3, 8);
  std::vector<double> angles(static_cast<std::size_t>(count(rng)));
  for (double& a : angles) a = ang(rng);
  std::sort(angles.begin(), angles.end());
  std::vector<Vec2> v;
  for (double a : angles) v.push_back(centre + radius * Vec2(std::cos(a), std::sin(a)));
  return ConvexPolygon::FromVertices(v);
}

TEST(Geometry, RectangleVerticesAreCounterClockwiseAroundTheCentre) {
  const ConvexPolygon r = ConvexPolygon::Rectangle(Pose2{1.0, 2.0, M_PI / 2}, 2.6, 1.0);
  ASSERT_EQ(r.size(), 4);
  // Heading +y: the front edge is at y = 2 + 1.3, the left edge at x = 1 - 0.5.
  EXPECT_NEAR(r.vertex(0).x(), 1.5, 1e-12);
  EXPECT_NEAR(r.vertex(0).y(), 3.3, 1e-12);
  EXPECT_NEAR(r.vertex(1).x(), 0.5, 1e-12);
  EXPECT_NEAR(r.Centroid().x(), 1.0, 1e-12);
  EXPECT_NEAR(r.Centroid().y(), 2.0, 1e-12);
  EXPECT_NEAR(r.BoundingRadius(), std::hypot(1.3, 0.5), 1e-12);
}

TEST(Geometry, RectangleDistancesMatchBruteForce) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> pos(-4.0, 4.0), ang(-M_PI, M_PI), size(0.2, 3.0);
  int overlaps = 0;
  for (int trial = 0; trial < 400; ++trial) {
    const ConvexPolygon a =
        ConvexPolygon::Rectangle(Pose2{pos(rng), pos(rng), ang(rng)}, size(rng), size(rng));
    const ConvexPolygon b =
        ConvexPolygon::Rectangle(Pose2{pos(rng), pos(rng), ang(rng)}, size(rng), size(rng));
    const DistanceResult d = Distance(a, b);
    const bool brute_overlap = BruteOverlap(a, b);
    ASSERT_EQ(d.overlap, brute_overlap) << "trial " << trial;
    if (brute_overlap) {
      ++overlaps;
      EXPECT_EQ(d.distance, 0.0);
      EXPECT_GT(d.penetration, 0.0);
      // Moving A out along the normal by the penetration (plus a hair) separates the shapes.
      const Vec2 shift = d.normal * (d.penetration + 1e-9);
      const ConvexPolygon moved = a.Transformed(Pose2{shift.x(), shift.y(), 0.0});
      EXPECT_FALSE(BruteOverlap(moved, b)) << "trial " << trial;
      continue;
    }
    const double brute = BruteDistance(a.vertices(), true, b.vertices(), true, 400);
    // Sampling overestimates by at most half a sample spacing (edges <= 3 m: 3.75 mm).
    EXPECT_LE(d.distance, brute + 1e-12) << "trial " << trial;
    EXPECT_GE(d.distance, brute - 4e-3) << "trial " << trial;
    EXPECT_NEAR((d.point_a - d.point_b).norm(), d.distance, 1e-12);
    EXPECT_NEAR(PointToEdges(d.point_a, a.vertices(), true), 0.0, 1e-12);
    EXPECT_NEAR(PointToEdges(d.point_b, b.vertices(), true), 0.0, 1e-12);
    EXPECT_NEAR(d.normal.dot(d.point_a - d.point_b), d.distance, 1e-9);
  }
  EXPECT_GT(overlaps, 20);  // both branches exercised
}

TEST(Geometry, ConvexPolygonAndSegmentDistancesMatchBruteForce) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> pos(-3.0, 3.0), rad(0.2, 1.5);
  for (int trial = 0; trial < 300; ++trial) {
    const ConvexPolygon a = RandomConvex(rng, Vec2(pos(rng), pos(rng)), rad(rng));
    const ConvexPolygon b = RandomConvex(rng, Vec2(pos(rng), pos(rng)), rad(rng));
    const DistanceResult d = Distance(a, b);
    ASSERT_EQ(d.overlap, BruteOverlap(a, b)) << "trial " << trial;
    if (!d.overlap) {
      const double brute = BruteDistance(a.vertices(), true, b.vertices(), true, 400);
      EXPECT_LE(d.distance, brute + 1e-12);
      EXPECT_GE(d.distance, brute - 4e-3);
    }
    const Segment s{Vec2(pos(rng), pos(rng)), Vec2(pos(rng), pos(rng))};
    const DistanceResult ds = Distance(a, s);
    const std::array<Vec2, 2> sv{s.a, s.b};
    bool crosses = a.Contains(s.a) || a.Contains(s.b);
    for (int i = 0; i < a.size(); ++i) {
      crosses |= SegmentsIntersect(a.vertex(i), a.vertex((i + 1) % a.size()), s.a, s.b);
    }
    ASSERT_EQ(ds.overlap, crosses) << "trial " << trial;
    if (!crosses) {
      const double brute = BruteDistance(a.vertices(), true, sv, false, 2000);
      EXPECT_LE(ds.distance, brute + 1e-12);
      EXPECT_GE(ds.distance, brute - 4e-3);
      EXPECT_NEAR((ds.point_a - ds.point_b).norm(), ds.distance, 1e-12);
    }
  }
}

TEST(Geometry, FlatFrontEdgeGivesAStraightAheadClosestPair) {
  // The paper's stall (paper-scenarios.md): an obstacle whose nearest point lies within the
  // robot's width is closest straight ahead of the flat front edge.
  const ConvexPolygon robot = ConvexPolygon::Rectangle(Pose2{0, 0, 0}, 2.6, 1.0);
  const ConvexPolygon box = ConvexPolygon::Rectangle(Pose2{3.0, 0.2, M_PI / 2}, 2.0, 0.8);
  const DistanceResult d = Distance(robot, box);
  EXPECT_NEAR(d.distance, 3.0 - 0.4 - 1.3, 1e-12);
  EXPECT_NEAR(d.normal.x(), -1.0, 1e-12);
  EXPECT_NEAR(d.normal.y(), 0.0, 1e-12);
}

TEST(Geometry, BadPolygonsAreRejectedWithAReason) {
  const std::vector<Vec2> two{{0, 0}, {1, 0}};
  EXPECT_THROW(ConvexPolygon::FromVertices(two), std::invalid_argument);
  const std::vector<Vec2> dart{{0, 0}, {2, 0}, {1, 0.3}, {1, 2}};
  try {
    ConvexPolygon::FromVertices(dart);
    FAIL() << "a non-convex polygon was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("not strictly convex"), std::string::npos) << e.what();
  }
  const std::vector<Vec2> collinear{{0, 0}, {1, 0}, {2, 0}};
  EXPECT_THROW(ConvexPolygon::FromVertices(collinear), std::invalid_argument);
  const std::vector<Vec2> nan{{0, 0}, {1, 0}, {0, std::nan("")}};
  EXPECT_THROW(ConvexPolygon::FromVertices(nan), std::invalid_argument);
  EXPECT_THROW(ConvexPolygon::Rectangle(Pose2{}, -1.0, 1.0), std::invalid_argument);
  // Clockwise input is accepted and stored counter-clockwise.
  const std::vector<Vec2> cw{{0, 0}, {0, 1}, {1, 1}, {1, 0}};
  const ConvexPolygon p = ConvexPolygon::FromVertices(cw);
  EXPECT_TRUE(p.Contains(Vec2(0.5, 0.5)));
  EXPECT_FALSE(p.Contains(Vec2(1.5, 0.5)));
}

}  // namespace
}  // namespace wardfleet::controller
