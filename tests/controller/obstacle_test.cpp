// Obstacle prediction: CVTR, and along a given path (another robot's plan).

#include <gtest/gtest.h>

#include <cmath>

#include "wardfleet/controller/obstacle.hpp"

namespace wardfleet::controller {
namespace {

TEST(ObstaclePrediction, CvtrStraightAndTurning) {
  const Obstacle straight = Obstacle::Box(1, Pose2{0, 0, 0}, 1, 1, Vec2(1.0, 0.5));
  const Pose2 p = PredictPose(straight, 2.0);
  EXPECT_NEAR(p.x, 2.0, 1e-12);
  EXPECT_NEAR(p.y, 1.0, 1e-12);
  // A quarter circle of radius 1 at 1 m/s.
  const Obstacle turning = Obstacle::Box(2, Pose2{0, 0, 0}, 1, 1, Vec2(1.0, 0.0), 1.0);
  const Pose2 q = PredictPose(turning, M_PI / 2);
  EXPECT_NEAR(q.x, 1.0, 1e-9);
  EXPECT_NEAR(q.y, 1.0, 1e-9);
  EXPECT_NEAR(q.heading, M_PI / 2, 1e-12);
}

TEST(ObstaclePrediction, FollowsItsPathThenItsLastInterval) {
  Obstacle o = Obstacle::Box(3, Pose2{0, 0, 0}, 2.6, 1.0, Vec2(5.0, 0.0));  // velocity ignored
  o.path_dt = 0.1;
  o.path = {Pose2{0.1, 0.0, 0.0}, Pose2{0.2, 0.1, 0.1}, Pose2{0.3, 0.2, 0.2}};
  EXPECT_NEAR(PredictPose(o, 0.05).x, 0.05, 1e-12);  // between now and the first sample
  const Pose2 mid = PredictPose(o, 0.15);
  EXPECT_NEAR(mid.x, 0.15, 1e-12);
  EXPECT_NEAR(mid.y, 0.05, 1e-12);
  EXPECT_NEAR(mid.heading, 0.05, 1e-12);
  EXPECT_NEAR(PredictVelocity(o, 0.15).y(), 1.0, 1e-9);
  // Past the end: the last interval's velocity (1, 1) m/s and turn rate 1 rad/s carry on.
  const Pose2 beyond = PredictPose(o, 0.3 + 1e-6);
  EXPECT_NEAR(beyond.x, 0.3, 1e-5);
  EXPECT_NEAR(beyond.heading, 0.2, 1e-5);
  const Pose2 later = PredictPose(o, 0.4);
  EXPECT_GT(later.x, 0.3);
  EXPECT_NEAR(later.heading, 0.3, 1e-9);
}

}  // namespace
}  // namespace wardfleet::controller
