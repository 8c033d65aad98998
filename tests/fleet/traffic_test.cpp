// The traffic rules (fleet/traffic.hpp) and the deadlock resolution (fleet/deadlock.hpp) through
// their interfaces alone, with a fleet of their own (FleetOps) instead of the job manager: what
// they ask of the lifecycle and what they do to it is all in these calls, so a replacement behind
// either interface can be tested the same way.

#include "wardfleet/fleet/traffic.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "wardfleet/fleet/deadlock.hpp"
#include "wardfleet/fleet/fleet_ops.hpp"
#include "wardfleet/map/facility.hpp"

namespace wardfleet::fleet {
namespace {

using controller::Pose2;

// Two halls joined by a lane 2 m wide (x 10 to 20): two beds cannot pass in it.
constexpr const char* kLane = R"(name: lane
outline: [[0, 0], [40, 0], [40, 12], [0, 12]]
walls:
  - {points: [[10, 0], [10, 5], [20, 5], [20, 0]]}
  - {points: [[10, 12], [10, 7], [20, 7], [20, 12]]}
zones:
  - {name: lane, polygon: [[10, 5], [20, 5], [20, 7], [10, 7]]}
places:
  - {name: west, kind: parking, pose: {x: 3, y: 6, heading_deg: 180}}
  - {name: east, kind: parking, pose: {x: 37, y: 6, heading_deg: 0}}
)";

// The lifecycle's side, recorded: every call the parts make, and robots the test places.
class RecordingFleet : public FleetOps {
 public:
  explicit RecordingFleet(const std::string& yaml = kLane)
      : facility_(map::ParseFacility(yaml, "lane.yaml")), solid_(facility_) {}

  ManagedRobot& AddBed(const std::string& id, const Pose2& pose) {
    ManagedRobot r;
    r.id = id;
    r.length = 2.0;
    r.width = 1.0;
    r.pose = pose;
    return robots_.emplace(id, std::move(r)).first->second;
  }
  // Sends a robot to `place` along a straight route from where it stands, as the lifecycle's
  // SendRobot does: a new task, then the route taken up by the traffic rules.
  void SendAlong(const std::string& id, const std::string& place, Time now) {
    ManagedRobot& r = robots_.at(id);
    r.state = mode::Working{};
    r.task = task::Going{Leg::kGoTo, place};
    FollowRoute(id, {r.pose, map::RequirePlace(facility_, place).pose}, now);
  }
  ManagedRobot& robot(const std::string& id) { return robots_.at(id); }

  Traffic* traffic = nullptr;
  DeadlockResolution* deadlock = nullptr;          ///< told of new legs and fresh starts, when set
  std::map<std::string, Activity> activity;        ///< what the coordinator says each robot does
  std::map<std::string, std::string> place_taker;  ///< robot -> the robot that takes its place
  std::map<std::string, std::string> standing_at;  ///< robot -> the place it stands at
  std::vector<std::pair<std::string, Pose2>> drives;
  std::vector<std::string> stops, replans;
  std::vector<std::pair<std::string, Pose2>> straight_moves;
  std::vector<FleetEvent> events;
  std::map<std::string, double> job_weights;  ///< the open jobs

