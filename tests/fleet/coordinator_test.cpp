// The fleet coordinator: its API's contract (robots, routes, unknown ids, holding still), and the
// multi-robot scenarios of issue 4 run closed loop (runs::RunFleetScenario, through the command
// line): two beds head-on in the 3 m main corridor, a bed overtaking a slow person, four robots at
// a junction.

#include "wardfleet/fleet/coordinator.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <span>
#include <string>

#include "wardfleet/controller/model.hpp"
#include "wardfleet/map/facility.hpp"
#include "wardfleet/map/world_map.hpp"
#include "wardfleet/planner/planner.hpp"

namespace wardfleet::fleet {
namespace {

class SeedOmplOnce : public ::testing::Environment {
 public:
  void SetUp() override { planner::SeedOmpl(1); }
};
const auto* const kSeed = ::testing::AddGlobalTestEnvironment(new SeedOmplOnce);

std::string ScenarioPath(const std::string& name) {
  return std::string(WARDFLEET_SOURCE_DIR) + "/scenarios/" + name;
}

TEST(RobotModel, BedsAndCartsHaveTheDocumentedGeometry) {
  const RobotModel bed = RobotModel::Bed();
  EXPECT_DOUBLE_EQ(bed.geometry.length, 2.6);
  EXPECT_DOUBLE_EQ(bed.geometry.width, 1.0);
  EXPECT_DOUBLE_EQ(bed.geometry.l_f, 1.2);
  EXPECT_TRUE(bed.footprint().head_first);
  const RobotModel cart = RobotModel::Cart();
  EXPECT_DOUBLE_EQ(cart.geometry.length, 1.2);
  EXPECT_DOUBLE_EQ(cart.geometry.width, 0.7);
  EXPECT_DOUBLE_EQ(cart.geometry.l_r, 0.45);
  EXPECT_TRUE(cart.footprint().head_first);  // planned head first too (docs/fleet.md)
  // Each the catalogue's, as the planner's footprint is.
  for (const RobotKind kind : {RobotKind::kBed, RobotKind::kCart}) {
    const RobotModel m = RobotModel::Of(kind);
    const controller::RobotSpec& spec = controller::Spec(kind);
    const planner::Footprint planned = planner::Footprint::Of(kind);
    EXPECT_EQ(m.kind, kind);
    EXPECT_DOUBLE_EQ(m.emergency_deceleration, spec.emergency_deceleration);
    for (const planner::Footprint& f : {m.footprint(), planned}) {
      EXPECT_DOUBLE_EQ(f.length, spec.geometry.length) << ToString(kind);
      EXPECT_DOUBLE_EQ(f.width, spec.geometry.width) << ToString(kind);
      EXPECT_DOUBLE_EQ(f.l_f, spec.geometry.l_f) << ToString(kind);
      EXPECT_DOUBLE_EQ(f.l_r, spec.geometry.l_r) << ToString(kind);
      EXPECT_EQ(f.head_first, spec.head_first) << ToString(kind);
    }
  }
  EXPECT_EQ(ParseRobotKind("cart"), RobotKind::kCart);
  try {
    ParseRobotKind("wheelchair");
    FAIL() << "expected an error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("'wheelchair'"), std::string::npos) << e.what();
  }
}

class CoordinatorApi : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { world_ = new map::WorldMap(map::DefaultFacility()); }
  static void TearDownTestSuite() { delete world_; }
  static map::WorldMap* world_;
};
map::WorldMap* CoordinatorApi::world_ = nullptr;

TEST_F(CoordinatorApi, RejectsRepeatedAndUnknownRobotsNamingThem) {
  Coordinator c(*world_);
  c.AddRobot("bed_1", RobotModel::Bed());
  EXPECT_THROW(c.AddRobot("bed_1", RobotModel::Cart()), std::invalid_argument);
  EXPECT_THROW(c.AddRobot("", RobotModel::Cart()), std::invalid_argument);
  try {
    c.SendTo("ghost", Pose2{20, 17.45, 0}, Pose2{30, 17.45, 0});
    FAIL() << "expected an error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("'ghost'"), std::string::npos) << e.what();
  }
  EXPECT_TRUE(c.RemoveRobot("bed_1"));
  EXPECT_FALSE(c.RemoveRobot("bed_1"));
}

TEST_F(CoordinatorApi, InvalidSettingsAreNamed) {
  CoordinatorSettings s;
  s.keep_right_offset = -1.0;
  try {
    Coordinator c(*world_, s);
    FAIL() << "expected an error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("keep_right_offset"), std::string::npos) << e.what();
  }
}

TEST_F(CoordinatorApi, ObservationsOfUnknownRobotsAreListedAndGetNoCommand) {
  Coordinator c(*world_);
  c.AddRobot("cart_1", RobotModel::Cart());
  RobotObservation known{"cart_1", controller::State::Zero(), controller::Input::Zero()};
  known.state << 20.0, 17.45, 0.0, 0.0, 0.0;
  RobotObservation stranger = known;
  stranger.id = "stranger";
  const RobotObservation obs[] = {known, stranger};
  c.BeginCycle(TimeAt(0.0), obs, {});
  ASSERT_EQ(c.num_solves(), 1u);
  c.SolveOne(0);
  const std::vector<RobotCommand>& commands = c.EndCycle();
  ASSERT_EQ(commands.size(), 1u);
  EXPECT_EQ(commands[0].id, "cart_1");
  ASSERT_EQ(c.unknown_ids().size(), 1u);
  EXPECT_EQ(c.unknown_ids()[0], "stranger");
}

TEST(CommandSource, EachHasItsName) {
  EXPECT_STREQ(ToString(CommandSource::kDock), "dock");
  EXPECT_STREQ(ToString(CommandSource::kHold), "hold");
  EXPECT_STREQ(ToString(CommandSource::kTurnInPlace), "turn_in_place");
  EXPECT_STREQ(ToString(CommandSource::kTracker), "tracker");
  EXPECT_STREQ(ToString(CommandSource::kMpc), "mpc");
}

TEST_F(CoordinatorApi, ARobotWithoutARouteBrakesToAStandstill) {
  Coordinator c(*world_);
  c.AddRobot("bed_1", RobotModel::Bed());
  RobotObservation o{"bed_1", controller::State::Zero(), controller::Input::Zero()};
  o.state << 20.0, 17.45, 0.0, 0.8, 0.8;  // rolling, with no route
  const RobotObservation obs[] = {o};
  c.BeginCycle(TimeAt(0.0), obs, {});
  c.SolveOne(0);
  const RobotCommand cmd = c.EndCycle().at(0);
  EXPECT_EQ(cmd.activity, Activity::kIdle);
  EXPECT_EQ(cmd.source, CommandSource::kHold);
  EXPECT_LT(cmd.input[controller::kAf], 0.0);
  EXPECT_LT(cmd.input[controller::kAr], 0.0);
  ASSERT_FALSE(cmd.predicted.empty());
  EXPECT_LT(cmd.predicted.back()[controller::kVf], o.state[controller::kVf]);
}

// The wall guard: a cart rolling at 1.2 m/s head first towards the main corridor's north wall,
// 0.2 m from it, cannot stop clear whatever it is commanded (0.72 m at 1 m/s^2): it brakes now. The
// same cart with the wall 1.3 m ahead keeps the controller's command.
TEST_F(CoordinatorApi, TheWallGuardBrakesACommandThatCouldNotStopClearOfAWall) {
  for (const double y : {18.15, 17.05}) {
    Coordinator c(*world_);
    c.AddRobot("cart_1", RobotModel::Cart());
    const planner::Route route =
        c.SendTo("cart_1", Pose2{20.0, y, M_PI / 2.0}, Pose2{26.0, 17.45, 0.0});
    ASSERT_TRUE(route.ok()) << route.reason;
    RobotObservation o{"cart_1", controller::State::Zero(), controller::Input::Zero()};
    o.state << 20.0, y, M_PI / 2.0, 1.2, 1.2;
    const RobotObservation obs[] = {o};
    c.BeginCycle(TimeAt(0.0), obs, {});
    c.SolveOne(0);
    const RobotCommand cmd = c.EndCycle().at(0);
    const bool near = y > 18.0;
    EXPECT_EQ(cmd.guarded, near) << "front " << 18.95 - (y + 0.6) << " m from the wall";
    EXPECT_EQ(c.Robot("cart_1")->guard_stops, near ? 1 : 0);
    if (near) {
      EXPECT_LT(cmd.input[controller::kAf], -0.5);  // braking hard, steering held
      EXPECT_LT(cmd.input[controller::kAr], -0.5);
      EXPECT_DOUBLE_EQ(cmd.input[controller::kDeltaF], 0.0);
    }
  }
  CoordinatorSettings bad;
  bad.wall_guard_clearance = -0.1;
  EXPECT_THROW(Coordinator(*world_, bad), std::invalid_argument);
}

// Two carts pushed 2 m off their routes in the same cycle: the cycle plans one route again, the
// next cycle the other (max_replans_per_cycle 1: every command waits for the cycle's plans).
TEST_F(CoordinatorApi, OneRouteIsPlannedAgainPerCycleTheRestInTheNextCycles) {
  Coordinator c(*world_);
  for (const char* id : {"cart_1", "cart_2"}) c.AddRobot(id, RobotModel::Cart());
  // Pushed south into the nurse station's opening (x 24.4 to 31.7, open to the corridor).
  ASSERT_TRUE(c.SendTo("cart_1", Pose2{26.0, 17.45, 0.0}, Pose2{40.0, 17.45, 0.0}).ok());
  ASSERT_TRUE(c.SendTo("cart_2", Pose2{31.0, 17.45, M_PI}, Pose2{18.0, 17.45, M_PI}).ok());
  const auto cycle = [&](double t, double offset) {
    RobotObservation a{"cart_1", controller::State::Zero(), controller::Input::Zero()};
    RobotObservation b{"cart_2", controller::State::Zero(), controller::Input::Zero()};
    a.state << 26.0, 17.45 - offset, 0.0, 0.0, 0.0;
    b.state << 31.0, 17.45 - offset, M_PI, 0.0, 0.0;
    const RobotObservation obs[] = {a, b};
    c.BeginCycle(TimeAt(t), obs, {});
    for (std::size_t k = 0; k < c.num_solves(); ++k) c.SolveOne(k);
    c.EndCycle();
  };
  cycle(0.0, 0.0);
  EXPECT_EQ(c.Robot("cart_1")->replans, 0);
  EXPECT_EQ(c.Robot("cart_2")->replans, 0);
  cycle(0.1, 1.3);  // both 1.3 m off: within replan_offset (1.5 m) of their progress points
  cycle(0.2, 1.3);
  EXPECT_EQ(c.Robot("cart_1")->replans + c.Robot("cart_2")->replans, 0);
  cycle(0.3, 1.8);  // 1.8 m: both strayed
  EXPECT_EQ(c.Robot("cart_1")->replans, 1);
  EXPECT_EQ(c.Robot("cart_2")->replans, 0);
  cycle(0.4, 1.8);
  EXPECT_EQ(c.Robot("cart_1")->replans, 1);  // its new route starts where it is
  EXPECT_EQ(c.Robot("cart_2")->replans, 1);
  CoordinatorSettings bad;
  bad.max_replans_per_cycle = 0;
  EXPECT_THROW(Coordinator(*world_, bad), std::invalid_argument);
}

// guard_hold: where the next commands may be lost (the server), the guard rolls the robot forward
// with the command for its validity, not one period, before braking. The same cart rolling at
// 1.2 m/s towards the north wall, at 5 cm steps from 1.3 m to 0.2 m away: every command braked
// with one period is braked with 0.3 s too, and some that pass with one period are braked with
// 0.3 s (there the robot, had the next two commands been lost, would have stopped too close).
TEST_F(CoordinatorApi, TheGuardRollsTheCommandForwardForGuardHold) {
  CoordinatorSettings s;
  Coordinator one_period_guard(*world_, s);
  s.guard_hold = 0.3;
  Coordinator held_guard(*world_, s);  // each builds its cart planner once
  const auto guarded = [&](double y, double hold) {
    Coordinator& c = hold > 0.2 ? held_guard : one_period_guard;
    c.RemoveRobot("cart_1");
    c.AddRobot("cart_1", RobotModel::Cart());
    EXPECT_TRUE(c.SendTo("cart_1", Pose2{20.0, y, M_PI / 2.0}, Pose2{26.0, 17.45, 0.0}).ok());
    RobotObservation o{"cart_1", controller::State::Zero(), controller::Input::Zero()};
    o.state << 20.0, y, M_PI / 2.0, 1.2, 1.2;
    const RobotObservation obs[] = {o};
    c.BeginCycle(TimeAt(0.0), obs, {});
    c.SolveOne(0);
    return c.EndCycle().at(0).guarded;
  };
  int only_with_hold = 0;
  for (double y = 17.05; y <= 18.15 + 1e-9; y += 0.05) {
    const bool one_period = guarded(y, 0.1);
    const bool held = guarded(y, 0.3);
    if (one_period) {
      EXPECT_TRUE(held) << "y " << y;
    }
    if (held && !one_period) ++only_with_hold;
  }
  EXPECT_GE(only_with_hold, 1);
  CoordinatorSettings bad;
  bad.guard_hold = 0.05;  // less than a period
  try {
    Coordinator c(*world_, bad);
    FAIL() << "accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("guard_hold"), std::string::npos) << e.what();
  }
}

// ... and another robot: a cart rolling at 1.2 m/s along the main corridor towards a cart standing
// 0.5 m ahead of it cannot stop short of it (0.72 m): it brakes now, whatever its MPC would do.
TEST_F(CoordinatorApi, TheGuardBrakesACommandThatCouldNotStopShortOfAnotherRobot) {
  Coordinator c(*world_);
  c.AddRobot("cart_1", RobotModel::Cart());
  c.AddRobot("cart_2", RobotModel::Cart());
  ASSERT_TRUE(c.SendTo("cart_1", Pose2{20.0, 17.45, 0.0}, Pose2{30.0, 17.45, 0.0}).ok());
  RobotObservation a{"cart_1", controller::State::Zero(), controller::Input::Zero()};
  RobotObservation b{"cart_2", controller::State::Zero(), controller::Input::Zero()};
  a.state << 20.0, 17.45, 0.0, 1.2, 1.2;
  b.state << 21.7, 17.45, 0.0, 0.0, 0.0;  // 1.7 m centre to centre: 0.5 m between them
  const RobotObservation obs[] = {a, b};
  c.BeginCycle(TimeAt(0.0), obs, {});
  for (std::size_t k = 0; k < c.num_solves(); ++k) c.SolveOne(k);
  const RobotCommand cmd = c.EndCycle().at(0);
  // (Here the MPC brakes at its limit by itself; the guard marks only a command it replaces:
  // TheGuardCountsOnTheRobotAheadBrakingNotOnItsPlan has one.)
  EXPECT_LT(cmd.input[controller::kAf], -0.5);
  EXPECT_LT(cmd.input[controller::kAr], -0.5);
}

// ... and it counts on the others braking, not on their plans: cart_1 follows cart_2 east along
// the main corridor, at 1.2 m/s against cart_2's 1.0 m/s, `gap` m behind it. Along cart_2's plan
// (it drives on) cart_1 could always stop; but were cart_2 to brake now (as its guard or its MPC
// may make it next cycle), cart_1, braking after its command, would come to 0.06 m of it from
// 0.4 m behind. So the command is braked now; from 1.0 m behind it is not.
TEST_F(CoordinatorApi, TheGuardCountsOnTheRobotAheadBrakingNotOnItsPlan) {
  auto guarded = [&](double gap) {
    Coordinator c(*world_);
    c.AddRobot("cart_1", RobotModel::Cart());
    c.AddRobot("cart_2", RobotModel::Cart());
    const double length = RobotModel::Cart().geometry.length;
    const double x2 = 20.0 + length + gap;
    EXPECT_TRUE(c.SendTo("cart_1", Pose2{20.0, 17.45, 0.0}, Pose2{40.0, 17.45, 0.0}).ok());
    EXPECT_TRUE(c.SendTo("cart_2", Pose2{x2, 17.45, 0.0}, Pose2{42.0, 17.45, 0.0}).ok());
    RobotObservation a{"cart_1", controller::State::Zero(), controller::Input::Zero()};
    RobotObservation b{"cart_2", controller::State::Zero(), controller::Input::Zero()};
    a.state << 20.0, 17.45, 0.0, 1.2, 1.2;
    b.state << x2, 17.45, 0.0, 1.0, 1.0;
    const RobotObservation obs[] = {a, b};
    c.BeginCycle(TimeAt(0.0), obs, {});
    for (std::size_t k = 0; k < c.num_solves(); ++k) c.SolveOne(k);
    const std::vector<RobotCommand> cmds = c.EndCycle();
    EXPECT_FALSE(cmds.at(1).guarded) << "the robot ahead may drive on";
    return cmds.at(0).guarded;
  };
  EXPECT_TRUE(guarded(0.4));
  EXPECT_FALSE(guarded(1.0));
}

TEST_F(CoordinatorApi, TheGuardKeepsTheRobotClearanceWhenPassingAStandingRobot) {
  // cart_1 drives east at 1.2 m/s; cart_2 stands just ahead beside its path (0.3 m between
  // cart_1's nose and cart_2's tail along the corridor) with `gap` m between their sides. Braking
  // from 1.2 m/s takes cart_1 alongside cart_2: with 0.12 m that is within robot_guard_clearance
  // (0.2 m), and the command is braked now; with 0.35 m it is not.
  auto guarded = [&](double gap) {
    Coordinator c(*world_);
    c.AddRobot("cart_1", RobotModel::Cart());
    c.AddRobot("cart_2", RobotModel::Cart());
    EXPECT_TRUE(c.SendTo("cart_1", Pose2{20.0, 17.1, 0.0}, Pose2{30.0, 17.1, 0.0}).ok());
    RobotObservation a{"cart_1", controller::State::Zero(), controller::Input::Zero()};
    RobotObservation b{"cart_2", controller::State::Zero(), controller::Input::Zero()};
    a.state << 20.0, 17.1, 0.0, 1.2, 1.2;
    b.state << 21.5, 17.1 + 0.7 + gap, 0.0, 0.0, 0.0;
    const RobotObservation obs[] = {a, b};
    c.BeginCycle(TimeAt(0.0), obs, {});
    for (std::size_t k = 0; k < c.num_solves(); ++k) c.SolveOne(k);
    return c.EndCycle().at(0).guarded;
  };
  EXPECT_TRUE(guarded(0.12));
  EXPECT_FALSE(guarded(0.35));
}

TEST_F(CoordinatorApi, AnUnreachableGoalIsReportedAndTheRobotHolds) {
  Coordinator c(*world_);
  c.AddRobot("bed_1", RobotModel::Bed());
  // Inside a wall: no route.
  const planner::Route r = c.SendTo("bed_1", Pose2{20.0, 17.45, 0.0}, Pose2{20.0, 15.8, 0.0});
  EXPECT_FALSE(r.ok());
  EXPECT_EQ(c.Robot("bed_1")->activity, Activity::kNoRoute);
}

TEST_F(CoordinatorApi, RobotsWhosePlansStayApartAreNotEachOthersConcern) {
  Coordinator c(*world_);
  c.AddRobot("a", RobotModel::Cart());
  c.AddRobot("b", RobotModel::Cart());
  RobotObservation a{"a", controller::State::Zero(), controller::Input::Zero()};
  a.state << 14.0, 17.45, 0.0, 0.0, 0.0;
  RobotObservation b = a;
  b.id = "b";
  b.state[controller::kX] = 20.0;  // 6 m away, both at rest with no route
  const RobotObservation obs[] = {a, b};
  c.BeginCycle(TimeAt(0.0), obs, {});
  for (std::size_t k = 0; k < c.num_solves(); ++k) c.SolveOne(k);
  for (const RobotCommand& cmd : c.EndCycle()) EXPECT_EQ(cmd.neighbours, 0) << cmd.id;
}

TEST_F(CoordinatorApi, EachRobotSeesTheOtherAlongItsPlan) {
  Coordinator c(*world_);
  c.AddRobot("a", RobotModel::Bed());
  c.AddRobot("b", RobotModel::Bed());
  ASSERT_TRUE(c.SendTo("a", Pose2{14.0, 17.45, 0.0}, Pose2{40.0, 17.45, 0.0}).ok());
  ASSERT_TRUE(c.SendTo("b", Pose2{18.0, 17.45, M_PI}, Pose2{12.0, 17.45, M_PI}).ok());
  RobotObservation a{"a", controller::State::Zero(), controller::Input::Zero()};
  a.state << 14.0, 17.45, 0.0, 1.0, 1.0;  // closing at 2 m/s
  RobotObservation b{"b", controller::State::Zero(), controller::Input::Zero()};
  b.state << 18.0, 17.45, M_PI, 1.0, 1.0;
  const RobotObservation obs[] = {a, b};
  for (int cycle = 0; cycle < 2; ++cycle) {
    c.BeginCycle(TimeAt(0.1 * cycle), obs, {});
    for (std::size_t k = 0; k < c.num_solves(); ++k) c.SolveOne(k);
    const std::vector<RobotCommand>& commands = c.EndCycle();
    ASSERT_EQ(commands.size(), 2u);
    for (const RobotCommand& cmd : commands) {
      SCOPED_TRACE("cycle " + std::to_string(cycle));
      EXPECT_EQ(cmd.neighbours, 1) << cmd.id;  // 4 m apart and closing: they interact
      EXPECT_TRUE(cmd.keeping_right) << cmd.id;
      EXPECT_EQ(cmd.predicted.size(), 20u);
    }
  }
}

// A bed parked in bay_05 (room_05, heading north into the room) sent to the main corridor: its
// route starts with a turn in place of about 157 degrees, which the MPC alone cannot make (it
// crabs or waits: docs/controller.md). The coordinator runs controller::TurnInPlace for it, and
// the bed leaves the room. Closed loop on the RK4 plant (the rigid-body model), no delay.
struct OutOfTheRoom {
  bool arrived = false;
  double time = 0.0;
  int turning_cycles = 0;
  double turn_translation = 0.0;  // m, the C.G.'s largest distance from where the turn began
  int replans = 0;
  double max_offset = 0.0;             // m, of the C.G. from the bay in the first 10 s
  std::vector<CommandSource> sources;  // the part that made the commands, each change once
};

OutOfTheRoom DriveOutOfBay05(const map::WorldMap& world, bool turn_in_place) {
  CoordinatorSettings settings;
  settings.turn_in_place = turn_in_place;
  // Without the turn, the MPC alone: no exact tracking of the door's tight stretch either.
  settings.tight_tracking = turn_in_place;
  Coordinator c(world, settings);
  c.AddRobot("bed", RobotModel::Bed());
  const Pose2 bay = world.facility().FindPlace("bay_05")->pose;
  EXPECT_TRUE(c.SendTo("bed", bay, Pose2{45.0, 17.45, 0.0}).ok());
  RobotObservation obs{"bed", controller::State::Zero(), controller::Input::Zero()};
  obs.state << bay.x, bay.y, bay.heading, 0.0, 0.0;
  const RobotModel model = RobotModel::Bed();
  OutOfTheRoom out;
  controller::State turn_start = obs.state;
  bool was_turning = false;
  for (int cycle = 0; cycle < 900; ++cycle) {
    c.BeginCycle(TimeAt(0.1 * cycle), std::span(&obs, 1), {});
    for (std::size_t k = 0; k < c.num_solves(); ++k) c.SolveOne(k);
    const RobotCommand cmd = c.EndCycle().at(0);
    EXPECT_EQ(cmd.predicted.size(), 20u);
    const bool turning = cmd.activity == Activity::kTurning;
    if (out.sources.empty() || out.sources.back() != cmd.source) out.sources.push_back(cmd.source);
    EXPECT_EQ(c.Robot("bed")->source, cmd.source);  // the robot's view reports it too
    if (turning) {
      EXPECT_EQ(cmd.source, CommandSource::kTurnInPlace);
      ++out.turning_cycles;
      if (!was_turning) turn_start = obs.state;
      out.turn_translation =
          std::max(out.turn_translation,
                   std::hypot(obs.state[0] - turn_start[0], obs.state[1] - turn_start[1]));
      EXPECT_EQ(c.Robot("bed")->activity, Activity::kTurning);
    }
    was_turning = turning;
    obs.previous_input = cmd.input;
    obs.state = controller::IntegrateRk4(model.geometry, obs.state, cmd.input, 0.1, 10);
    out.time = 0.1 * (cycle + 1);
    out.replans = c.Robot("bed")->replans;
    if (out.time <= 10.0) {
      out.max_offset =
          std::max(out.max_offset, std::hypot(obs.state[0] - bay.x, obs.state[1] - bay.y));
    }
    if (c.Robot("bed")->activity == Activity::kArrived) {
      out.arrived = true;
      break;
    }
  }
  return out;
}

TEST_F(CoordinatorApi, ABedTurnsInPlaceInItsBayAndLeavesTheRoom) {
  const OutOfTheRoom out = DriveOutOfBay05(*world_, true);
  std::printf(
      "out of bay_05 to the corridor: arrived %d in %.1f s, %d cycles turning, C.G. moved "
      "%.3f m while turning\n",
      out.arrived, out.time, out.turning_cycles, out.turn_translation);
  EXPECT_TRUE(out.arrived);
  // 43 s with the MPC through the door; 55 s with the door's tight stretch tracked exactly at
  // 0.25 m/s (TrackSettings::speed).
  EXPECT_LT(out.time, 60.0);
  EXPECT_EQ(out.replans, 0);  // it never strayed from its route
  // 157 degrees at 0.35 rad/s with its ramps (about 8.9 s) and the steering in and out (1.2 s).
  EXPECT_GT(out.turning_cycles, 80);
  EXPECT_LT(out.turning_cycles, 130);
  EXPECT_LT(out.turn_translation, 0.05);
  // The policy's parts in turn: the turn in the bay, the tracker through the door's tight
  // stretch, the MPC along the corridor; then it holds at its goal.
  std::vector<std::string> names;
  for (const CommandSource s : out.sources) names.push_back(ToString(s));
  const auto at = [&](const char* name) {
    return std::find(names.begin(), names.end(), name) - names.begin();
  };
  ASSERT_LT(at("turn_in_place"), static_cast<long>(names.size()))
      << ::testing::PrintToString(names);
  ASSERT_LT(at("tracker"), static_cast<long>(names.size())) << ::testing::PrintToString(names);
  ASSERT_LT(at("mpc"), static_cast<long>(names.size())) << ::testing::PrintToString(names);
  EXPECT_LT(at("turn_in_place"), at("tracker")) << ::testing::PrintToString(names);
  EXPECT_LT(at("tracker"), at("mpc")) << ::testing::PrintToString(names);
  EXPECT_EQ(names.back(), "hold") << ::testing::PrintToString(names);
}

// Without the manoeuvre (the MPC alone) the bed crabs off its route in the bay (1.8 m within
// 10 s) until it strays beyond replan_offset and is given a new route from where it ended up:
// it gets out 26 s later than with the turn, after a replan.
TEST_F(CoordinatorApi, WithoutTheTurnInPlaceTheBedCrabsOffItsRoute) {
  const OutOfTheRoom out = DriveOutOfBay05(*world_, false);
  std::printf("without: arrived %d in %.1f s, %d replans, %.2f m off the bay after 10 s\n",
              out.arrived, out.time, out.replans, out.max_offset);
  EXPECT_EQ(out.turning_cycles, 0);
  EXPECT_GE(out.replans, 1);
  EXPECT_GT(out.max_offset, 1.0);
  // Neither the turn nor the tracker: the MPC made every command while it drove.
  for (const CommandSource s : out.sources) {
    EXPECT_TRUE(s == CommandSource::kMpc || s == CommandSource::kHold) << ToString(s);
  }
}

// --- The issue's multi-robot scenarios, closed loop -----------------------------------------
// Each runs as `wardfleet scenario run FILE --json --out DIR`, the interface outside checks use, in
// a process of its own: OMPL seeds every roadmap from one process-wide sequence, so a scenario's
// routes (and with them its outcome) would otherwise depend on which tests ran before it.

// A hall 8 m square and a dead-end link 2.2 m wide and 12 m long off its east side (the issue's
// link: a bed cannot turn round in it).
map::Facility HallWithADeadEnd() {
  return map::ParseFacility(R"(name: hall_with_a_dead_end
outline: [[-0.3, -0.3], [20.3, -0.3], [20.3, 8.3], [-0.3, 8.3]]
walls:
  - {name: outer, points: [[8.15, 5.25], [8.15, 8.15], [-0.15, 8.15], [-0.15, -0.15], [8.15, -0.15], [8.15, 2.75], [20.15, 2.75], [20.15, 5.25], [8.15, 5.25]], thickness: 0.3}
zones:
  - {name: link, polygon: [[8, 2.9], [20, 2.9], [20, 5.1], [8, 5.1]]}
places:
  - {name: hall, kind: parking, pose: {x: 4, y: 4, heading_deg: 180}}
)",
                            "dead end test");
}

