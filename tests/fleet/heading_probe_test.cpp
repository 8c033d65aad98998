// The heading probe (fleet/src/heading_probe.cpp): a robot whose heading the localiser cannot
// tell from its opposite moves a few centimetres along its axis, and the localiser's detections
// resolve it.

#include "wardfleet/fleet/heading_probe.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "wardfleet/controller/model.hpp"

namespace wardfleet::fleet {
namespace {

using controller::Vec2;
using map::PoseEstimate;
using map::RobotLocaliser;
using map::WheelState;

constexpr double kPi = std::numbers::pi;
constexpr double kPeriod = 0.1;

controller::VehicleGeometry Bed() { return controller::VehicleGeometry{}; }

// Runs the probe against the rigid-body model from `truth` (50 Hz steps, a command every 0.1 s)
// while `clear(t)`; returns the final state. `max_speed` gets the highest wheel speed.
controller::State Drive(HeadingProbe& probe, controller::State truth, double seconds,
                        const std::function<bool(double)>& clear, double* max_speed) {
  controller::Input u = controller::Input::Zero();
  const int steps = static_cast<int>(std::round(seconds / 0.02));
  for (int i = 0; i < steps; ++i) {
    const double t = i * 0.02;
    if (i % 5 == 0) {
      u = probe.Command(t, kPeriod, WheelState{truth(3), truth(4), 0.0, 0.0}, clear(t));
    }
    truth = controller::IntegrateRk4(Bed(), truth, u, 0.02, 2);
    *max_speed = std::max({*max_speed, std::abs(truth(3)), std::abs(truth(4))});
  }
  return truth;
}

TEST(HeadingProbe, MovesItsDistanceAlongTheAxisAndStops) {
  HeadingProbe probe(0.0);
  controller::State x;
  x << 5.0, 5.0, 0.7, 0.0, 0.0;
  double vmax = 0.0;
  const controller::State end = Drive(
      probe, x, 10.0, [](double) { return true; }, &vmax);
  EXPECT_EQ(probe.phase(), HeadingProbe::Phase::kDone);
  const double moved = std::hypot(end(0) - 5.0, end(1) - 5.0);
  EXPECT_NEAR(moved, 0.15, 0.02);
  EXPECT_NEAR(probe.travelled(), moved, 0.02);
  // Straight along its heading, at walking pace at most, and at rest at the end.
  EXPECT_NEAR(std::atan2(end(1) - 5.0, end(0) - 5.0), 0.7, 0.01);
  EXPECT_NEAR(end(2), 0.7, 1e-6);
  EXPECT_LE(vmax, 0.1 + 1e-6);
  EXPECT_LT(std::abs(end(3)), 0.01);
}

TEST(HeadingProbe, HoldsWhileItsAxisIsNotClearThenGivesUp) {
  HeadingProbe probe(0.0);
  controller::State x;
  x << 5.0, 5.0, 0.0, 0.0, 0.0;
  double vmax = 0.0;
  Drive(
      probe, x, 19.5, [](double) { return false; }, &vmax);
  EXPECT_EQ(probe.phase(), HeadingProbe::Phase::kWaiting);
  EXPECT_EQ(vmax, 0.0);
  Drive(
      probe, x, 0.6, [](double) { return false; }, &vmax);  // its clock starts again at 0
  EXPECT_EQ(probe.phase(), HeadingProbe::Phase::kWaiting);
  EXPECT_EQ(probe.Command(20.0, kPeriod, WheelState{}, false), controller::Input::Zero());
  EXPECT_EQ(probe.phase(), HeadingProbe::Phase::kGaveUp);
  EXPECT_TRUE(probe.finished());
}

TEST(HeadingProbe, BrakesWhenSomeoneComesIntoItsSweepAndGoesOnAfter) {
  HeadingProbe probe(0.0);
  controller::State x;
  x << 5.0, 5.0, 0.0, 0.0, 0.0;
  double vmax = 0.0;
  // Moving at 0.1 m/s after 1 s; blocked from 1.0 to 3.0 s.
  const controller::State mid = Drive(
      probe, x, 1.0, [](double) { return true; }, &vmax);
  EXPECT_GT(mid(3), 0.05);
  const controller::Input brake =
      probe.Command(1.0, kPeriod, WheelState{mid(3), mid(4), 0.0, 0.0}, false);
  EXPECT_LT(brake(controller::kAf), 0.0);
  EXPECT_EQ(probe.phase(), HeadingProbe::Phase::kWaiting);
  const controller::State held = Drive(
      probe, mid, 2.0, [](double) { return false; }, &vmax);
  EXPECT_LT(std::abs(held(3)), 1e-6);
  const controller::State end = Drive(
      probe, held, 8.0, [](double) { return true; }, &vmax);
  EXPECT_EQ(probe.phase(), HeadingProbe::Phase::kDone);
  EXPECT_NEAR(end(0) - 5.0, 0.15, 0.02);
}

TEST(HeadingProbe, ItsSweepIsTheFootprintStretchedBothWaysAlongTheAxis) {
  const controller::Pose2 pose{2.0, 3.0, kPi / 2};
  const controller::ConvexPolygon sweep = ProbeSweep(pose, 2.6, 1.0, 0.15);
  EXPECT_TRUE(sweep.Contains({2.0, 3.0 + 1.3 + 0.14}));
  EXPECT_TRUE(sweep.Contains({2.0, 3.0 - 1.3 - 0.14}));
  EXPECT_FALSE(sweep.Contains({2.0, 3.0 + 1.3 + 0.16}));
  EXPECT_FALSE(sweep.Contains({2.0 + 0.51, 3.0}));
}

TEST(HeadingProbe, InvalidSettingsAreNamed) {
  HeadingProbeSettings s;
  s.distance = 0.0;
  try {
    HeadingProbe probe(0.0, s);
    FAIL() << "accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(),
                 "HeadingProbeSettings.distance = 0 is out of range: expected (0, 0.5] m");
  }
  s = {};
  s.max_wait = std::nan("");
  EXPECT_THROW(HeadingProbe(0.0, s), std::invalid_argument);
}

// A bed standing away from any place, the first detection's box heading pointing backwards: the
// localiser reports an ambiguous heading (and the wrong one); the probe's few centimetres resolve
// it to the right one.
TEST(HeadingProbe, ResolvesTheLocalisersAmbiguousHeading) {
  const double heading = 0.5;
  RobotLocaliser loc(Bed());
  std::mt19937 rng(11);
  std::normal_distribution<double> noise(0.0, 0.03);
  std::bernoulli_distribution flip(0.5);
  controller::State truth;
  truth << 5.0, 5.0, heading, 0.0, 0.0;
  const auto detect = [&](double t, bool flipped) {
    loc.AddDetection(t, Vec2(truth(0) + noise(rng), truth(1) + noise(rng)),
                     Eigen::Matrix2d::Identity() * 0.03 * 0.03,
                     controller::WrapAngle(truth(2) + (flipped ? kPi : 0.0)));
  };
  double t = 0.0;
  for (int i = 0; i < 20; ++i, t += 0.1) {  // 2 s standing
    loc.AddOdometry(t, WheelState{});
    detect(t, i == 0 || flip(rng));
    loc.AdvanceTo(t);
  }
  PoseEstimate e = loc.EstimateAt(t);
  ASSERT_TRUE(e.heading_ambiguous);
  EXPECT_FALSE(e.heading_resolved);
  EXPECT_NEAR(std::abs(controller::WrapAngle(e.pose.heading - heading)), kPi, 0.1);

  HeadingProbe probe(t);
  controller::Input u = controller::Input::Zero();
  double travelled_when_resolved = -1.0;
  for (int i = 0; i < 500 && !probe.finished(); ++i) {
    if (i % 5 == 0) {
      e = loc.EstimateAt(t);
      if (!e.heading_ambiguous) {
        travelled_when_resolved = std::hypot(truth(0) - 5.0, truth(1) - 5.0);
        break;
      }
      u = probe.Command(t, kPeriod, e.wheels, true);
    }
    truth = controller::IntegrateRk4(Bed(), truth, u, 0.02, 2);
    t += 0.02;
    loc.AddOdometry(t, WheelState{truth(3), truth(4), 0.0, 0.0});
    if (i % 5 == 4) detect(t, flip(rng));
    loc.AdvanceTo(t);
  }
  ASSERT_GE(travelled_when_resolved, 0.0) << "not resolved; probe " << ToString(probe.phase());
  EXPECT_LE(travelled_when_resolved, 0.15);
  EXPECT_TRUE(e.heading_resolved);
  EXPECT_NEAR(controller::WrapAngle(e.pose.heading - heading), 0.0, 0.1);
}

TEST(HeadingProbe, AHeadingFromThePlaceItStandsAtIsNotAmbiguous) {
  RobotLocaliser loc(Bed());
  loc.AddOdometry(0.0, WheelState{});
  loc.AddDetection(0.0, Vec2(5.0, 5.0), Eigen::Matrix2d::Identity() * 0.03 * 0.03, 0.5 + kPi, 0.5);
  loc.AdvanceTo(1.0);
  const PoseEstimate e = loc.EstimateAt(1.0);
  EXPECT_FALSE(e.heading_resolved);
  EXPECT_FALSE(e.heading_ambiguous);
  EXPECT_NEAR(e.pose.heading, 0.5, 1e-9);
}

}  // namespace
}  // namespace wardfleet::fleet