  const map::Facility& facility() const override { return facility_; }
  const map::ExactClearance& solid() const override { return solid_; }
  // The planner's margin (planner::PlannerSettings::margin), on the exact walls; and where set,
  // what a test says the planner accepts.
  bool CanStandAt(const std::string& id, const Pose2& pose) const override {
    const ManagedRobot& r = robots_.at(id);
    if (planner_accepts && !planner_accepts(pose)) return false;
    return solid_.At(pose, r.length, r.width) >= planner::PlannerSettings{}.margin;
  }
  std::function<bool(const Pose2&)> planner_accepts;
  const std::map<std::string, ManagedRobot>& robots() const override { return robots_; }
  std::optional<RobotView> View(const std::string& id) const override {
    const auto it = activity.find(id);
    if (it == activity.end()) return std::nullopt;
    RobotView view;
    view.activity = it->second;
    return view;
  }
  std::optional<double> OpenJobWeight(const std::string& job) const override {
    const auto it = job_weights.find(job);
    return it == job_weights.end() ? std::nullopt : std::optional<double>(it->second);
  }
  double Rank(const ManagedRobot&, Time now) const override { return Seconds(now); }
  const map::Place* StandingAt(const ManagedRobot& r) const override {
    const auto it = standing_at.find(r.id);
    return it == standing_at.end() ? nullptr : facility_.FindPlace(it->second);
  }
  const ManagedRobot* PlaceTakenBy(const ManagedRobot& r, const std::string&) const override {
    const auto it = place_taker.find(r.id);
    return it == place_taker.end() ? nullptr : &robots_.at(it->second);
  }
  // As JobManager::ClaimedByOthers: another robot's destination, or a place one stands at.
  bool ClaimedByOthers(const std::string& id, const map::Place& place) const override {
    for (const auto& [oid, o] : robots_) {
      if (oid == id) continue;
      if (o.destination() == place.name ||
          std::hypot(o.pose.x - place.pose.x, o.pose.y - place.pose.y) < 1.0) {
        return true;
      }
    }
    return false;
  }
  Pose2 GoalAt(const ManagedRobot&, const std::string& place) const override {
    return map::RequirePlace(facility_, place).pose;
  }
  bool jobs_held() const override { return false; }
  void Send(const std::string& id, Leg leg, const std::string& place, Time now) override {
    if (deadlock != nullptr) deadlock->NewLeg(robots_.at(id), leg, now);
    SendAlong(id, place, now);
  }
  void Free(const std::string&, Time) override {}
  void Replan(const std::string& id, Time) override { replans.push_back(id); }
  // As the lifecycle's: a back-off by a straight move, then back to its errand.
  void MoveStraight(const std::string& id, const Pose2& to, const std::string& for_id,
                    const Pose2& for_pose, Time now) override {
    ManagedRobot& r = robots_.at(id);
    straight_moves.emplace_back(id, to);
    r.task = task::BackingOff{"", false, StraightMove{to, for_id, for_pose, std::nullopt},
                              r.errand_after_back_off()};
    if (deadlock != nullptr) deadlock->ProgressFrom(r, now);
  }
  void StepAsideAndComeBack(const std::string&, const Pose2&, const std::string&, const Pose2&,
                            Time) override {}
  void StayAt(const std::string&, const std::string&, Time) override {}
  planner::Route Drive(const std::string& id, const Pose2& goal, const std::string&) override {
    drives.emplace_back(id, goal);
    planner::Route route;
    route.status = planner::RouteStatus::kOk;
    route.poses = {robots_.at(id).pose, goal};
    return route;
  }
  void DriveOut(const std::string&, const std::string&) override {}
  void Stop(const std::string& id) override { stops.push_back(id); }
  void FollowRoute(const std::string& id, const std::vector<Pose2>& poses, Time now) override {
    ManagedRobot& r = robots_.at(id);
    r.route = poses;
    r.route_s.assign(poses.size(), 0.0);
    for (std::size_t i = 1; i < poses.size(); ++i) {
      r.route_s[i] =
          r.route_s[i - 1] + std::hypot(poses[i].x - poses[i - 1].x, poses[i].y - poses[i - 1].y);
    }
    r.route_index = 0;
    r.route_progress = 0.0;
    traffic->Follow(r, now);
  }
  void ProgressFrom(const std::string& id, Time now) override {
    if (deadlock != nullptr) deadlock->ProgressFrom(robots_.at(id), now);
  }
  void Event(Time now, const std::string& robot, const std::string& job, EventWhat what) override {
    events.push_back(FleetEvent{now, robot, job, std::move(what)});
  }

  template <typename Kind>
  const FleetEvent* First(const std::string& robot) const {
    for (const FleetEvent& e : events) {
      if (e.robot_id == robot && std::holds_alternative<Kind>(e.what)) return &e;
    }
    return nullptr;
  }
  template <typename Kind>
  int Count(const std::string& robot) const {
    int n = 0;
    for (const FleetEvent& e : events) {
      n += e.robot_id == robot && std::holds_alternative<Kind>(e.what) ? 1 : 0;
    }
    return n;
  }

 private:
  map::Facility facility_;
  map::ExactClearance solid_;
  std::map<std::string, ManagedRobot> robots_;
};

class SectionTrafficTest : public ::testing::Test {
 protected:
  SectionTrafficTest() {
    SectionSettings whole;
    whole.segment_length = 0.0;
    traffic_ = std::make_unique<SectionTraffic>(fleet_, NarrowSections(fleet_.facility(), whole),
                                                whole, SectionUseSettings{});
    fleet_.traffic = traffic_.get();
  }
  void Add(const std::string& id, const Pose2& pose) { traffic_->Add(fleet_.AddBed(id, pose)); }
  std::vector<std::string> Holders() const { return traffic_->reservations().Holders("lane"); }

