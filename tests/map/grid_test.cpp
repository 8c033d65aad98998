#include "wardfleet/map/grid.hpp"

#include <gtest/gtest.h>

#include <algorithm>

#include <cmath>
#include <random>

namespace wardfleet::map {
namespace {

// The distance the grid promises at a cell centre, computed the slow way: to the nearest
// occupied cell centre, minus half a cell, truncated; -res/2 reads as 0.
double BruteForceCellDistance(const DistanceGrid& g, int ix, int iy) {
  if (g.Occupied(ix, iy)) return 0.0;
  double best = std::numeric_limits<double>::infinity();
  for (int y = 0; y < g.size_y(); ++y) {
    for (int x = 0; x < g.size_x(); ++x) {
      if (g.Occupied(x, y)) best = std::min(best, std::hypot(x - ix, y - iy));
    }
  }
  return std::min(best * g.resolution() - g.resolution() / 2, g.max_distance());
}

void ExpectMatchesBruteForce(const DistanceGrid& g) {
  for (int y = 0; y < g.size_y(); ++y) {
    for (int x = 0; x < g.size_x(); ++x) {
      ASSERT_NEAR(g.CellDistance(x, y), BruteForceCellDistance(g, x, y), 1e-4)
          << "cell (" << x << ", " << y << ")";
    }
  }
}

TEST(DistanceGridTest, EmptyGridReadsMaxDistance) {
  DistanceGrid g({0.0, 0.0}, 0.1, 20, 10, 0.5);
  g.Update();
  EXPECT_DOUBLE_EQ(g.Distance({1.0, 0.5}), 0.5);
  EXPECT_FALSE(g.Occupied(3, 3));
  EXPECT_TRUE(g.Occupied(-1, 3));  // outside the grid counts as occupied
  EXPECT_DOUBLE_EQ(g.Distance({-1.0, 0.5}), 0.0);
}

TEST(DistanceGridTest, SingleObstacleDistanceIsToItsBoundary) {
  DistanceGrid g({0.0, 0.0}, 0.1, 40, 40, 3.0);
  g.SetObserved(20, 20, true);  // the square [2.0, 2.1] x [2.0, 2.1]
  g.Update();
  EXPECT_NEAR(g.Distance({2.55, 2.05}), 0.45, 1e-6);  // 0.5 m centre to centre, minus half a cell
  EXPECT_NEAR(g.Distance({2.05, 1.25}), 0.75, 1e-6);
  EXPECT_DOUBLE_EQ(g.Distance({2.05, 2.05}), 0.0);
  EXPECT_NEAR(g.Distance({2.1, 2.05}), 0.0, 1e-6);  // on the boundary
}

TEST(DistanceGridTest, RandomOccupancyMatchesBruteForce) {
  std::mt19937 rng(7);
  std::bernoulli_distribution occupied(0.03);
  DistanceGrid g({-1.0, 2.0}, 0.05, 37, 23, 0.6);
  for (int y = 0; y < g.size_y(); ++y) {
    for (int x = 0; x < g.size_x(); ++x) g.SetObserved(x, y, occupied(rng));
  }
  g.Update();
  ExpectMatchesBruteForce(g);
}

TEST(DistanceGridTest, AnyObservedInMatchesAScanAsCellsComeAndGo) {
  std::mt19937 rng(5);
  std::uniform_int_distribution<int> px(0, 70), py(0, 44);
  DistanceGrid g({0.0, 0.0}, 0.05, 71, 45, 0.4);  // not a multiple of the block size
  auto scan = [&](int x0, int y0, int x1, int y1) {
    for (int y = std::max(y0, 0); y <= std::min(y1, g.size_y() - 1); ++y) {
      for (int x = std::max(x0, 0); x <= std::min(x1, g.size_x() - 1); ++x) {
        if (g.ObservedOccupied(x, y)) return true;
      }
    }
    return false;
  };
  EXPECT_FALSE(g.AnyObservedIn(-5, -5, 100, 100));
  for (int round = 0; round < 200; ++round) {
    const int x = px(rng), y = py(rng);
    g.SetObserved(x, y, round % 4 != 3);  // cells set, and some cleared again
    const int a = px(rng) - 5, b = py(rng) - 5;
    const int c = a + px(rng) / 3, d = b + py(rng) / 3;
    EXPECT_EQ(g.AnyObservedIn(a, b, c, d), scan(a, b, c, d)) << a << " " << b << " " << c << " " << d;
  }
  for (int y = 0; y < g.size_y(); ++y) {
    for (int x = 0; x < g.size_x(); ++x) g.SetObserved(x, y, false);
  }
  EXPECT_FALSE(g.AnyObservedIn(0, 0, g.size_x() - 1, g.size_y() - 1));
}

TEST(DistanceGridTest, IncrementalUpdatesMatchFromScratch) {
  std::mt19937 rng(11);
  std::uniform_int_distribution<int> px(0, 59), py(0, 39);
  DistanceGrid g({0.0, 0.0}, 0.05, 60, 40, 0.4);
  g.AddStatic(ConvexPolygon::Rectangle({1.5, 0.2, 0.0}, 3.0, 0.1));
  g.Update();
  const std::uint64_t start = g.revision();
  for (int round = 0; round < 30; ++round) {
    const int x = px(rng), y = py(rng);
    g.SetObserved(x, y, !g.ObservedOccupied(x, y));
    if (round % 3 == 0) g.SetObserved(px(rng), py(rng), true);
    const CellBox region = g.Update();
    EXPECT_FALSE(region.empty());
    ExpectMatchesBruteForce(g);
  }
  EXPECT_GT(g.revision(), start);
  EXPECT_TRUE(g.Update().empty());  // nothing changed since
}

TEST(DistanceGridTest, StaticCellsStayWhenObservedCleared) {
  DistanceGrid g({0.0, 0.0}, 0.1, 20, 20, 1.0);
  g.AddStatic(ConvexPolygon::Rectangle({1.0, 1.0, 0.0}, 0.3, 0.3));
  g.Update();
  ASSERT_TRUE(g.StaticOccupied(10, 10));
  g.SetObserved(10, 10, true);
  g.SetObserved(10, 10, false);
  g.Update();
  EXPECT_TRUE(g.Occupied(10, 10));
}

TEST(DistanceGridTest, StaticRasterisationIsConservative) {
  // A rotated wall: every cell it touches is occupied, and no cell it does not touch is.
  DistanceGrid g({0.0, 0.0}, 0.05, 80, 80, 1.0);
  const ConvexPolygon wall = ConvexPolygon::Rectangle({2.0, 2.0, 0.5}, 3.0, 0.15);
  g.AddStatic(wall);
  int occupied = 0;
  for (int y = 0; y < 80; ++y) {
    for (int x = 0; x < 80; ++x) {
      const Vec2 lo(0.05 * x, 0.05 * y);
      const ConvexPolygon cell =
          ConvexPolygon::Rectangle({lo.x() + 0.025, lo.y() + 0.025, 0.0}, 0.05 - 1e-6, 0.05 - 1e-6);
      const controller::DistanceResult d = controller::Distance(wall, cell);
      if (g.StaticOccupied(x, y)) {
        ++occupied;
        EXPECT_LT(d.distance, 1e-5) << x << "," << y;
      } else {
        EXPECT_GT(d.distance, 0.0) << x << "," << y;
      }
    }
  }
  EXPECT_GT(occupied, 3.0 * 0.15 / (0.05 * 0.05));  // at least the wall's area in cells
}

TEST(DistanceGridTest, FootprintClearanceAgainstExactGeometry) {
  // A corridor of two walls; the rectangle's clearance from the grid is within a cell of the exact
  // distance to the walls, and never more than it by more than the rasterisation error.
  DistanceGrid g({0.0, 0.0}, 0.05, 200, 80, 2.0);
  const ConvexPolygon lower = ConvexPolygon::Rectangle({5.0, 0.5, 0.0}, 10.0, 0.2);
  const ConvexPolygon upper = ConvexPolygon::Rectangle({5.0, 3.3, 0.0}, 10.0, 0.2);
  g.AddStatic(lower);
  g.AddStatic(upper);
  g.Update();
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> ux(3.0, 7.0), uy(1.0, 2.8), uh(-3.14, 3.14);
  for (int i = 0; i < 200; ++i) {
    const Pose2 pose{ux(rng), uy(rng), uh(rng)};
    const ConvexPolygon bed = ConvexPolygon::Rectangle(pose, 2.0, 0.8);
    const double exact = std::min(controller::Distance(bed, lower).distance,
                                  controller::Distance(bed, upper).distance);
    const double grid = g.FootprintClearance(pose, 2.0, 0.8);
    EXPECT_NEAR(grid, std::min(exact, 2.0), 0.06) << i;
    EXPECT_LE(grid, exact + 0.015) << i;  // the grid may only err towards caution (or barely)
    EXPECT_EQ(g.FootprintFree(pose, 2.0, 0.8, 0.2), grid >= 0.2) << i;
  }
}

TEST(DistanceGridTest, ObstacleInsideTheFootprintIsACollision) {
  DistanceGrid g({0.0, 0.0}, 0.05, 100, 100, 2.0);
  g.SetObserved(50, 50, true);  // a thin pole at (2.525, 2.525)
  g.Update();
  const Pose2 over{2.5, 2.5, 0.3};  // a 2.6 x 1.0 bed straddling it
  EXPECT_DOUBLE_EQ(g.FootprintClearance(over, 2.6, 1.0), 0.0);
  EXPECT_FALSE(g.FootprintFree(over, 2.6, 1.0, 0.1));
  const Pose2 beside{2.5, 3.3, 0.0};  // 0.75 m from its centre: 0.225 m clear of its boundary
  EXPECT_NEAR(g.FootprintClearance(beside, 2.6, 1.0), 0.225, 0.03);
  EXPECT_TRUE(g.FootprintFree(beside, 2.6, 1.0, 0.15));
  EXPECT_FALSE(g.FootprintFree(beside, 2.6, 1.0, 0.3));
}

TEST(DistanceGridTest, RejectsBadConstruction) {
  EXPECT_THROW(DistanceGrid({0.0, 0.0}, 0.0, 10, 10, 1.0), std::invalid_argument);
  EXPECT_THROW(DistanceGrid({0.0, 0.0}, 0.1, 0, 10, 1.0), std::invalid_argument);
  EXPECT_THROW(DistanceGrid({0.0, 0.0}, 0.1, 10, 10, std::nan("")), std::invalid_argument);
}

}  // namespace
}  // namespace wardfleet::map