struct OutOfTheDeadEnd {
  bool arrived = false;
  double time = 0.0;
  bool rear_led = false;
  double min_wheel_speed = 0.0;  // m/s, the robot's own (front first)
};

// The bed at the end of the link facing its end wall (it drove in head first), sent to the hall
// facing west, driven with the robot's own description of its state (RK4) for at most 150 s.
OutOfTheDeadEnd DriveOutOfTheDeadEnd(CoordinatorSettings settings, Lead lead) {
  const map::WorldMap world(HallWithADeadEnd());
  Coordinator c(world, settings);
  c.AddRobot("bed", RobotModel::Bed());
  const Pose2 end{18.0, 4.0, 0.0};
  RouteEnds ends;
  ends.lead = lead;
  EXPECT_TRUE(c.SendTo("bed", end, world.facility().FindPlace("hall")->pose, ends).ok());
  RobotObservation obs{"bed", controller::State::Zero(), controller::Input::Zero()};
  obs.state << end.x, end.y, end.heading, 0.0, 0.0;
  const RobotModel model = RobotModel::Bed();
  OutOfTheDeadEnd out;
  out.rear_led = c.Robot("bed")->rear_leads;
  for (int cycle = 0; cycle < 1500; ++cycle) {
    c.BeginCycle(TimeAt(0.1 * cycle), std::span(&obs, 1), {});
    for (std::size_t k = 0; k < c.num_solves(); ++k) c.SolveOne(k);
    const RobotCommand cmd = c.EndCycle().at(0);
    obs.previous_input = cmd.input;
    obs.state = controller::IntegrateRk4(model.geometry, obs.state, cmd.input, 0.1, 10);
    out.min_wheel_speed =
        std::min({out.min_wheel_speed, obs.state[controller::kVf], obs.state[controller::kVr]});
    out.time = 0.1 * (cycle + 1);
    if (c.Robot("bed")->activity == Activity::kArrived) {
      out.arrived = true;
      // At the hall in its own description: facing west, head first as the place says.
      EXPECT_NEAR(controller::WrapAngle(obs.state[controller::kTheta] - M_PI), 0.0, 0.25);
      break;
    }
  }
  return out;
}

