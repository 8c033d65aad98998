#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <numbers>
#include <random>

#include "route_check.hpp"
#include "wardfleet/map/facility.hpp"
#include "wardfleet/map/world_map.hpp"
#include "wardfleet/planner/planner.hpp"
#include "wardfleet/planner/trajectory.hpp"
#include "wardfleet/sim/isn_sensor.hpp"

namespace wardfleet::planner {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

// OMPL's seed is process-global and takes effect only before its first random number: set once.
class SeedOmplOnce : public ::testing::Environment {
 public:
  void SetUp() override { SeedOmpl(2026); }
};
const auto* const kSeedOmpl = ::testing::AddGlobalTestEnvironment(new SeedOmplOnce);

// One bed planner on the built-in ward for the whole suite: the roadmap is the expensive part,
// and sharing it is what a server does too.
class DefaultWard : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    world_ = std::make_unique<map::WorldMap>(map::DefaultFacility());
    planner_ = std::make_unique<RoutePlanner>(world_->grid(), Footprint::Bed(), PlannerSettings{},
                                              KeyPoses(map::DefaultFacility(), Footprint::Bed()));
  }
  static void TearDownTestSuite() {
    planner_.reset();
    world_.reset();
  }
  static const map::Facility& facility() { return map::DefaultFacility(); }

  static std::unique_ptr<map::WorldMap> world_;
  static std::unique_ptr<RoutePlanner> planner_;
};
std::unique_ptr<map::WorldMap> DefaultWard::world_;
std::unique_ptr<RoutePlanner> DefaultWard::planner_;

TEST_F(DefaultWard, HundredRoutesBetweenPlacesAreValidAndNearlyShortest) {
  const Footprint bed = Footprint::Bed();
  const double margin = planner_->settings().margin;
  const testing::ExactClearance exact(facility());
  const testing::InflatedShortestPath lower_bound(facility(), 0.5 * bed.width + margin);
  std::mt19937 rng(7);
  std::uniform_int_distribution<std::size_t> pick(0, facility().places.size() - 1);
  std::vector<double> ratios;
  double least_clearance = std::numeric_limits<double>::infinity();
  for (int pair = 0; pair < 100; ++pair) {
    const map::Place& from = facility().places[pick(rng)];
    const map::Place& to = facility().places[pick(rng)];
    if (&from == &to) {
      --pair;
      continue;
    }
    const Route route = planner_->Plan(from.pose, to.pose);
    ASSERT_TRUE(route.ok()) << from.name << " -> " << to.name << ": " << route.reason;
    // Valid everywhere, checked every 5 cm of footprint motion against the exact geometry.
    double clearance = std::numeric_limits<double>::infinity();
    for (const Pose2& p : Densify(route.poses, 0.05, 0.5 * std::hypot(bed.length, bed.width))) {
      clearance = std::min(clearance, exact.At(p, bed.length, bed.width));
    }
    EXPECT_GE(clearance, margin) << from.name << " -> " << to.name;
    least_clearance = std::min(least_clearance, clearance);
    const double bound = lower_bound.Length({from.pose.x, from.pose.y}, {to.pose.x, to.pose.y});
    ASSERT_TRUE(std::isfinite(bound)) << from.name << " -> " << to.name;
    ratios.push_back(route.length / bound);
    EXPECT_LE(route.length / bound, 1.25)
        << from.name << " -> " << to.name << ": " << route.length << " m, bound " << bound;
    EXPECT_NEAR(route.poses.front().x, from.pose.x, 1e-9);
    EXPECT_NEAR(route.poses.back().y, to.pose.y, 1e-9);
  }
  std::sort(ratios.begin(), ratios.end());
  const double median = ratios[ratios.size() / 2];
  EXPECT_LE(median, 1.05);
  std::printf(
      "100 routes: least exact clearance %.3f m; length / lower bound median %.3f, max %.3f\n",
      least_clearance, median, ratios.back());
  RecordProperty("median_ratio", std::to_string(median));
  RecordProperty("max_ratio", std::to_string(ratios.back()));
}

