// The fleet step (fleet::Fleet): one cycle of the whole fleet, the same for the server, the ward
// simulation and the fleet scenarios. What is tested here is the step's own contract (what goes
// in, what comes out, in which order); the parts have their own tests (coordinator_test,
// job_manager_test), and the runs that use the step theirs (ward_simulation_test, scenario tests).

#include "wardfleet/fleet/fleet.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "wardfleet/map/facility.hpp"
#include "wardfleet/map/world_map.hpp"
#include "wardfleet/planner/planner.hpp"

namespace wardfleet::fleet {
namespace {

const Actor kNurse{ActorKind::kStaff, "nurse.kim"};

class FleetTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    planner::SeedOmpl(5);
    facility_ = new map::Facility(map::DefaultFacility());
    world_ = new map::WorldMap(*facility_);
  }
  static void TearDownTestSuite() {
    delete world_;
    delete facility_;
  }
  void SetUp() override {
    path_ = (std::filesystem::temp_directory_path() /
             ("wardfleet-fleet-" + std::to_string(::getpid()) + "-" +
              ::testing::UnitTest::GetInstance()->current_test_info()->name() + ".sqlite"))
                .string();
    Remove();
  }
  void TearDown() override { Remove(); }
  void Remove() {
    for (const char* s : {"", "-wal", "-shm"}) std::filesystem::remove(path_ + s);
  }

  // A robot at rest at the place `place`.
  static RobotInput AtRest(const std::string& id, const std::string& place) {
    const controller::Pose2 p = map::RequirePlace(*facility_, place).pose;
    RobotInput in;
    in.id = id;
    in.pose = p;
    in.state << p.x, p.y, p.heading, 0.0, 0.0;
    return in;
  }

  // A material job from the clean pickup to bay_02.
  static JobRequest Material(const std::string& id) {
    JobRequest q;
    q.id = id;
    q.kind = JobKind::kMaterial;
    q.requester = "supply desk";
    q.pickup = "clean_pickup_01";
    q.dropoff = "bay_02";
    return q;
  }

  static map::Facility* facility_;
  static map::WorldMap* world_;
  std::string path_;
};
map::Facility* FleetTest::facility_ = nullptr;
map::WorldMap* FleetTest::world_ = nullptr;