// A symmetric bed that drove head first into a dead end drives out foot first at full speed; with
// its front made to lead it creeps backwards at Eq. (25)'s eta_min (-0.1 m/s) and does not get
// out in 150 s (the issue's bed stood after 4.2 m).
TEST(EitherEndLeading, ABedDrivesOutOfADeadEndFootFirst) {
  CoordinatorSettings either;
  either.either_end_leads = true;
  const OutOfTheDeadEnd out = DriveOutOfTheDeadEnd(either, Lead::kEither);
  std::printf("out of the dead end: arrived %d in %.1f s, rear led %d, least wheel speed %.2f\n",
              out.arrived, out.time, out.rear_led, out.min_wheel_speed);
  EXPECT_TRUE(out.rear_led);
  EXPECT_TRUE(out.arrived);
  EXPECT_LT(out.time, 60.0);
  EXPECT_LT(out.min_wheel_speed, -0.5);  // its own wheels roll backwards, fast

  const OutOfTheDeadEnd front = DriveOutOfTheDeadEnd(either, Lead::kFront);
  EXPECT_FALSE(front.rear_led);
  EXPECT_FALSE(front.arrived);
  EXPECT_GE(front.min_wheel_speed, -0.1 - 0.02);
  CoordinatorSettings paper;
  paper.either_end_leads = false;
  EXPECT_FALSE(DriveOutOfTheDeadEnd(paper, Lead::kEither).rear_led);
}