TEST_F(DefaultWard, InvalidStartAndGoalAreStatusesWithReasons) {
  const map::Place& bay = *facility().FindPlace("bay_03");
  const Pose2 in_wall{bay.pose.x, 19.025, 0.0};  // on the corridor's north wall
  const Route bad_start = planner_->Plan(in_wall, bay.pose);
  EXPECT_EQ(bad_start.status, RouteStatus::kInvalidStart);
  EXPECT_NE(bad_start.reason.find("start"), std::string::npos) << bad_start.reason;
  EXPECT_NE(bad_start.reason.find("obstacle"), std::string::npos) << bad_start.reason;
  const Route bad_goal = planner_->Plan(bay.pose, in_wall);
  EXPECT_EQ(bad_goal.status, RouteStatus::kInvalidGoal);
  EXPECT_NE(bad_goal.reason.find("goal"), std::string::npos) << bad_goal.reason;
  const Route outside = planner_->Plan(bay.pose, Pose2{500.0, 500.0, 0.0});
  EXPECT_EQ(outside.status, RouteStatus::kInvalidGoal);
  EXPECT_NE(outside.reason.find("outside the map"), std::string::npos) << outside.reason;
  EXPECT_THROW(planner_->Plan(bay.pose, Pose2{std::nan(""), 0.0, 0.0}), std::invalid_argument);
}

// A robot the controller left inside the margin (here 0.07 m from the main corridor's north wall
// face, margin 0.15 m) still gets a route: it starts with a short straight motion to the nearest
// valid pose, which touches nothing; one touching the wall does not.
TEST_F(DefaultWard, AStartInsideTheMarginIsLeftByAShortMotion) {
  const map::Place& bay = *facility().FindPlace("bay_03");
  const double face = 18.95;  // the main corridor's north wall face
  const Pose2 close{26.0, face - 0.5 - 0.07, 0.0};
  ASSERT_FALSE(planner_->Valid(close));
  const Route route = planner_->Plan(close, bay.pose);
  ASSERT_TRUE(route.ok()) << route.reason;
  EXPECT_EQ(route.poses.front().x, close.x);
  EXPECT_EQ(route.poses.front().y, close.y);
  ASSERT_GE(route.poses.size(), 3u);
  const Pose2& recovered = route.poses[1];
  EXPECT_TRUE(planner_->Valid(recovered));
  EXPECT_LE(std::hypot(recovered.x - close.x, recovered.y - close.y), 0.4);
  EXPECT_LT(recovered.y, close.y);  // away from the wall
  EXPECT_GT(route.min_clearance, 0.0);

  PlannerSettings no_recovery;
  no_recovery.start_recovery = 0.0;
  RoutePlanner strict(world_->grid(), Footprint::Bed(), no_recovery);
  EXPECT_EQ(strict.Plan(close, bay.pose).status, RouteStatus::kInvalidStart);
  PlannerSettings bad;
  bad.start_recovery = 1.5;
  EXPECT_THROW(bad.Validate(), std::invalid_argument);
}

