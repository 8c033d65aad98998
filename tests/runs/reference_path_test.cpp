#include "wardfleet/runs/reference_path.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <vector>

namespace wardfleet::runs {
namespace {

ReferenceSpec Corner(double radius) {
  ReferenceSpec spec;
  spec.polyline = {Vec2(0, 0), Vec2(30, 0), Vec2(30, 25)};
  spec.fillet_radius = radius;
  return spec;
}

TEST(ReferencePath, FilletReplacesTheCornerWithAQuarterCircle) {
  const ReferencePath path(Corner(2.0));
  // 28 m + quarter circle of radius 2 + 23 m.
  EXPECT_NEAR(path.length(), 28.0 + M_PI + 23.0, 1e-3);
  // Every point of the fillet is 2 m from the centre (28, 2).
  for (const Vec2& p : path.points()) {
    if (p.x() > 28.0 + 1e-9 && p.y() < 2.0 - 1e-9) {
      EXPECT_NEAR((p - Vec2(28, 2)).norm(), 2.0, 1e-9);
    }
  }
  EXPECT_NEAR(path.TangentAt(10.0), 0.0, 1e-12);
  EXPECT_NEAR(path.TangentAt(40.0), M_PI / 2, 1e-12);
}

TEST(ReferencePath, ProjectionNeverJumpsBackAndExtendsPastTheEnd) {
  const ReferencePath path(Corner(2.0));
  EXPECT_NEAR(path.Project(Vec2(10, 0.5), 8.0), 10.0, 1e-9);
  // Beyond the search window ahead, progress goes only as far as the window.
  EXPECT_NEAR(path.Project(Vec2(10, 0.5), 0.0, 5.0), 5.0, 1e-9);
  EXPECT_NEAR(path.Project(Vec2(5, 0.5), 10.0), 10.0, 1e-12);  // behind: stays
  const double end = path.length();
  EXPECT_NEAR(path.Project(Vec2(30, 26), end - 1.0), end + 1.0, 1e-9);
  const Vec2 beyond = path.PointAt(end + 3.0);
  EXPECT_NEAR(beyond.x(), 30.0, 1e-9);
  EXPECT_NEAR(beyond.y(), 28.0, 1e-9);
  EXPECT_NEAR(path.LateralOffset(Vec2(10, 0.5), 10.0), 0.5, 1e-12);
}

TEST(ReferencePath, WindowSamplesAtTheReferenceSpeed) {
  ReferenceSpec spec = Corner(0.0);
  spec.heading_mode = ReferenceSpec::HeadingMode::kFixed;
  spec.fixed_heading = 0.3;
  const ReferencePath path(spec);
  std::vector<controller::ReferencePoint> w(3);
  path.Window(1.0, 0.1, w);
  EXPECT_NEAR(w[0].x, 1.0 + spec.speed * 0.1, 1e-12);
  EXPECT_NEAR(w[2].x, 1.0 + 3 * spec.speed * 0.1, 1e-12);
  EXPECT_EQ(w[1].heading, 0.3);
  EXPECT_EQ(w[1].v_f, spec.speed);
}

TEST(ReferencePath, AFilletThatDoesNotFitIsRejected) {
  ReferenceSpec spec;
  spec.polyline = {Vec2(0, 0), Vec2(1, 0), Vec2(1, 5)};
  spec.fillet_radius = 2.0;
  try {
    ReferencePath path(spec);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("does not fit the corner at (1, 0)"), std::string::npos)
        << e.what();
  }
  ReferenceSpec single;
  single.polyline = {Vec2(1, 1), Vec2(1, 1)};
  EXPECT_THROW(ReferencePath{single}, std::invalid_argument);
}

}  // namespace
}  // namespace wardfleet::runs