// Where the front leads as quickly (out of a bay, along a corridor), it leads: the rear leads only
// when that is quicker by lead_switch_gain; and a robot whose modules differ never leads rear
// first.
TEST(EitherEndLeading, TheFrontLeadsUnlessTheRearIsQuicker) {
  const map::WorldMap world(map::DefaultFacility());
  CoordinatorSettings either;
  either.either_end_leads = true;
  Coordinator c(world, either);
  c.AddRobot("bed", RobotModel::Bed());
  RobotModel lopsided = RobotModel::Bed();
  lopsided.geometry.l_r = lopsided.geometry.l_f - 0.3;
  lopsided.either_end_leads = controller::EitherEndMayLead(lopsided.geometry);
  EXPECT_FALSE(lopsided.either_end_leads);
  c.AddRobot("odd", lopsided);
  const Pose2 a{20.0, 17.45, 0.0}, b{40.0, 17.45, 0.0};
  ASSERT_TRUE(c.SendTo("bed", a, b).ok());
  EXPECT_FALSE(c.Robot("bed")->rear_leads);
  // Facing west, sent 20 m east to stand facing west: its rear leads (head first it would turn
  // round twice, or creep backwards 20 m).
  const Pose2 west{20.0, 17.45, M_PI}, west_at_b{40.0, 17.45, M_PI};
  ASSERT_TRUE(c.SendTo("bed", west, west_at_b).ok());
  EXPECT_TRUE(c.Robot("bed")->rear_leads);
  // Its view gives its goal in its own description.
  ASSERT_TRUE(c.Robot("bed")->goal);
  EXPECT_NEAR(controller::WrapAngle(c.Robot("bed")->goal->heading - M_PI), 0.0, 1e-9);
  // Facing west, sent to face east: it turns round either way, and the front leads.
  ASSERT_TRUE(c.SendTo("bed", west, b).ok());
  EXPECT_FALSE(c.Robot("bed")->rear_leads);
  // Rear first on demand, front first on demand.
  ASSERT_TRUE(c.SendTo("bed", a, b, RouteEnds{{}, {}, Lead::kRear}).ok());
  EXPECT_TRUE(c.Robot("bed")->rear_leads);
  ASSERT_TRUE(c.SendTo("bed", west, west_at_b, RouteEnds{{}, {}, Lead::kFront}).ok());
  EXPECT_FALSE(c.Robot("bed")->rear_leads);
  c.SendTo("odd", west, west_at_b, RouteEnds{{}, {}, Lead::kRear});
  EXPECT_FALSE(c.Robot("odd")->rear_leads);
  EXPECT_STREQ(ToString(Lead::kRear), "rear");
}