TEST_F(DefaultWard, TheRouteBecomesTheControllersReference) {
  const Route route =
      planner_->Plan(facility().FindPlace("lift_a")->pose, facility().FindPlace("bay_10")->pose);
  ASSERT_TRUE(route.ok()) << route.reason;
  const SpeedSettings speed;
  const controller::VehicleGeometry geometry;  // the paper's bed
  const Trajectory t =
      TimeParameterise(route.poses, geometry, speed, FacilitySpeedLimit(facility(), speed));
  ASSERT_GT(t.points.size(), 10u);
  EXPECT_DOUBLE_EQ(t.sample_time, 0.1);
  // At rest at both ends, at the route's ends.
  EXPECT_DOUBLE_EQ(t.points.front().v_f, 0.0);
  EXPECT_DOUBLE_EQ(t.points.back().v_r, 0.0);
  EXPECT_NEAR(t.points.back().x, route.poses.back().x, 1e-9);
  EXPECT_NEAR(t.points.back().heading, route.poses.back().heading, 1e-9);
  double fastest = 0.0;
  for (std::size_t k = 1; k < t.points.size(); ++k) {
    const ReferencePoint& a = t.points[k - 1];
    const ReferencePoint& b = t.points[k];
    const double v = std::hypot(b.x - a.x, b.y - a.y) / t.sample_time;
    fastest = std::max(fastest, v);
    EXPECT_LE(v, speed.cruise_speed + 0.02) << "step " << k;
    // Slow zones and doors are respected (the limit at the step's midpoint, with the slack of
    // one step's acceleration).
    const double limit =
        FacilitySpeedLimit(facility(), speed)({0.5 * (a.x + b.x), 0.5 * (a.y + b.y)});
    if (std::isfinite(limit)) {
      EXPECT_LE(v, limit + speed.acceleration * t.sample_time + 0.02);
    }
    // The wheel speeds are the rigid motion's: never above the drive's limit.
    EXPECT_LE(std::max(std::abs(b.v_f), std::abs(b.v_r)), 1.4 + 1e-9);
  }
  EXPECT_GT(fastest, 0.8 * speed.cruise_speed);  // it does reach cruising speed somewhere
  // Every reference point is a pose the planner's footprint check passes (to within the grid's
  // interpolation: the time parameterisation only resamples the validated motions).
  for (const ReferencePoint& r : t.points) {
    EXPECT_GE(world_->grid().FootprintClearance({r.x, r.y, r.heading}, 2.6, 1.0), 0.14);
  }
}

// A bed 3.5 cm beside its bay, sent to it: a route of one short crab step that begins with a
// steering stop. Its reference takes seconds (it took 35 000 s: the step had no speed at either
// end, and its time was its length over 1e-6 m/s).
TEST(Trajectory, AShortStepBetweenRestsTakesSecondsNotHours) {
  const controller::VehicleGeometry bed;
  const SpeedSettings speed;
  const double half = 0.5 * std::numbers::pi;
  const Trajectory t =
      TimeParameterise({{11.6103, 22.7349, half}, {11.61, 22.7, half}}, bed, speed);
  ASSERT_FALSE(t.points.empty());
  EXPECT_LT(t.duration(), speed.steering_stop_dwell + 5.0);
  EXPECT_NEAR(t.points.back().x, 11.61, 1e-9);
  EXPECT_NEAR(t.points.back().y, 22.7, 1e-9);
  // It moves monotonically from start to end, never faster than the speed limit allows.
  double last = 0.0;
  for (const ReferencePoint& r : t.points) {
    const double along = std::hypot(r.x - 11.6103, r.y - 22.7349);
    EXPECT_GE(along, last - 1e-9);
    last = along;
    EXPECT_LE(std::abs(r.v_f), speed.cruise_speed + 1e-9);
  }
}