  RecordingFleet fleet_;
  std::unique_ptr<SectionTraffic> traffic_;
};

TEST_F(SectionTrafficTest, TheLaneIsANarrowSection) {
  ASSERT_EQ(traffic_->reservations().sections().size(), 1u);
  EXPECT_EQ(traffic_->reservations().sections()[0].name, "lane");
}

TEST_F(SectionTrafficTest, ARobotRefusedTheLaneWaitsBeforeItAndIsSentOnOnceTheHolderHasLeft) {
  Add("a", {12.0, 6.0, 0.0});   // inside the lane, going east
  Add("b", {27.0, 6.0, M_PI});  // east of it, 7 m from its mouth, going west
  fleet_.SendAlong("a", "east", TimeAt(0.0));
  EXPECT_EQ(Holders(), std::vector<std::string>{"a"});
  EXPECT_EQ(fleet_.Count<event::Reserves>("a"), 1);
  EXPECT_LT(traffic_->WaitRank("a"), -1e100) << "inside: ahead of every waiting robot";

  fleet_.SendAlong("b", "west", TimeAt(0.0));
  EXPECT_TRUE(traffic_->Waiting("b"));
  EXPECT_EQ(traffic_->KeptOutBy("b"), "a");
  EXPECT_TRUE(traffic_->WaitsFor("b", "a"));
  EXPECT_EQ(traffic_->NextArea("b"), "lane");
  EXPECT_EQ(fleet_.Count<event::WaitsForSection>("b"), 1);
  // Its wait pose: on its route, its front clear of the lane's mouth (1.5 m longer than the lane)
  // by 0.1 m, half its length (1 m) behind that.
  ASSERT_EQ(fleet_.drives.size(), 1u);
  EXPECT_EQ(fleet_.drives[0].first, "b");
  EXPECT_GE(fleet_.drives[0].second.x, 20.0 + 1.5 + 0.1 + 1.0 - 1e-9);
  EXPECT_LT(fleet_.drives[0].second.x, 27.0);
  EXPECT_TRUE(traffic_->MayLeaveRoute("a")) << "not seen inside yet";
  traffic_->Advance(fleet_.robot("a"), /*on_leg=*/true, TimeAt(0.5));
  EXPECT_FALSE(traffic_->MayLeaveRoute("a")) << "inside the lane it holds";

  // a drives through and out of the lane; b has come to its wait pose.
  ManagedRobot& a = fleet_.robot("a");
  a.pose = {23.0, 4.0, 0.0};  // beside b's way, out of the lane
  a.route_progress = 11.0;
  fleet_.robot("b").pose = {fleet_.drives[0].second.x, 6.0, M_PI};
  traffic_->Observe(TimeAt(1.0));
  for (const std::string id : {"a", "b"}) {
    traffic_->Advance(fleet_.robot(id), /*on_leg=*/true, TimeAt(1.0));
  }
  EXPECT_TRUE(Holders().empty()) << "a left the lane for good";
  traffic_->Grant(TimeAt(1.0));
  EXPECT_EQ(Holders(), std::vector<std::string>{"b"});
  EXPECT_TRUE(traffic_->Waiting("b")) << "granted, not yet sent on";
  EXPECT_FALSE(traffic_->MayLeaveRoute("b"));
  traffic_->SendGranted(TimeAt(1.0));
  EXPECT_FALSE(traffic_->Waiting("b"));
  EXPECT_EQ(fleet_.Count<event::Granted>("b"), 1);
  ASSERT_EQ(fleet_.drives.size(), 2u);
  EXPECT_NEAR(fleet_.drives[1].second.x, 3.0, 1e-9) << "on to its place";
  EXPECT_EQ(Holders(), std::vector<std::string>{"b"}) << "its grant kept across the new route";
}

// A wait pose is one the robot's route may end at (FleetOps::CanStandAt: the planner's goal
// check). A cart refused a crossing was given one 0.1 m from the wall, its planner refused it as a
// goal (invalid_goal), and the cart stood 6 m back, with no route, until its turn.
TEST_F(SectionTrafficTest, ARefusedRobotWaitsOnlyWhereItsPlannerAcceptsAGoal) {
  Add("a", {12.0, 6.0, 0.0});   // inside the lane, going east
  Add("b", {27.0, 6.0, M_PI});  // 7 m from the lane's mouth, going west
  fleet_.planner_accepts = [](const Pose2& p) { return p.x > 24.5; };
  fleet_.SendAlong("a", "east", TimeAt(0.0));
  fleet_.SendAlong("b", "west", TimeAt(0.0));
  EXPECT_TRUE(traffic_->Waiting("b"));
  ASSERT_EQ(fleet_.drives.size(), 1u);
  // Without the check: 22.6 m, nearest the mouth (the test above).
  EXPECT_GT(fleet_.drives[0].second.x, 24.5);
  EXPECT_LT(fleet_.drives[0].second.x, 27.0);
}

// A robot at a place waits there for the lane: the place is where it stands out of the way, and
// stays its own until it leaves (ward, seed 3: a cart loaded at clean_pickup_02 drove to a wait
// pose by the door, another cart was sent to the place it had left and granted the door).
TEST_F(SectionTrafficTest, ARobotAtAPlaceWaitsThereForTheLane) {
  Add("a", {12.0, 6.0, 0.0});  // inside the lane, going east
  Add("b", {27.0, 6.0, M_PI});  // 7 m from the lane's mouth, at a place, going west
  fleet_.standing_at["b"] = "east";
  fleet_.SendAlong("a", "east", TimeAt(0.0));
  fleet_.SendAlong("b", "west", TimeAt(0.0));
  EXPECT_TRUE(traffic_->Waiting("b"));
  EXPECT_EQ(traffic_->KeptOutBy("b"), "a");
  EXPECT_TRUE(fleet_.drives.empty()) << "no wait pose: it waits at its place";
  EXPECT_EQ(fleet_.stops, std::vector<std::string>{"b"});
  // Away from any place it drives up to the lane's mouth to wait, as before.
  fleet_.standing_at.clear();
  fleet_.SendAlong("b", "west", TimeAt(1.0));
  ASSERT_EQ(fleet_.drives.size(), 1u);
  EXPECT_LT(fleet_.drives[0].second.x, 30.0);
}

// A robot inside the lane it holds may be sent back from there only while no other robot holds
// the lane too: a bed on its way home in the one-lane corridor, given a job that turned it back,
// met the cart granted the corridor behind it (ward, seed 8, either end leading). The job manager
// gives a robot going home no job while it may not turn back.
TEST_F(SectionTrafficTest, ARobotInsideALaneItSharesMayNotTurnBack) {
  Add("a", {15.0, 6.0, 0.0});  // inside the lane, going east
  Add("c", {7.0, 6.0, 0.0});   // behind it, going east too
  fleet_.SendAlong("a", "east", TimeAt(0.0));
  traffic_->Advance(fleet_.robot("a"), /*on_leg=*/true, TimeAt(0.1));
  EXPECT_TRUE(traffic_->MayTurnBack("a")) << "alone in the lane";
  EXPECT_TRUE(traffic_->MayTurnBack("c")) << "in no lane";
  fleet_.SendAlong("c", "east", TimeAt(0.2));
  ASSERT_EQ(Holders().size(), 2u) << "c follows a";
  EXPECT_FALSE(traffic_->MayTurnBack("a")) << "c holds the lane behind it";
  EXPECT_TRUE(traffic_->MayTurnBack("c")) << "not inside yet";
}

TEST_F(SectionTrafficTest, AHolderNotYetInTheLaneLetsTheRobotWaitingForItGoFirstOnce) {
  Add("a", {4.0, 6.0, 0.0});    // 6 m west of the lane, going east: granted, not inside
  Add("b", {25.0, 6.0, M_PI});  // 5 m east of it, going west: refused
  fleet_.SendAlong("a", "east", TimeAt(0.0));
  fleet_.SendAlong("b", "west", TimeAt(1.0));
  ASSERT_EQ(Holders(), std::vector<std::string>{"a"});
  ASSERT_TRUE(traffic_->Waiting("b"));
  EXPECT_TRUE(traffic_->MayLeaveRoute("a")) << "granted but not entered";

  EXPECT_FALSE(traffic_->LetGoFirst(fleet_.robot("b"), fleet_.robot("a")).has_value())
      << "b holds nothing a waits for";
  const std::optional<std::vector<std::string>> handed =
      traffic_->LetGoFirst(fleet_.robot("a"), fleet_.robot("b"));
  ASSERT_TRUE(handed.has_value());
  EXPECT_EQ(*handed, std::vector<std::string>{"lane"});
  EXPECT_EQ(Holders(), std::vector<std::string>{"b"});
  EXPECT_EQ(traffic_->use("a").let_first, "b");

  // a asks again and waits for b; b is sent on.
  traffic_->SendGranted(TimeAt(2.0));
  EXPECT_FALSE(traffic_->Waiting("b"));
  traffic_->Advance(fleet_.robot("a"), /*on_leg=*/true, TimeAt(2.0));
  EXPECT_TRUE(traffic_->Waiting("a"));
  EXPECT_EQ(traffic_->KeptOutBy("a"), "b");
  // b never hands it back to a, which let it go first: a waits until b has passed.
  EXPECT_FALSE(traffic_->LetGoFirst(fleet_.robot("b"), fleet_.robot("a")).has_value());
  // A new leg of a's forgets whom it let go first.
  traffic_->NewLeg("a");
  EXPECT_TRUE(traffic_->use("a").let_first.empty());
}

TEST_F(SectionTrafficTest, GivingUpAndGoingFirstBreakAWait) {
  Add("a", {4.0, 6.0, 0.0});
  Add("b", {25.0, 6.0, M_PI});
  fleet_.SendAlong("a", "east", TimeAt(0.0));
  fleet_.SendAlong("b", "west", TimeAt(1.0));
  ASSERT_TRUE(traffic_->Waiting("b"));
  EXPECT_FALSE(traffic_->GoFirst("b")) << "a holds the lane, going the other way";
  traffic_->GiveUp("a");
  EXPECT_TRUE(Holders().empty());
  EXPECT_TRUE(traffic_->GoFirst("b"));
  EXPECT_EQ(Holders(), std::vector<std::string>{"b"});
}

TEST_F(SectionTrafficTest, DroppingTheRouteKeepsOnlyAGrantedLaneItStandsIn) {
  Add("a", {12.0, 6.0, 0.0});
  fleet_.SendAlong("a", "east", TimeAt(0.0));
  ASSERT_EQ(Holders(), std::vector<std::string>{"a"});
  traffic_->Drop(fleet_.robot("a"), /*keep_inside=*/true);
  EXPECT_EQ(Holders(), std::vector<std::string>{"a"}) << "it holds still inside";
  traffic_->Drop(fleet_.robot("a"), /*keep_inside=*/false);
  EXPECT_TRUE(Holders().empty());
}

// The deadlock resolution through its interface: a robot meant to drive that does not move.
class PairwiseResolutionTest : public ::testing::Test {
 protected:
  PairwiseResolutionTest() {
    traffic_ = std::make_unique<SectionTraffic>(fleet_, std::vector<NarrowSection>{},
                                                SectionSettings{}, SectionUseSettings{});
    fleet_.traffic = traffic_.get();
    deadlock_ = MakePairwiseResolution(fleet_, *traffic_, settings_);
    fleet_.deadlock = deadlock_.get();
  }
  ManagedRobot& Driving(const std::string& id, const Pose2& pose, const std::string& to = "east",
                        double since = 0.0) {
    ManagedRobot& r = fleet_.AddBed(id, pose);
    traffic_->Add(r);
    deadlock_->Add(r);
    deadlock_->NewLeg(r, Leg::kGoTo, TimeAt(since));
    fleet_.SendAlong(id, to, TimeAt(since));
    return r;
  }
  void WatchUntil(double from, double to) {
    for (int k = 0; from + 0.1 * k <= to + 1e-9; ++k)
      deadlock_->WatchProgress(TimeAt(from + 0.1 * k));
  }