TEST(FleetTime, SecondsRoundTripExactlyAndDurationsAreSeconds) {
  for (int k = 0; k < 100000; k += 997) {
    EXPECT_EQ(Seconds(TimeAt(k * 0.1)), k * 0.1);  // a simulated clock stays bit for bit
  }
  // At today's Unix times a double resolves 0.24 microseconds (the serve process's clock).
  const Time t = TimeAt(1'798'675'200.0);  // 2027-01-01 in Unix time
  EXPECT_NEAR(Seconds(t + Duration(0.1) - t), 0.1, 1e-6);
  EXPECT_LT(TimeAt(5.0), TimeAt(5.1));
}

TEST_F(FleetTest, CommandsComeOnePerReportingRobotInTheOrderOfTheReports) {
  Fleet fleet(*facility_, *world_, nullptr);
  fleet.AddRobot("cart_1", RobotModel::Cart());
  fleet.AddRobot("bed_1", RobotModel::Bed());
  StepInput in;
  in.now = TimeAt(0.0);
  in.robots = {AtRest("bed_1", "parking_01"), AtRest("cart_1", "parking_03"),
               AtRest("ghost_7", "parking_02")};
  const StepOutput& out = fleet.Step(in);
  ASSERT_EQ(out.commands.size(), 2u);
  EXPECT_EQ(out.commands[0].id, "bed_1");
  EXPECT_EQ(out.commands[1].id, "cart_1");
  EXPECT_EQ(out.commands[0].activity, Activity::kIdle);
  ASSERT_EQ(out.unknown.size(), 1u);
  EXPECT_EQ(out.unknown[0], "ghost_7");
  EXPECT_EQ(out.now, in.now);
}

TEST_F(FleetTest, GoToPlansARouteAndTheRobotDrivesIt) {
  Fleet fleet(*facility_, *world_, nullptr);
  fleet.AddRobot("cart_1", RobotModel::Cart());
  StepInput in;
  in.now = TimeAt(0.0);
  in.robots = {AtRest("cart_1", "parking_03")};
  in.actions = {
      GoTo{"cart_1", in.robots[0].pose, map::RequirePlace(*facility_, "lift_a").pose, {}}};
  const StepOutput& out = fleet.Step(in);
  ASSERT_EQ(out.results.size(), 1u);
  ASSERT_TRUE(out.results[0].ok()) << out.results[0].error;
  ASSERT_TRUE(out.results[0].route.has_value());
  EXPECT_TRUE(out.results[0].route->ok());
  ASSERT_EQ(out.commands.size(), 1u);
  EXPECT_NE(out.commands[0].activity, Activity::kIdle);
  EXPECT_GT(fleet.coordinator().Robot("cart_1")->route_length, 10.0);
}

TEST_F(FleetTest, ActionsWithoutAJobStoreAreRefusedByName) {
  Fleet fleet(*facility_, *world_, nullptr);
  EXPECT_EQ(fleet.jobs(), nullptr);
  EXPECT_THROW(fleet.AddJobRobot("bed_1", RobotModel::Bed(), "parking_01"), std::invalid_argument);
  JobRequest request;
  request.id = "t-1";
  request.kind = JobKind::kMaterial;
  request.pickup = "clean_pickup_01";
  request.dropoff = "bay_02";
  const ActionResult r = fleet.Apply(SubmitJob{request}, TimeAt(0.0));
  EXPECT_EQ(r.outcome, ActionResult::Outcome::kRefused);
  EXPECT_NE(r.error.find("no job store"), std::string::npos) << r.error;
  const ActionResult go = fleet.Apply(GoTo{"cart_9", {}, {}, {}}, TimeAt(0.0));
  EXPECT_EQ(go.outcome, ActionResult::Outcome::kRefused);
  EXPECT_NE(go.error.find("cart_9"), std::string::npos) << go.error;
}

// A go-to robot (`serve --goal`, the tour) is the lifecycle's, with or without a job store:
// GoToPlace sends it, it drives, and the lifecycle says where it goes; GoTo (a pose, for the
// coordinator's own robots) does not reach it.
TEST_F(FleetTest, AGoToRobotIsSentToAPlaceByTheLifecycleWithoutAStore) {
  Fleet fleet(*facility_, *world_, nullptr);
  fleet.AddGoToRobot("cart_1", RobotModel::Cart());
  EXPECT_THROW(fleet.AddRobot("cart_1", RobotModel::Cart()), std::invalid_argument);
  StepInput in;
  in.now = TimeAt(0.0);
  in.robots = {AtRest("cart_1", "parking_03")};
  in.actions = {GoToPlace{"cart_1", "lift_a"}, GoToPlace{"cart_1", "lift_q"},
                GoTo{"cart_1", {}, {}, {}}};
  const StepOutput& out = fleet.Step(in);
  ASSERT_EQ(out.results.size(), 3u);
  EXPECT_TRUE(out.results[0].ok()) << out.results[0].error;
  EXPECT_EQ(out.results[1].outcome, ActionResult::Outcome::kRefused);
  EXPECT_NE(out.results[1].error.find("lift_q"), std::string::npos) << out.results[1].error;
  EXPECT_EQ(out.results[2].outcome, ActionResult::Outcome::kRefused);
  const ManagedRobot& r = fleet.lifecycle().Robot("cart_1");
  EXPECT_EQ(r.leg(), Leg::kGoTo);
  EXPECT_EQ(r.go_to, "lift_a");
  ASSERT_EQ(out.commands.size(), 1u);
  EXPECT_NE(out.commands[0].activity, Activity::kIdle);
  EXPECT_GT(fleet.coordinator().Robot("cart_1")->route_length, 10.0);
  EXPECT_FALSE(fleet.RemoveRobot("cart_1"));  // the lifecycle keeps its robots
}

TEST_F(FleetTest, AJobRobotIsSentByItsLifecycleNotByGoTo) {
  JobStore store(path_);
  Fleet fleet(*facility_, *world_, &store);
  fleet.AddJobRobot("bed_1", RobotModel::Bed(), "parking_01");
  const ActionResult r = fleet.Apply(GoTo{"bed_1", {}, {}, {}}, TimeAt(0.0));
  EXPECT_EQ(r.outcome, ActionResult::Outcome::kRefused);
  EXPECT_NE(r.error.find("bed_1"), std::string::npos) << r.error;
  EXPECT_FALSE(fleet.RemoveRobot("bed_1"));  // the lifecycle keeps its robots
}

TEST_F(FleetTest, ASubmittedJobIsStoredBeforeItsResultAndABadOneNamesTheFault) {
  JobStore store(path_);
  Fleet fleet(*facility_, *world_, &store);
  fleet.AddJobRobot("cart_1", RobotModel::Cart(), "parking_03");
  const JobRequest good = Material("t-1");
  JobRequest bad = good;
  bad.id = "t-2";
  bad.dropoff = "bay_999";
  StepInput in;
  in.now = TimeAt(10.0);
  in.robots = {AtRest("cart_1", "parking_03")};
  in.actions = {SubmitJob{good}, SubmitJob{bad}};
  const StepOutput& out = fleet.Step(in);
  ASSERT_EQ(out.results.size(), 2u);
  ASSERT_TRUE(out.results[0].ok()) << out.results[0].error;
  EXPECT_TRUE(out.results[0].created);
  EXPECT_TRUE(store.Find("t-1").has_value());
  EXPECT_EQ(out.results[1].outcome, ActionResult::Outcome::kRefused);
  EXPECT_NE(out.results[1].error.find("bay_999"), std::string::npos) << out.results[1].error;
  EXPECT_FALSE(store.Find("t-2").has_value());
  // The lifecycle ran in the same step: the job went to the cart.
  EXPECT_EQ(fleet.jobs()->Robot("cart_1").job_id, "t-1");
  EXPECT_EQ(fleet.jobs()->jobs().at("t-1").submitted_at, TimeAt(10.0));
}

TEST_F(FleetTest, WithRecoverFirstTheLifecycleWaitsForTheRecoveringStep) {
  {
    JobStore store(path_);
    store.Submit(Material("t-1"), TimeAt(1.0));
  }
  JobStore store(path_);
  FleetSettings s;
  s.recover_first = true;
  Fleet fleet(*facility_, *world_, &store, s);
  fleet.AddJobRobot("cart_1", RobotModel::Cart(), "parking_03");
  StepInput in;
  in.robots = {AtRest("cart_1", "parking_03")};
  in.now = TimeAt(20.0);
  const StepOutput& held = fleet.Step(in);
  EXPECT_FALSE(fleet.jobs_running());
  EXPECT_FALSE(held.recovered.has_value());
  EXPECT_TRUE(fleet.jobs()->jobs().empty());
  in.now = TimeAt(20.1);
  in.recover = true;
  const StepOutput& recovering = fleet.Step(in);
  ASSERT_TRUE(recovering.recovered.has_value());
  EXPECT_EQ(*recovering.recovered, 1);
  EXPECT_TRUE(fleet.jobs_running());
  EXPECT_EQ(fleet.jobs()->jobs().count("t-1"), 1u);
}

TEST_F(FleetTest, SplitStepAndWholeStepGiveTheSameCommands) {
  // Straight moves (no route, so no planner and its random roadmap): two fleets alike.
  auto run = [&](bool split) {
    Fleet fleet(*facility_, *world_, nullptr);
    fleet.AddRobot("cart_1", RobotModel::Cart());
    fleet.AddRobot("bed_1", RobotModel::Bed());
    StepInput in;
    in.robots = {AtRest("cart_1", "parking_03"), AtRest("bed_1", "parking_01")};
    for (const RobotInput& r : in.robots) {
      const controller::Pose2 to{r.pose.x + 0.6 * std::cos(r.pose.heading),
                                 r.pose.y + 0.6 * std::sin(r.pose.heading), r.pose.heading};
      in.actions.push_back(GoTo{r.id, r.pose, to, RouteEnds{to, to}});
    }
    std::vector<controller::Input> inputs;
    for (int k = 0; k < 5; ++k) {
      in.now = TimeAt(0.1 * k);
      if (k > 0) in.actions.clear();
      const StepOutput* out = nullptr;
      if (split) {
        fleet.Begin(in);
        for (std::size_t i = fleet.num_solves(); i-- > 0;) fleet.SolveOne(i);  // any order
        out = &fleet.End();
      } else {
        out = &fleet.Step(in);
      }
      for (const RobotCommand& c : out->commands) {
        EXPECT_EQ(c.activity, Activity::kDocking) << c.id;
        EXPECT_EQ(c.source, CommandSource::kDock) << c.id;
        inputs.push_back(c.input);
      }
    }
    return inputs;
  };
  const auto whole = run(false);
  const auto split = run(true);
  ASSERT_EQ(whole.size(), split.size());
  for (std::size_t i = 0; i < whole.size(); ++i) EXPECT_EQ(whole[i], split[i]) << i;
}

TEST(FleetSettings, InvalidSettingsNameTheField) {
  FleetSettings s;
  s.deadlock_time = 0.0;
  try {
    s.Validate();
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("deadlock_time"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace wardfleet::fleet