// A corner from driving ahead into a crab (east 3 m, then 1.6 m south with the heading kept, as
// into a parking alcove): the reference rests at the corner for steering_stop_dwell, so that the
// wheels can be steered there at rest; a gentle curve and a turn in place get no such stop.
TEST(Trajectory, RestsWhereTheWheelsMustReSteerForACrab) {
  const controller::VehicleGeometry bed;
  const SpeedSettings speed;
  const auto rests_inside = [&](const Trajectory& t) {
    int rest = 0;
    for (std::size_t k = 1; k + 1 < t.points.size(); ++k) {
      const ReferencePoint& r = t.points[k];
      if (std::abs(r.v_f) < 1e-9 && std::abs(r.v_r) < 1e-9) ++rest;
    }
    return rest;
  };
  const Trajectory crab = TimeParameterise({{0, 0, 0}, {3, 0, 0}, {3, -1.6, 0}}, bed, speed);
  // Resting at the corner for 1 s: about 10 samples there, all at (3, 0).
  const int rest = rests_inside(crab);
  EXPECT_GE(rest, 9);
  EXPECT_LE(rest, 12);
  for (std::size_t k = 1; k + 1 < crab.points.size(); ++k) {
    const ReferencePoint& r = crab.points[k];
    if (std::abs(r.v_f) < 1e-9 && std::abs(r.v_r) < 1e-9) {
      EXPECT_NEAR(r.x, 3.0, 1e-9);
      EXPECT_NEAR(r.y, 0.0, 1e-9);
    }
  }
  SpeedSettings off = speed;
  off.steering_stop_angle = 0.0;
  EXPECT_EQ(rests_inside(TimeParameterise({{0, 0, 0}, {3, 0, 0}, {3, -1.6, 0}}, bed, off)), 0);
  // A quarter circle of 3 m radius, head first: the C.G. moves straight ahead in the body.
  std::vector<Pose2> curve;
  for (int i = 0; i <= 30; ++i) {
    const double a = 0.5 * std::numbers::pi * i / 30;
    curve.push_back({3.0 * std::sin(a), 3.0 - 3.0 * std::cos(a), a});
  }
  EXPECT_EQ(rests_inside(TimeParameterise(curve, bed, speed)), 0);
  // A turn in place, then ahead: the turn is TurnInPlace's, not a stop.
  EXPECT_EQ(rests_inside(TimeParameterise(
                {{0, 0, 0}, {0, 0, 2.7}, {-3.0 * std::cos(0.44), 3.0 * std::sin(0.44), 2.7}}, bed,
                speed)),
            0);
  off.steering_stop_window = 0.0;
  EXPECT_THROW(TimeParameterise(curve, bed, off), std::invalid_argument);
}

// A server plans all day: the milestones a query adds (its corridor path, turning on the spot at
// its ends) are reused by the next query that goes the same way, so the roadmap stops growing.
TEST_F(DefaultWard, RepeatingARouteDoesNotGrowTheRoadmap) {
  const Pose2 from = facility().FindPlace("bay_07")->pose;
  const Pose2 to = facility().FindPlace("clean_pickup_02")->pose;
  ASSERT_TRUE(planner_->Plan(from, to).ok());
  const std::size_t after_first = planner_->RoadmapMilestones();
  const Route again = planner_->Plan(from, to);
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(planner_->RoadmapMilestones(), after_first);
}

TEST_F(DefaultWard, TheFollowerWindowNeverJumpsBack) {
  const Route route =
      planner_->Plan(facility().FindPlace("bay_02")->pose, facility().FindPlace("bay_04")->pose);
  ASSERT_TRUE(route.ok()) << route.reason;
  RouteFollower follower(TimeParameterise(route.poses, {}, {}), 1.39);
  const auto& pts = follower.trajectory().points;
  std::size_t last = 0;
  for (std::size_t k = 0; k < pts.size(); k += 7) {
    const std::vector<ReferencePoint> window =
        follower.Window({pts[k].x, pts[k].y, pts[k].heading}, 20);
    ASSERT_EQ(window.size(), 20u);
    EXPECT_GE(follower.progress(), last);
    last = follower.progress();
    EXPECT_LE(std::abs(static_cast<long>(follower.progress()) - static_cast<long>(k)), 2) << k;
  }
  // A robot seen back at the start does not drag the progress back.
  const std::size_t before = follower.progress();
  follower.Window({pts.front().x, pts.front().y, pts.front().heading}, 20);
  EXPECT_GE(follower.progress(), before);
  // Far from the route: strayed.
  EXPECT_EQ(follower.NeedsReplan({pts[before].x + 3.0, pts[before].y, 0.0}, *planner_,
                                 world_->grid(), 1.0),
            RouteFollower::Replan::kStrayed);
}