struct FleetRun {
  nlohmann::json summary;
  std::string csv;  // NAME_fleet.csv
};

FleetRun RunScenarioProcess(const std::string& name) {
  const std::filesystem::path out =
      std::filesystem::temp_directory_path() / ("wardfleet_fleet_test_" + name);
  std::filesystem::remove_all(out);
  const std::string cmd = std::string(WARDFLEET_BINARY) + " scenario run " +
                          ScenarioPath(name + ".yaml") + " --json --out " + out.string();
  FleetRun run;
  std::string text;
  FILE* p = popen(cmd.c_str(), "r");
  if (p == nullptr) return run;
  std::array<char, 4096> buf;
  while (std::fgets(buf.data(), buf.size(), p) != nullptr) text += buf.data();
  EXPECT_EQ(pclose(p), 0) << cmd;
  run.summary = nlohmann::json::parse(text, nullptr, false);
  std::ifstream csv(out / (name + "_fleet.csv"));
  run.csv.assign(std::istreambuf_iterator<char>(csv), std::istreambuf_iterator<char>());
  return run;
}

void ExpectNoContact(const nlohmann::json& s) {
  EXPECT_EQ(s.at("collisions"), 0);
  for (const auto& e : s.at("collision_events")) ADD_FAILURE() << "collision: " << e;
  EXPECT_GT(s.at("min_clearance_walls").get<double>(), 0.0);
}

