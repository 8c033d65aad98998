// The server's stuck watch (server/src/stuck_watch.cpp): who is stuck, who makes way, where to,
// and when it goes on.

#include "wardfleet/server/stuck_watch.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace wardfleet::server {
namespace {

// An empty floor, or one whose walls stop any straight move longer than `longest` (m): the
// callback sees the swept footprint's length (the robot's + the move).
StuckWatch::AreaClear Floor(double longest = 1e9) {
  return [longest](const Pose2&, double length, double) { return length <= longest; };
}

WatchedRobot Bed(const char* id, double x, double heading) {
  WatchedRobot r;
  r.id = id;
  r.kind = fleet::RobotKind::kBed;
  r.length = 2.6;
  r.width = 1.0;
  r.pose = {x, 17.45, heading};
  r.on_its_way = r.movable = true;
  return r;
}

WatchedRobot Cart(const char* id, double x, double heading) {
  WatchedRobot r = Bed(id, x, heading);
  r.kind = fleet::RobotKind::kCart;
  r.length = 1.2;
  r.width = 0.7;
  return r;
}

// Runs the watch every 0.1 s from t0 to t1 with the robots as they are; returns every action.
std::vector<StuckAction> Watch(StuckWatch& w, double t0, double t1,
                               const std::vector<WatchedRobot>& robots,
                               const StuckWatch::AreaClear& clear = Floor()) {
  std::vector<StuckAction> all;
  for (int k = 0; t0 + 0.1 * k <= t1 + 1e-9; ++k) {
    for (const StuckAction& a : w.Update(t0 + 0.1 * k, robots, clear)) all.push_back(a);
  }
  return all;
}

TEST(StuckWatch, ARobotThatMakesNoProgressFor20sWithNoOneNearIsRoutedAgain) {
  StuckWatch w;
  std::vector<WatchedRobot> robots = {Cart("cart_1", 20.0, 0.0)};
  EXPECT_TRUE(Watch(w, 0.0, 19.9, robots).empty());
  const std::vector<StuckAction> a = Watch(w, 20.0, 20.0, robots);
  ASSERT_EQ(a.size(), 1u);
  EXPECT_EQ(a[0].kind, StuckAction::Kind::kReplan);
  EXPECT_EQ(a[0].robot, "cart_1");
  EXPECT_TRUE(a[0].other.empty());
  EXPECT_EQ(w.times_stuck("cart_1"), 1);
  // 20 s more: again.
  EXPECT_EQ(Watch(w, 20.1, 40.05, robots).size(), 1u);
}

TEST(StuckWatch, ProgressTurnsAndRobotsNotOnTheirWayAreNotStuck) {
  StuckWatch w;
  std::vector<WatchedRobot> robots = {Cart("creeping", 20.0, 0.0), Cart("turning", 30.0, 0.0),
                                      Cart("arrived", 40.0, 0.0)};
  robots[2].on_its_way = false;
  robots[2].arrived = true;
  for (int i = 0; i <= 600; ++i) {  // 60 s
    const double t = 0.1 * i;
    robots[0].pose.x = 20.0 + 0.02 * t;       // 0.4 m every 20 s
    robots[1].pose.heading = 0.02 * t;        // 0.4 rad every 20 s
    EXPECT_TRUE(w.Update(t, robots, Floor()).empty()) << t;
  }
}

// A bed and a cart face to face, 3 m apart, neither moving: the cart makes way, 2 m straight back
// along its own axis (away from the bed), then goes on once the bed has moved 1 m.
TEST(StuckWatch, TheCartMakesWayForTheBedStraightBackAndGoesOnWhenTheBedHasMoved) {
  StuckWatch w;
  std::vector<WatchedRobot> robots = {Bed("bed_1", 20.0, 0.0), Cart("cart_1", 23.0, M_PI)};
  const std::vector<StuckAction> a = Watch(w, 0.0, 20.0, robots);
  ASSERT_EQ(a.size(), 1u);  // one action for the pair: the bed's check comes first and sends the cart
  EXPECT_EQ(a[0].kind, StuckAction::Kind::kMakeWay);
  EXPECT_EQ(a[0].robot, "cart_1");
  EXPECT_EQ(a[0].stuck, "bed_1");
  EXPECT_EQ(a[0].other, "bed_1");
  EXPECT_NEAR(a[0].to.x, 25.0, 1e-9);  // facing west, it backs east, away from the bed
  EXPECT_NEAR(a[0].to.y, 17.45, 1e-9);
  EXPECT_NEAR(a[0].to.heading, M_PI, 1e-12);
  EXPECT_TRUE(w.making_way("cart_1"));
  // It moves there; while the bed has not moved it waits.
  robots[1].pose = a[0].to;
  robots[1].on_its_way = false;
  robots[1].arrived = true;
  EXPECT_TRUE(Watch(w, 20.1, 25.0, robots).empty());
  robots[0].pose.x = 21.1;  // the bed drives on
  const std::vector<StuckAction> b = Watch(w, 25.1, 25.1, robots);
  ASSERT_EQ(b.size(), 1u);
  EXPECT_EQ(b[0].kind, StuckAction::Kind::kResume);
  EXPECT_EQ(b[0].robot, "cart_1");
  EXPECT_EQ(b[0].other, "bed_1");
  EXPECT_FALSE(w.making_way("cart_1"));
}

TEST(StuckWatch, ItGoesOnAfterMakeWayWaitIfTheOtherNeverMoves) {
  StuckWatch w;
  std::vector<WatchedRobot> robots = {Bed("bed_1", 20.0, 0.0), Cart("cart_1", 23.0, M_PI)};
  ASSERT_EQ(Watch(w, 0.0, 20.0, robots).size(), 1u);
  robots[1].on_its_way = false;
  robots[1].arrived = true;
  robots[0].on_its_way = false;  // (the bed, held for some other reason, is not stuck again)
  EXPECT_TRUE(Watch(w, 20.1, 39.9, robots).empty());
  const std::vector<StuckAction> a = Watch(w, 40.0, 40.0, robots);
  ASSERT_EQ(a.size(), 1u);
  EXPECT_EQ(a[0].kind, StuckAction::Kind::kResume);
}

// Walls that allow at most a 1.2 m move for the cart (its 1.2 m + 1.2 m swept): it makes way by 1 m,
// not 2 or 1.5. Two carts: the later id makes way.
TEST(StuckWatch, AShorterMoveWhereTheWallsAllowNoLongerOneAndTheLaterIdOfTwoCarts) {
  StuckWatch w;
  std::vector<WatchedRobot> robots = {Cart("cart_2", 20.0, 0.0), Cart("cart_1", 22.0, M_PI)};
  const std::vector<StuckAction> a = Watch(w, 0.0, 20.0, robots, Floor(2.4));
  ASSERT_EQ(a.size(), 1u);
  EXPECT_EQ(a[0].kind, StuckAction::Kind::kMakeWay);
  EXPECT_EQ(a[0].robot, "cart_2");
  EXPECT_NEAR(a[0].to.x, 19.0, 1e-9);  // facing east, it backs west by 1 m
}

// The cart cannot move (not the server's, or no clear move): the bed makes way instead; neither
// can: the stuck one is routed again, naming what it waits for.
TEST(StuckWatch, TheOtherMakesWayWhenTheFirstCannotElseARouteAgain) {
  {
    StuckWatch w;
    std::vector<WatchedRobot> robots = {Bed("bed_1", 20.0, 0.0), Cart("cart_1", 24.0, M_PI)};
    robots[1].movable = false;  // e.g. the job manager's
    robots[1].on_its_way = false;
    const std::vector<StuckAction> a = Watch(w, 0.0, 20.0, robots);
    ASSERT_EQ(a.size(), 1u);
    EXPECT_EQ(a[0].kind, StuckAction::Kind::kMakeWay);
    EXPECT_EQ(a[0].robot, "bed_1");
    EXPECT_EQ(a[0].other, "cart_1");
    EXPECT_NEAR(a[0].to.x, 18.0, 1e-9);
  }
  {
    StuckWatch w;
    std::vector<WatchedRobot> robots = {Bed("bed_1", 20.0, 0.0), Cart("cart_1", 24.0, M_PI)};
    const std::vector<StuckAction> a = Watch(w, 0.0, 20.0, robots, Floor(0.0));
    ASSERT_EQ(a.size(), 2u);  // each of the two, stuck, is routed again
    for (const StuckAction& x : a) {
      EXPECT_EQ(x.kind, StuckAction::Kind::kReplan);
      EXPECT_FALSE(x.other.empty());
    }
  }
}

// A third robot standing behind the cart: the cart's move would sweep within 0.3 m of it; the
// move is shortened until it does not.
TEST(StuckWatch, AMoveKeepsClearOfTheOtherRobots) {
  StuckWatch w;
  std::vector<WatchedRobot> robots = {Bed("bed_1", 20.0, 0.0), Cart("cart_1", 23.0, M_PI),
                                      Cart("cart_3", 26.6, 0.0)};
  robots[2].on_its_way = false;
  const std::vector<StuckAction> a = Watch(w, 0.0, 20.0, robots);
  ASSERT_EQ(a.size(), 1u);
  EXPECT_EQ(a[0].robot, "cart_1");
  // cart_3's west end at 26.0; the cart's east end after a move of d is 23.6 + d: d = 1 keeps 1.4,
  // 1.5 keeps 0.9, 2 keeps 0.4 (all > 0.3): 2 m.
  EXPECT_NEAR(a[0].to.x, 25.0, 1e-9);
  StuckWatch w2;
  robots[2].pose.x = 26.1;  // west end at 25.5: 2 m overlaps it, 1.5 keeps 0.4
  const std::vector<StuckAction> b = Watch(w2, 0.0, 20.0, robots);
  ASSERT_EQ(b.size(), 1u);
  EXPECT_NEAR(b[0].to.x, 24.5, 1e-9);
}

TEST(StuckWatch, InvalidSettingsAreNamed) {
  StuckWatchSettings s;
  s.stuck_time = 0.0;
  try {
    StuckWatch w(s);
    FAIL() << "accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "StuckWatchSettings.stuck_time = 0 is out of range: expected > 0 s");
  }
}

}  // namespace
}  // namespace wardfleet::server