TEST(Planner, NoRouteWhenNothingWideEnoughConnects) {
  // Two rooms side by side with no door between them.
  map::Facility f;
  f.outline = {{0, 0}, {12, 0}, {12, 6}, {0, 6}};
  f.walls.push_back({"outer", {{0.1, 0.1}, {11.9, 0.1}, {11.9, 5.9}, {0.1, 5.9}, {0.1, 0.1}}, 0.2});
  f.walls.push_back({"middle", {{6, 0.1}, {6, 5.9}}, 0.15});
  map::WorldMap world(f);
  RoutePlanner planner(world.grid(), Footprint::Bed(), PlannerSettings{},
                       KeyPoses(f, Footprint::Bed()));
  const Route route = planner.Plan({3, 3, 0}, {9, 3, 0});
  EXPECT_EQ(route.status, RouteStatus::kNoRoute);
  EXPECT_NE(route.reason.find("1.30 m wide"), std::string::npos) << route.reason;
}

// A bed room's 1.6 m door off a corridor just wide enough for a bed to turn into it: the bed turns
// through the door with its end swinging round the jamb line. Before the roadmap held such poses
// (KeyPoses: pivots a quarter metre either side of the door's middle, where the corridor is no
// deeper than the bed's length and half a metre) the 2.4 m and 2.5 m corridors had no route in
// from the corridor's west end, nor from its east end, nor out again.
TEST(Planner, ABedTurnsThroughADoorOffACorridorJustWideEnoughFromEitherEnd) {
  for (const double w : {2.4, 2.5, 2.6, 2.8}) {
    char label[32];
    std::snprintf(label, sizeof label, "corridor %.1f m", w);
    SCOPED_TRACE(label);
    const double h = w + 6.3;  // the room, 6 m deep, above the corridor
    map::Facility f;
    f.outline = {{-0.3, -0.3}, {20.3, -0.3}, {20.3, h + 0.3}, {-0.3, h + 0.3}};
    f.walls.push_back(
        {"outer",
         {{-0.15, -0.15}, {20.15, -0.15}, {20.15, h + 0.15}, {-0.15, h + 0.15}, {-0.15, -0.15}},
         0.3});
    f.walls.push_back({"room",
                       {{7.5, w + 0.075},
                        {12.5, w + 0.075},
                        {12.5, h - 0.075},
                        {7.5, h - 0.075},
                        {7.5, w + 0.075}},
                       0.15});
    f.doors.push_back({"room_door", {10.0, w + 0.075}, 1.6, true});
    f.fixtures.push_back({"block_west", {{0, w}, {7.425, w}, {7.425, h}, {0, h}}});
    f.fixtures.push_back({"block_east", {{12.575, w}, {20, w}, {20, h}, {12.575, h}}});
    const map::WorldMap world(f);
    RoutePlanner planner(world.grid(), Footprint::Bed(), PlannerSettings{},
                         KeyPoses(f, Footprint::Bed()));
    const Pose2 bay{10.0, w + 3.7, 90.0 * kDeg};
    for (const Pose2& end : {Pose2{2.0, 0.5 * w, 0.0}, Pose2{18.0, 0.5 * w, 180.0 * kDeg}}) {
      EXPECT_TRUE(planner.Plan(end, bay).ok()) << "in from x = " << end.x;
      EXPECT_TRUE(planner.Plan(bay, end).ok()) << "out to x = " << end.x;
    }
  }
}

TEST(Planner, TimeoutWhenOnlyTheWidthFitsAndTheLengthCannotTurn) {
  // An L-shaped corridor 1.5 m wide: a 1.0 m wide bed fits along each leg, but a 2.6 m bed cannot
  // turn the corner. The planner gives up after its iterations and says why.
  map::Facility f;
  f.outline = {{0, 0}, {12, 0}, {12, 12}, {0, 12}};
  f.walls.push_back(
      {"outer", {{0.1, 0.1}, {11.9, 0.1}, {11.9, 11.9}, {0.1, 11.9}, {0.1, 0.1}}, 0.2});
  f.walls.push_back({"inner", {{1.85, 11.9}, {1.85, 1.85}, {11.9, 1.85}}, 0.2});
  map::WorldMap world(f);
  PlannerSettings settings;
  settings.max_iterations = 200;
  RoutePlanner planner(world.grid(), Footprint::Bed(), settings, KeyPoses(f, Footprint::Bed()));
  const Route route = planner.Plan({1.0, 9.0, -90 * kDeg}, {9.0, 1.0, 0.0});
  EXPECT_EQ(route.status, RouteStatus::kTimeout);
  EXPECT_EQ(route.iterations, 200);
  EXPECT_NE(route.reason.find("too tight for its length"), std::string::npos) << route.reason;
  // A cart turns it.
  RoutePlanner carts(world.grid(), Footprint::Cart(), PlannerSettings{},
                     KeyPoses(f, Footprint::Cart()));
  EXPECT_TRUE(carts.Plan({1.0, 9.0, -90 * kDeg}, {9.0, 1.0, 0.0}).ok());
}