TEST(FleetScenarios, TwoBedsMeetHeadOnInTheMainCorridorAndPass) {
  const FleetRun run = RunScenarioProcess("fleet_head_on_corridor");
  const nlohmann::json& s = run.summary;
  ASSERT_TRUE(s.is_object()) << "no JSON summary";
  ExpectNoContact(s);
  EXPECT_EQ(s.at("goals_reached"), 2);
  EXPECT_GT(s.at("min_clearance_robots").get<double>(), 0.2);
  for (const auto& r : s.at("robots")) {
    EXPECT_TRUE(r.at("reached").get<bool>()) << r.at("id");
    EXPECT_GT(r.at("keep_right_steps").get<int>(), 0) << r.at("id");  // the rule was used
  }
}

TEST(FleetScenarios, ABedOvertakesASlowPerson) {
  const FleetRun run = RunScenarioProcess("fleet_overtake_person");
  const nlohmann::json& s = run.summary;
  ASSERT_TRUE(s.is_object()) << "no JSON summary";
  ExpectNoContact(s);
  ASSERT_EQ(s.at("robots").size(), 1u);
  EXPECT_TRUE(s.at("robots")[0].at("reached").get<bool>());
  EXPECT_GT(s.at("min_clearance_people").get<double>(), 0.2);
  // Overtaken, not followed: 21 m at the person's 0.4 m/s would take over 50 s.
  EXPECT_LT(s.at("robots")[0].at("time_to_goal").get<double>(), 40.0);
}

TEST(FleetScenarios, FourRobotsAtAJunctionAllArriveWithoutTouching) {
  const FleetRun run = RunScenarioProcess("fleet_intersection_four");
  const nlohmann::json& s = run.summary;
  ASSERT_TRUE(s.is_object()) << "no JSON summary";
  ExpectNoContact(s);
  EXPECT_EQ(s.at("goals_reached"), 4);
  EXPECT_GT(s.at("min_clearance_robots").get<double>(), 0.2);
  EXPECT_NE(run.csv.find(",yield:"), std::string::npos);  // the right-of-way rule decided something
}

}  // namespace
}  // namespace wardfleet::fleet