  RecordingFleet fleet_;
  DeadlockSettings settings_;
  std::unique_ptr<SectionTraffic> traffic_;
  std::unique_ptr<DeadlockResolution> deadlock_;
};

TEST_F(PairwiseResolutionTest, ARobotStuckWithNobodyNearIsReplannedEveryStuckTime) {
  Driving("a", {30.0, 6.0, 0.0});  // the east hall's middle: far from walls and robots
  for (int k = 0; k <= 450; ++k) deadlock_->WatchProgress(TimeAt(0.1 * k));
  EXPECT_EQ(fleet_.replans, (std::vector<std::string>{"a", "a"})) << "at 20 s and at 40 s";
  EXPECT_EQ(fleet_.Count<event::StuckAlone>("a"), 2);
  EXPECT_EQ(deadlock_->resolved(), 0) << "a replan resolves no deadlock";
}

TEST_F(PairwiseResolutionTest, ARobotThatKeepsMovingIsNotStuck) {
  ManagedRobot& a = Driving("a", {25.0, 6.0, 0.0});
  for (int k = 0; k <= 450; ++k) {
    if (k % 100 == 0) a.pose.x += 0.5;  // 0.5 m every 10 s
    deadlock_->WatchProgress(TimeAt(0.1 * k));
  }
  EXPECT_TRUE(fleet_.replans.empty());
}

TEST_F(PairwiseResolutionTest, ARobotSentOnAfreshCountsItsProgressFromThen) {
  ManagedRobot& a = Driving("a", {30.0, 6.0, 0.0});
  for (int k = 0; k < 350; ++k) {
    if (k == 150) deadlock_->ProgressFrom(a, TimeAt(15.0));  // granted and sent on at 15 s
    deadlock_->WatchProgress(TimeAt(0.1 * k));
  }
  EXPECT_TRUE(fleet_.replans.empty()) << "not stuck before 35 s";
  deadlock_->WatchProgress(TimeAt(35.0));
  EXPECT_EQ(fleet_.replans, std::vector<std::string>{"a"});
}

TEST_F(PairwiseResolutionTest, ATurnInPlaceCountsAsProgressForTwoStuckTimesOnly) {
  // A cart in clean supply swung +-35 degrees in place for the rest of the run, never stuck
  // (greedy, 30 jobs, seed 17).
  ManagedRobot& a = Driving("a", {30.0, 6.0, 0.0});
  for (int k = 0; k <= 600; ++k) {
    if (k > 0 && k % 50 == 0) a.pose.heading = a.pose.heading == 0.0 ? 0.4 : 0.0;  // every 5 s
    deadlock_->WatchProgress(TimeAt(0.1 * k));
  }
  // Its last move of stuck_distance was at 0 s: the turns count until 40 s (the last at 35 s),
  // and it is stuck 20 s after that.
  const FleetEvent* stuck = fleet_.First<event::StuckAlone>("a");
  ASSERT_NE(stuck, nullptr);
  EXPECT_NEAR(Seconds(stuck->t), 55.0, 0.15);
}

TEST_F(PairwiseResolutionTest, ARobotStuckAgainstAWallBacksOutAwayFromTheWayItWasGoing) {
  // A bed leaving room_11 turned early and stood in the door for an hour, replanned every 20 s.
  // Facing west, its front 0.1 m from the lane's east wall (x = 20, 0.15 m thick) north of it.
  ManagedRobot& a = fleet_.AddBed("a", {20.075 + 0.1 + 1.0, 9.5, M_PI});
  EXPECT_LT(fleet_.solid().At(a.pose, a.length, a.width), settings_.back_out_near_wall);
  traffic_->Add(a);
  deadlock_->Add(a);
  deadlock_->NewLeg(a, Leg::kGoTo, TimeAt(0.0));
  a.state = mode::Working{};
  a.task = task::Going{Leg::kGoTo, "west"};
  fleet_.FollowRoute("a", {a.pose, {20.5, 9.5, M_PI}}, TimeAt(0.0));  // into the wall
  WatchUntil(0.0, 20.0);
  EXPECT_EQ(fleet_.Count<event::BacksOut>("a"), 1);
  EXPECT_TRUE(fleet_.replans.empty()) << "backed out instead";
  ASSERT_EQ(fleet_.straight_moves.size(), 1u);
  EXPECT_NEAR(fleet_.straight_moves[0].second.x, a.pose.x + 0.5, 1e-9)
      << "away from the wall: the shortest move that gets it out";
  EXPECT_NEAR(fleet_.straight_moves[0].second.y, 9.5, 1e-9);
}

// a (going east) and b (going west) face each other 3.5 m apart in the east hall, a stuck first.
class FaceToFaceTest : public PairwiseResolutionTest, public ::testing::WithParamInterface<bool> {};

TEST_P(FaceToFaceTest, TheOneWhoseJobWeighsLessMakesWay) {
  const bool a_weighs_less = GetParam();
  Driving("a", {25.0, 6.0, 0.0}).job_id = "job_a";
  Driving("b", {28.5, 6.0, M_PI}, "west", 5.0).job_id = "job_b";
  fleet_.job_weights = {{"job_a", a_weighs_less ? 1.0 : 2.0}, {"job_b", a_weighs_less ? 2.0 : 1.0}};
  WatchUntil(0.0, 20.0);
  const std::string yielder = a_weighs_less ? "a" : "b", other = a_weighs_less ? "b" : "a";
  const FleetEvent* made_way = fleet_.First<event::MakesWay>(yielder);
  ASSERT_NE(made_way, nullptr);
  EXPECT_EQ(std::get<event::MakesWay>(made_way->what).other, other);
  EXPECT_EQ(fleet_.Count<event::MakesWay>(other), 0);
  // No move takes it off the other's next 6 m: the one that ends farthest from it, 3 m back.
  ASSERT_EQ(fleet_.straight_moves.size(), 1u);
  EXPECT_NEAR(fleet_.straight_moves[0].second.x, a_weighs_less ? 22.0 : 31.5, 1e-9);
  EXPECT_EQ(deadlock_->resolved(), 1);
}

INSTANTIATE_TEST_SUITE_P(PairwiseResolution, FaceToFaceTest, ::testing::Bool(),
                         [](const ::testing::TestParamInfo<bool>& info) {
                           return info.param ? std::string("TheStuckOneWeighsLess")
                                             : std::string("TheOtherWeighsLess");
                         });

TEST_F(PairwiseResolutionTest, ARobotWaitingForItsPlaceInTheWayMakesWayWhateverItsJob) {
  // A cart waiting for the junction before parking_01 held the bed docking out of it for an
  // hour (30 jobs, seed 5).
  Driving("a", {25.0, 6.0, 0.0}).job_id = "job_a";
  ManagedRobot& b = Driving("b", {28.5, 6.0, M_PI}, "west", 5.0);
  b.job_id = "job_b";
  std::get<task::Going>(b.task).waiting = true;  // its place is taken: it holds still
  fleet_.job_weights = {{"job_a", 1.0}, {"job_b", 2.0}};
  WatchUntil(0.0, 20.0);
  EXPECT_EQ(fleet_.Count<event::MakesWay>("b"), 1)
      << "b waits: it makes way, though it weighs more";
  EXPECT_EQ(fleet_.Count<event::MakesWay>("a"), 0);
}

TEST_F(PairwiseResolutionTest, AYielderStuckAgainWhereItsBackOffBeganHandsTheYieldBack) {
  // The same robot was sent to the same refuge every 20 s for an hour while the other stood in
  // its way (30 jobs, seed 1); the stuck robot's own watch sent a bed back again and again (seed
  // 1, the lobby door).
  Driving("a", {25.0, 6.0, 0.0}).job_id = "job_a";
  Driving("b", {28.5, 6.0, M_PI}, "west", 5.0).job_id = "job_b";
  fleet_.job_weights = {{"job_a", 2.0}, {"job_b", 1.0}};
  WatchUntil(0.0, 20.0);
  ASSERT_EQ(fleet_.Count<event::MakesWay>("b"), 1) << "b weighs less: it makes way";
  ASSERT_EQ(fleet_.robot("b").leg(), Leg::kBackOff);
  // b's move gets it nowhere (it stands where it began it), and a stands too.
  WatchUntil(20.1, 40.0);
  const FleetEvent* resumes = fleet_.First<event::ResumesWhile>("b");
  ASSERT_NE(resumes, nullptr);
  const auto& r = std::get<event::ResumesWhile>(resumes->what);
  EXPECT_EQ(r.other, "a");
  EXPECT_EQ(r.does, event::ResumesWhile::Other::kYields);
  EXPECT_EQ(r.place, "west");
  EXPECT_EQ(fleet_.robot("b").leg(), Leg::kGoTo) << "b goes back to its errand";
  EXPECT_EQ(fleet_.Count<event::MakesWay>("a"), 1) << "a yields now";
  EXPECT_EQ(fleet_.Count<event::MakesWay>("b"), 1);
}

// The lane facility with `extra` places, its traffic and the pairwise deadlock resolution; a and b
// face each other inside the lane: a at its west end holds it, going east; b, turned round inside
// it, waits for it, going west.
struct FaceToFaceInTheLane {
  explicit FaceToFaceInTheLane(const std::string& extra)
      : fleet(std::string(kLane) + extra), traffic(fleet, Sections(fleet), Whole(), {}) {
    fleet.traffic = &traffic;
    deadlock = MakePairwiseResolution(fleet, traffic, DeadlockSettings{});
    fleet.deadlock = deadlock.get();
    for (const auto& [id, pose] :
         std::map<std::string, Pose2>{{"a", {13.5, 6.0, 0.0}}, {"b", {16.5, 6.0, M_PI}}}) {
      traffic.Add(fleet.AddBed(id, pose));
      deadlock->Add(fleet.robot(id));
    }
    fleet.SendAlong("a", "east", TimeAt(0.0));
    traffic.Grant(TimeAt(0.0));
    fleet.SendAlong("b", "west", TimeAt(0.0));
    fleet.activity["a"] = Activity::kDriving;
  }
  static SectionSettings Whole() {
    SectionSettings whole;
    whole.segment_length = 0.0;
    return whole;
  }
  static std::vector<NarrowSection> Sections(const RecordingFleet& f) {
    return NarrowSections(f.facility(), Whole());
  }
  void Watch() {
    for (int k = 0; k <= 200; ++k) deadlock->WatchProgress(TimeAt(0.1 * k));
  }
  RecordingFleet fleet;
  SectionTraffic traffic;
  std::unique_ptr<DeadlockResolution> deadlock;
};

// Face to face deep inside the lane, where no straight move ends outside it. The waiter b yields,
// but it has no refuge: "east" is a's destination, "west_2" lies past a; a holds the lane and may
// not leave its route. The last resort: a backs off to a refuge of its own ("west_2"), through the
// lane it holds (only sections another robot holds count there). Before, b was replanned where
// it stood every 20 s (a cart turned round by a new job in the one-lane main corridor, facing a
// bed on its way to charge, for an hour: 30 jobs, seed 13).
TEST(SectionTrafficRefuge, AWaiterInTheLaneWithNoRefugeHasTheHolderBackOffThroughIt) {
  // west_2 lies west of the lane, off the straight line of b's way (west is b's destination).
  FaceToFaceInTheLane lane(
      "  - {name: west_2, kind: parking, pose: {x: 3, y: 9, heading_deg: 180}}\n");
  ASSERT_EQ(lane.traffic.reservations().Holders("lane"), std::vector<std::string>{"a"});
  ASSERT_TRUE(lane.traffic.WaitsFor("b", "a"));
  lane.Watch();
  EXPECT_TRUE(lane.fleet.straight_moves.empty()) << "no straight move ends outside the lane";
  EXPECT_EQ(lane.fleet.Count<event::BacksOffTo>("b"), 0) << "east is a's, west_2 is past a";
  const FleetEvent* backs_off = lane.fleet.First<event::BacksOffTo>("a");
  ASSERT_NE(backs_off, nullptr);
  EXPECT_EQ(std::get<event::BacksOffTo>(backs_off->what).other, "b");
  EXPECT_EQ(std::get<event::BacksOffTo>(backs_off->what).place, "west_2");
  EXPECT_EQ(lane.fleet.Count<event::NoPlaceToBackOff>("b"), 0);
  EXPECT_TRUE(lane.fleet.replans.empty());
}

// As above, with a free parking place behind the waiter: the lane it stands in is what backing off
// leaves, not a section on its way, so the waiter backs off to it through the lane, and the holder
// drives on. Before, a robot inside a lane had no refuge at all (every place lay beyond the lane),
// and on generated floors, with lanes wherever two beds cannot pass, a cart waiting in a corridor
// found "no free place to back off to" for the rest of the run (crossing floor, 30 jobs, seed 2).
TEST(SectionTrafficRefuge, AWaiterInsideALaneBacksOffThroughItToAFreePlaceBehindIt) {
  FaceToFaceInTheLane lane(
      "  - {name: east_2, kind: parking, pose: {x: 37, y: 9, heading_deg: 0}}\n");
  ASSERT_TRUE(lane.traffic.WaitsFor("b", "a"));
  lane.Watch();
  const FleetEvent* backs_off = lane.fleet.First<event::BacksOffTo>("b");
  ASSERT_NE(backs_off, nullptr);
  EXPECT_EQ(std::get<event::BacksOffTo>(backs_off->what).other, "a");
  EXPECT_EQ(std::get<event::BacksOffTo>(backs_off->what).place, "east_2");
  EXPECT_EQ(lane.fleet.Count<event::BacksOffTo>("a"), 0);
  EXPECT_EQ(lane.fleet.Count<event::NoPlaceToBackOff>("b"), 0);
}

// A wait cycle through a place: a waits for the lane, which b stands in; b waits for its place,
// which a takes (a cart waiting for clean_pickup_02 stood with its corner in the junction that the
// cart going there waited for: 30 jobs, seed 9).
TEST_F(SectionTrafficTest, AWaitCycleThroughAPlaceLetsTheRobotWaitingForTheLaneGoFirst) {
  std::unique_ptr<DeadlockResolution> deadlock =
      MakePairwiseResolution(fleet_, *traffic_, DeadlockSettings{});
  fleet_.deadlock = deadlock.get();
  for (const auto& [id, pose] :
       std::map<std::string, Pose2>{{"a", {25.0, 6.0, M_PI}}, {"b", {15.0, 6.0, M_PI}}}) {
    Add(id, pose);
    deadlock->Add(fleet_.robot(id));
  }
  ManagedRobot& b = fleet_.robot("b");
  b.state = mode::Working{};
  b.task = task::Going{Leg::kGoTo, "west", /*waiting=*/true};
  fleet_.place_taker["b"] = "a";
  traffic_->Observe(TimeAt(0.0));  // b stands in the lane, holding nothing
  fleet_.SendAlong("a", "west", TimeAt(0.0));
  ASSERT_TRUE(traffic_->Waiting("a"));
  ASSERT_EQ(traffic_->KeptOutBy("a"), "b");
  for (int k = 0; k <= 200; ++k) {
    traffic_->Grant(TimeAt(0.1 * k));
    deadlock->ResolveWaits(TimeAt(0.1 * k));
    if (k < 200) {
      ASSERT_EQ(fleet_.Count<event::GoesFirstInCycle>("a"), 0) << "before stuck_time";
    }
  }
  const FleetEvent* first = fleet_.First<event::GoesFirstInCycle>("a");
  ASSERT_NE(first, nullptr);
  EXPECT_EQ(std::get<event::GoesFirstInCycle>(first->what).others, std::vector<std::string>{"b"});
  EXPECT_EQ(Holders(), std::vector<std::string>{"a"});
  EXPECT_EQ(deadlock->resolved(), 1);
}

TEST_F(SectionTrafficTest, ARobotThatDoesNotReachItsWaitPoseWaitsWhereItStandsWhenNoneIsClearer) {
  // In the 3 m corridor's middle, a cart stood where the bed it waited for had to come out (30
  // jobs, seed 8): it picks its wait pose again after stuck_time.
  std::unique_ptr<DeadlockResolution> deadlock =
      MakePairwiseResolution(fleet_, *traffic_, DeadlockSettings{});
  fleet_.deadlock = deadlock.get();
  for (const auto& [id, pose] :
       std::map<std::string, Pose2>{{"a", {12.0, 6.0, 0.0}}, {"b", {27.0, 6.0, M_PI}}}) {
    Add(id, pose);
    deadlock->Add(fleet_.robot(id));
  }
  fleet_.SendAlong("a", "east", TimeAt(0.0));
  fleet_.SendAlong("b", "west", TimeAt(0.0));
  ASSERT_TRUE(traffic_->Waiting("b"));
  fleet_.activity["b"] = Activity::kDriving;  // on its way to the wait pose, and standing
  for (int k = 0; k < 200; ++k) deadlock->WatchProgress(TimeAt(0.1 * k));
  EXPECT_TRUE(fleet_.stops.empty());
  deadlock->WatchProgress(TimeAt(20.0));
  // Every pose before the lane is on a's way east as much as where it stands: it waits there.
  EXPECT_EQ(fleet_.stops, std::vector<std::string>{"b"});
  EXPECT_EQ(fleet_.Count<event::WaitsElsewhere>("b"), 0);
  EXPECT_EQ(std::count(fleet_.replans.begin(), fleet_.replans.end(), "b"), 0)
      << "a waiting robot is not stuck";
}

}  // namespace
}  // namespace wardfleet::fleet
