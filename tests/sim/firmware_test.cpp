// The simulated robot's firmware and plant (sim/robot_sim.hpp): the watchdog's timing and braking
// distance, resuming, out-of-order discards, validity on the robot's own clock, no backlog replay,
// rejected commands, and where robots are placed.

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

#include "wardfleet/sim/robot_sim.hpp"

namespace wardfleet::sim {
namespace {

Command Cmd(std::uint64_t seq, double a, std::uint32_t valid_for_ms = 200) {
  return {seq, a, a, 0.0, 0.0, valid_for_ms};
}

RobotParams Quiet(RobotParams p) {
  p.encoder_noise = 0.0;
  return p;
}

// Drives the robot at 10 Hz with accelerating commands up to ~speed, from process time 0.
double DriveUpTo(SimRobot& robot, double speed, std::uint64_t* seq, double* t) {
  while (0.5 * (robot.v_f() + robot.v_r()) < speed) {
    robot.Deliver({Cmd(++*seq, 1.0)}, *t);
    *t += 0.1;
    robot.Advance(*t);
  }
  return 0.5 * (robot.v_f() + robot.v_r());
}

// The simulated robot is the catalogue's (controller/robot_catalogue.hpp), with firmware defaults.
TEST(RobotParamsTest, GeometryAndBrakingAreTheCatalogues) {
  for (const RobotKind kind : {RobotKind::kBed, RobotKind::kCart}) {
    const RobotParams p = RobotParams::Of(kind);
    const controller::RobotSpec& spec = controller::Spec(kind);
    EXPECT_EQ(p.kind, kind);
    EXPECT_DOUBLE_EQ(p.geometry.length, spec.geometry.length) << ToString(kind);
    EXPECT_DOUBLE_EQ(p.geometry.width, spec.geometry.width) << ToString(kind);
    EXPECT_DOUBLE_EQ(p.geometry.l_f, spec.geometry.l_f) << ToString(kind);
    EXPECT_DOUBLE_EQ(p.geometry.l_r, spec.geometry.l_r) << ToString(kind);
    EXPECT_DOUBLE_EQ(p.emergency_deceleration, spec.emergency_deceleration) << ToString(kind);
    EXPECT_NO_THROW(p.Validate());
  }
}

TEST(Firmware, WatchdogBrakesWithin04SecondsAndStopsWithinTheEmergencyDistance) {
  for (const RobotParams& params : {Quiet(RobotParams::Bed()), Quiet(RobotParams::Cart())}) {
    SimRobot robot("robot_1", params, {0.0, 0.0, 0.0}, 12.5, 1);
    std::uint64_t seq = 0;
    double t = 0.0;
    const double v0 = DriveUpTo(robot, 1.2, &seq, &t);
    const double last_command = t - 0.1;
    const controller::Pose2 before = robot.pose();
    double braking_at = -1.0;
    while (t < last_command + 10.0) {
      t += 0.01;
      robot.Advance(t);
      if (braking_at < 0 && robot.firmware().mode() == Mode::kWatchdogBraking) braking_at = t;
    }
    ASSERT_GT(braking_at, 0.0) << ToString(params.kind);
    EXPECT_LE(braking_at - last_command, 0.4) << ToString(params.kind);
    EXPECT_GE(braking_at - last_command, 0.3 - 1e-9) << ToString(params.kind);
    EXPECT_EQ(robot.v_f(), 0.0);
    EXPECT_EQ(robot.v_r(), 0.0);
    // From the last command: 0.3 s at (at most) v0 until the watchdog, then v0^2 / (2 a_em).
    const double stop = v0 * 0.3 + v0 * v0 / (2.0 * params.emergency_deceleration);
    const double driven = std::hypot(robot.pose().x - before.x, robot.pose().y - before.y);
    EXPECT_LE(driven, stop + 0.05) << ToString(params.kind);
    EXPECT_GE(driven, v0 * v0 / (2.0 * params.emergency_deceleration) - 0.05);
    EXPECT_EQ(robot.firmware().mode(), Mode::kWatchdogBraking);  // until a new command
    robot.Deliver({Cmd(++seq, 0.5)}, t);
    robot.Advance(t + 0.05);
    EXPECT_EQ(robot.firmware().mode(), Mode::kDriving);
    EXPECT_GT(robot.v_f(), 0.0);
    EXPECT_NEAR(robot.firmware().LongestCommandGap(robot.Clock(t)), t - last_command, 1e-6);
  }
}

TEST(Firmware, DiscardsCommandsThatAreNotNewer) {
  Firmware fw(RobotParams::Bed());
  EXPECT_EQ(fw.Receive(Cmd(5, 0.5), 100.0), Verdict::kApplied);
  std::string why;
  EXPECT_EQ(fw.Receive(Cmd(4, -0.5), 100.05, &why), Verdict::kStale);
  EXPECT_NE(why.find("4 is not newer than 5"), std::string::npos) << why;
  EXPECT_EQ(fw.Receive(Cmd(5, -0.5), 100.06), Verdict::kStale);
  EXPECT_EQ(fw.stale(), 2);
  EXPECT_EQ(fw.last_command()->seq, 5u);
  EXPECT_DOUBLE_EQ(fw.Demand(100.07).a_f, 0.5);  // still the first one
}

TEST(Firmware, ValidityCountsOnItsOwnClockFromReceipt) {
  // The robot's clock reads 5000 s; the command's validity (150 ms) runs from its receipt there.
  Firmware fw(RobotParams::Bed());
  ASSERT_EQ(fw.Receive(Cmd(1, 0.8, 150), 5000.0), Verdict::kApplied);
  EXPECT_DOUBLE_EQ(fw.Demand(5000.149).a_f, 0.8);
  const ActuatorDemand expired = fw.Demand(5000.151);
  EXPECT_EQ(expired.mode, Mode::kDriving);  // not yet the watchdog (0.3 s)
  EXPECT_FALSE(expired.brake);
  EXPECT_DOUBLE_EQ(expired.a_f, 0.0);  // but no longer applying it
  EXPECT_TRUE(expired.hold_steering);
  EXPECT_EQ(fw.Demand(5000.3).mode, Mode::kWatchdogBraking);
  // A validity longer than the watchdog is cut short by it.
  Firmware long_one(RobotParams::Bed());
  long_one.Receive(Cmd(1, 0.8, 2000), 10.0);
  EXPECT_EQ(long_one.Demand(10.31).mode, Mode::kWatchdogBraking);
}

TEST(Firmware, AppliesOnlyTheNewestOfABacklog) {
  Firmware fw(RobotParams::Bed());
  fw.Receive(Cmd(1, 0.2), 0.0);
  // A reconnect delivers five at once: only seq 7 is applied, none of the others ever.
  const std::vector<Command> backlog = {Cmd(3, 0.3), Cmd(7, 0.7), Cmd(4, 0.4), Cmd(5, 0.5),
                                        Cmd(6, 0.6)};
  EXPECT_EQ(fw.ReceiveNewest(backlog, 2.0), Verdict::kApplied);
  EXPECT_EQ(fw.last_command()->seq, 7u);
  EXPECT_EQ(fw.superseded(), 4);
  EXPECT_EQ(fw.applied(), 2);
  EXPECT_DOUBLE_EQ(fw.Demand(2.05).a_f, 0.7);
  // The gap the watchdog saw: 2 s between seq 1 and seq 7.
  EXPECT_NEAR(fw.LongestCommandGap(2.05), 2.0, 1e-12);
  // The rest arriving late changes nothing.
  EXPECT_EQ(fw.Receive(Cmd(6, 0.6), 2.1), Verdict::kStale);
}

TEST(Firmware, RejectsNonFiniteAndOutOfRangeCommandsNamingTheField) {
  Firmware fw(RobotParams::Bed());
  std::string why;
  Command nan = Cmd(1, 0.1);
  nan.delta_r = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(fw.Receive(nan, 0.0, &why), Verdict::kInvalid);
  EXPECT_NE(why.find("delta_r is nan"), std::string::npos) << why;
  Command wide = Cmd(2, 0.1);
  wide.delta_f = 2.0;  // beyond pi/2
  EXPECT_EQ(fw.Receive(wide, 0.0, &why), Verdict::kInvalid);
  EXPECT_NE(why.find("delta_f"), std::string::npos) << why;
  EXPECT_EQ(fw.Receive(Cmd(3, 50.0), 0.0, &why), Verdict::kInvalid);
  EXPECT_NE(why.find("a_f"), std::string::npos) << why;
  EXPECT_EQ(fw.Receive(Cmd(4, 0.1, 0), 0.0, &why), Verdict::kInvalid);
  EXPECT_NE(why.find("valid_for_ms"), std::string::npos) << why;
  EXPECT_EQ(fw.invalid(), 4);
  EXPECT_FALSE(fw.last_command().has_value());
  EXPECT_EQ(fw.Demand(0.1).mode, Mode::kIdle);
  // 2 m/s^2 is a controller at its limit, not a broken sender: applied, clamped by the drives.
  EXPECT_EQ(fw.Receive(Cmd(5, 2.0), 0.2), Verdict::kApplied);
}

TEST(SimRobot, ActuatorsClampAccelerationSteeringRateAndSpeed) {
  SimRobot robot("robot_1", Quiet(RobotParams::Bed()), {0.0, 0.0, 0.0}, 0.0, 1);
  Command c = Cmd(1, 5.0, 100);  // beyond the 1 m/s^2 clamp
  c.delta_f = 1.0;
  robot.Deliver({c}, 0.0);
  robot.Advance(0.1);
  EXPECT_NEAR(robot.v_f(), 0.1, 1e-9);       // 1 m/s^2 for 0.1 s
  EXPECT_NEAR(robot.delta_f(), 0.26, 1e-9);  // 0.26 rad per 0.1 s
  std::uint64_t seq = 1;
  double t = 0.1;
  for (int i = 0; i < 30; ++i) {
    robot.Deliver({Cmd(++seq, 1.0)}, t);
    t += 0.1;
    robot.Advance(t);
  }
  EXPECT_DOUBLE_EQ(robot.v_f(), 1.4);
  EXPECT_DOUBLE_EQ(robot.v_r(), 1.4);
}

TEST(SimRobot, OdometryEchoesTheCommandOnTheRobotsClockWithSeededNoise) {
  SimRobot a("robot_1", RobotParams::Cart(), {0.0, 0.0, 0.0}, -7.0, 42);
  SimRobot b("robot_1", RobotParams::Cart(), {0.0, 0.0, 0.0}, -7.0, 42);
  for (SimRobot* r : {&a, &b}) {
    r->Deliver({Cmd(9, 0.5)}, 0.005);
    r->Advance(0.02);
  }
  const OdometryReading ra = a.Measure(), rb = b.Measure();
  EXPECT_EQ(ra.last_command_seq, 9u);
  EXPECT_NEAR(ra.last_command_applied, 0.005 - 7.0, 1e-9);
  EXPECT_NEAR(ra.stamp, 0.02 - 7.0, 1e-9);
  EXPECT_EQ(ra.mode, Mode::kDriving);
  EXPECT_DOUBLE_EQ(ra.v_f, rb.v_f);  // same seed, same noise
  EXPECT_NE(ra.v_f, a.v_f());        // but noise there is
}

TEST(PlanRobots, DefaultsAndSpecsAndBadInput) {
  const map::Facility& ward = map::DefaultFacility();
  const auto robots = PlanRobots(ward, 5, {});
  ASSERT_EQ(robots.size(), 5u);
  const std::string kinds[] = {"bed", "cart", "bed", "bed", "cart"};
  for (std::size_t i = 0; i < robots.size(); ++i) {
    EXPECT_EQ(robots[i].id, "robot_" + std::to_string(i + 1));
    EXPECT_EQ(ToString(robots[i].params.kind), kinds[i]) << i;
    const map::Place* place = ward.FindPlace(robots[i].place);
    ASSERT_NE(place, nullptr);
    EXPECT_TRUE(place->kind == map::PlaceKind::kParking || place->kind == map::PlaceKind::kCharger);
  }
  const RobotSpec spec = ParseRobotSpec("robot_1=cart@parking_01");
  const auto mixed = PlanRobots(ward, 2, std::span(&spec, 1));
  ASSERT_EQ(mixed.size(), 2u);
  EXPECT_EQ(mixed[0].place, "parking_01");
  EXPECT_EQ(mixed[1].id, "robot_2");
  EXPECT_NE(mixed[1].place, "parking_01");
  const RobotSpec unknown = ParseRobotSpec("robot_1=bed@parking_99");
  try {
    PlanRobots(ward, -1, std::span(&unknown, 1));
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("parking_99"), std::string::npos) << e.what();
  }
  EXPECT_THROW(ParseRobotSpec("robot_1=boat@lift_a"), std::invalid_argument);
  EXPECT_THROW(ParseRobotSpec("robot_1@lift_a"), std::invalid_argument);
  EXPECT_THROW(ParseRobotSpec(std::string(65, 'r') + "=bed@lift_a"), std::invalid_argument);
}

// A server localises a robot only where an ISN sees it: by default sim starts its robots there,
// before any place no ISN sees, whatever the place's kind (issue 15: on the ward of session 12 the
// depot alcoves were seen by none, and robots started there were never localised).
TEST(PlanRobots, DefaultPlacesAreSeenByAnIsnFirst) {
  map::Facility ward = map::DefaultFacility();
  for (map::IsnMount& isn : ward.isns) isn.fov_y = 70.0 * std::numbers::pi / 180.0;
  const auto seen = [&](const RobotSetup& r) {
    const map::Place* p = ward.FindPlace(r.place);
    return ward.SeenByIsn(controller::Vec2(p->pose.x, p->pose.y));
  };
  const auto robots = PlanRobots(ward, 3, {});
  ASSERT_EQ(robots.size(), 3u);
  for (const RobotSetup& r : robots) {
    EXPECT_TRUE(r.seen) << r.place;
    EXPECT_TRUE(seen(r)) << r.place;
    EXPECT_NE(ward.FindPlace(r.place)->kind, map::PlaceKind::kParking) << r.place;
  }
  // No ISN at all: every place is unseen, and the order is the depot first, as before.
  ward.isns.clear();
  const auto blind = PlanRobots(ward, 2, {});
  for (const RobotSetup& r : blind) {
    EXPECT_FALSE(r.seen) << r.place;
    const map::PlaceKind kind = ward.FindPlace(r.place)->kind;
    EXPECT_TRUE(kind == map::PlaceKind::kParking || kind == map::PlaceKind::kCharger) << r.place;
  }
  // On the built-in ward the depot alcoves are seen (isn_03, isn_04, isn_11 to isn_14).
  for (const RobotSetup& r : PlanRobots(map::DefaultFacility(), 6, {})) EXPECT_TRUE(r.seen) << r.place;
}

}  // namespace
}  // namespace wardfleet::sim