TEST(Planner, SettingsAreValidated) {
  PlannerSettings s;
  s.margin = -0.1;
  EXPECT_THROW(s.Validate(), std::invalid_argument);
  s = {};
  s.search_weight = 0.5;
  EXPECT_THROW(s.Validate(), std::invalid_argument);
  s = {};
  s.max_iterations = 0;
  EXPECT_THROW(s.Validate(), std::invalid_argument);
  SpeedSettings v;
  v.cruise_speed = std::nan("");
  EXPECT_THROW(v.Validate(), std::invalid_argument);
}

// The parked bed of the issue: seen by the ceiling sensors, it blocks the side corridor; the next
// route goes round by the main corridor; once it is gone and seen gone, the direct route is back.
TEST(Planner, AParkedBedSeenByTheIsnsBlocksItsCorridorUntilItIsGone) {
  const map::Facility& f = map::DefaultFacility();
  map::WorldMap world(f);
  RoutePlanner planner(world.grid(), Footprint::Bed(), PlannerSettings{},
                       KeyPoses(f, Footprint::Bed()));
  std::vector<sim::IsnSensor> sensors;
  for (std::size_t i = 0; i < f.isns.size(); ++i)
    sensors.emplace_back(f, f.isns[i], sim::IsnSensorSettings{}, 100 + i);
  const auto cycles = [&](double t0, int n, std::span<const sim::BoxObject> scene) {
    for (int k = 0; k < n; ++k) {
      for (sim::IsnSensor& s : sensors) world.Integrate(s.Capture(t0 + 0.5 * k, scene));
    }
  };
  const Pose2 from = f.FindPlace("bay_12")->pose;
  const Pose2 to = f.FindPlace("bay_15")->pose;
  cycles(0.0, 3, {});
  const Route direct = planner.Plan(from, to);
  ASSERT_TRUE(direct.ok()) << direct.reason;

  // A bed parked in the middle of the side corridor between the two rooms: 0.7 m either side.
  const sim::BoxObject parked = sim::BoxObject::Bed({24.5, 7.25, 0.0});
  cycles(2.0, 6, std::span(&parked, 1));
  ASSERT_FALSE(planner.Valid({24.5, 7.25, 0.0}));
  const Route around = planner.Plan(from, to);
  ASSERT_TRUE(around.ok()) << around.reason;
  EXPECT_GT(around.length, direct.length + 10.0);  // by the lobby and the main corridor
  for (const Pose2& p : Densify(around.poses, 0.05, 1.39)) {
    ASSERT_FALSE(std::abs(p.x - 24.5) < 2.5 && std::abs(p.y - 7.25) < 1.2)
        << "the route passes the parked bed at (" << p.x << ", " << p.y << ")";
  }
  // The direct route's follower notices.
  RouteFollower follower(TimeParameterise(direct.poses, {}, {}), 1.39);
  follower.Window(from, 20);
  EXPECT_EQ(follower.NeedsReplan(from, planner, world.grid(), 1.0),
            RouteFollower::Replan::kBlocked);

  // Moved away, and seen gone.
  cycles(6.0, 10, {});
  EXPECT_TRUE(planner.Valid({24.5, 7.25, 0.0}));
  const Route again = planner.Plan(from, to);
  ASSERT_TRUE(again.ok()) << again.reason;
  EXPECT_NEAR(again.length, direct.length, 0.05 * direct.length);
}

}  // namespace
}  // namespace wardfleet::planner
