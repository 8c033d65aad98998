// Per-robot localisation (map/src/localisation.cpp): detections (3 cm noise, pi-ambiguous box
// heading) fused with wheel odometry through the rigid-body model; and the prediction forward.

#include "wardfleet/map/localisation.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "wardfleet/controller/model.hpp"

namespace wardfleet::map {
namespace {

constexpr double kPi = std::numbers::pi;

controller::VehicleGeometry Bed() { return controller::VehicleGeometry{}; }

// A bed driving a gentle left curve from (5, 5) heading `heading0`; odometry at 50 Hz (1 cm/s
// encoder noise), detections at 10 Hz (3 cm position noise, box heading flipped by pi at random).
struct Drive {
  controller::State truth;
  controller::Input u;
  std::mt19937 rng{7};
  std::normal_distribution<double> pos_noise{0.0, 0.03};
  std::normal_distribution<double> enc_noise{0.0, 0.01};
  std::bernoulli_distribution flip{0.5};

  explicit Drive(double heading0, double speed, double delta) {
    truth << 5.0, 5.0, heading0, speed, speed;
    u << 0.0, 0.0, delta, -delta;
  }

  // Runs `seconds` feeding `loc`; returns the final time.
  double Run(RobotLocaliser& loc, double t0, double seconds, bool flip_headings = true) {
    double t = t0;
    const int steps = static_cast<int>(std::round(seconds / 0.02));
    for (int i = 1; i <= steps; ++i) {
      truth = controller::IntegrateRk4(Bed(), truth, u, 0.02, 2);
      t = t0 + i * 0.02;
      loc.AddOdometry(t, WheelState{truth(3) + enc_noise(rng), truth(4) + enc_noise(rng), u(2),
                                    u(3)});
      if (i % 5 == 0) {
        const double box = truth(2) + (flip_headings && flip(rng) ? kPi : 0.0);
        loc.AddDetection(t, Vec2(truth(0) + pos_noise(rng), truth(1) + pos_noise(rng)),
                         Eigen::Matrix2d::Identity() * 0.03 * 0.03, controller::WrapAngle(box));
      }
      loc.AdvanceTo(t);
    }
    return t;
  }
};

TEST(Localisation, TracksADrivingBedAndResolvesTheHeading) {
  RobotLocaliser loc(Bed());
  Drive drive(0.3, 1.0, 0.08);
  // The first detection's box heading points backwards (pi off): only the motion can tell.
  loc.AddOdometry(0.0, WheelState{1.0, 1.0, 0.08, -0.08});
  loc.AddDetection(0.0, Vec2(5.0, 5.0), Eigen::Matrix2d::Identity() * 0.03 * 0.03,
                   controller::WrapAngle(0.3 + kPi));
  loc.AdvanceTo(0.0);
  EXPECT_FALSE(loc.initialised());  // held for the reorder window
  loc.AdvanceTo(0.01);
  EXPECT_FALSE(loc.initialised());
  const double t = drive.Run(loc, 0.0, 8.0);
  const PoseEstimate e = loc.EstimateAt(t);
  EXPECT_TRUE(e.heading_resolved);
  EXPECT_NEAR(e.pose.x, drive.truth(0), 0.06);
  EXPECT_NEAR(e.pose.y, drive.truth(1), 0.06);
  EXPECT_NEAR(controller::WrapAngle(e.pose.heading - drive.truth(2)), 0.0, 0.05);
  EXPECT_GT(loc.stats().detections_fused, 70);
  EXPECT_EQ(loc.stats().restarts, 0);
  // The estimate "now" is the posterior (held back by the reorder window) predicted through the
  // odometry: it is no older than the last odometry.
  EXPECT_DOUBLE_EQ(e.t, t);
}

TEST(Localisation, DeadReckonsWhereNoIsnSeesTheRobot) {
  // Regression: the posterior stayed at the last detection while the odometry history (2 s) moved
  // on, so a robot out of the ISNs' sight for longer was predicted with the wrong wheel speeds.
  RobotLocaliser loc(Bed());
  Drive drive(0.0, 0.8, 0.0);
  double t = drive.Run(loc, 0.0, 3.0, false);
  // Unseen for 8 s: 4 s straight on, then 4 s turning left.
  const int steps = 400;
  for (int i = 1; i <= steps; ++i) {
    if (i == 200) drive.u << 0.0, 0.0, 0.15, -0.15;
    drive.truth = controller::IntegrateRk4(Bed(), drive.truth, drive.u, 0.02, 2);
    t += 0.02;
    loc.AddOdometry(t, WheelState{drive.truth(3), drive.truth(4), drive.u(2), drive.u(3)});
    loc.AdvanceTo(t);
  }
  const PoseEstimate e = loc.EstimateAt(t);
  // 8 s of exact odometry: only the position error at the last fix (a few cm) carried along.
  EXPECT_NEAR(e.pose.x, drive.truth(0), 0.1);
  EXPECT_NEAR(e.pose.y, drive.truth(1), 0.1);
  EXPECT_NEAR(controller::WrapAngle(e.pose.heading - drive.truth(2)), 0.0, 0.05);
  EXPECT_GT(e.covariance(0, 0), 1e-3);  // and it knows it is less sure
}

TEST(Localisation, HeadingPriorDecidesWhileStanding) {
  // Standing still: both hypotheses explain the detections equally; the prior (the place's
  // heading) picks one, and nothing resolves.
  for (double prior : {1.0, 1.0 - kPi}) {
    RobotLocaliser loc(Bed());
    for (int i = 0; i <= 20; ++i) {
      const double t = i * 0.1;
      loc.AddOdometry(t, WheelState{});
      loc.AddDetection(t, Vec2(2.0, 3.0), Eigen::Matrix2d::Identity() * 1e-3,
                       i % 2 ? 1.0 : 1.0 - kPi, prior);
      loc.AdvanceTo(t);
    }
    const PoseEstimate e = loc.EstimateAt(2.0);
    EXPECT_FALSE(e.heading_resolved);
    EXPECT_NEAR(controller::WrapAngle(e.pose.heading - prior), 0.0, 0.02) << prior;
  }
}

TEST(Localisation, OutlierIsGatedAndATeleportRestarts) {
  LocaliserSettings settings;
  settings.max_rejections = 3;
  RobotLocaliser loc(Bed(), settings);
  const Eigen::Matrix2d cov = Eigen::Matrix2d::Identity() * 0.03 * 0.03;
  double t = 0.0;
  for (int i = 0; i < 10; ++i, t += 0.1) {
    loc.AddOdometry(t, WheelState{});
    loc.AddDetection(t, Vec2(1.0, 1.0), cov, 0.0, 0.0);
    loc.AdvanceTo(t);
  }
  loc.AddDetection(t, Vec2(3.0, 1.0), cov, 0.0);  // 2 m off: gated
  loc.AdvanceTo(t + 0.1);
  EXPECT_EQ(loc.stats().detections_gated, 1);
  EXPECT_NEAR(loc.EstimateAt(t + 0.1).pose.x, 1.0, 0.01);
  t += 0.1;
  for (int i = 0; i < 4; ++i, t += 0.1) {  // moved by hand: consistently 2 m off
    loc.AddDetection(t, Vec2(3.0, 1.0), cov, 0.0);
    loc.AdvanceTo(t + 0.1);
  }
  EXPECT_EQ(loc.stats().restarts, 1);
  EXPECT_NEAR(loc.EstimateAt(t).pose.x, 3.0, 0.05);
  EXPECT_NEAR(loc.EstimateAt(t).pose.heading, 0.0, 0.05);  // the old heading as the prior
}

TEST(Localisation, LateDetectionsAreReorderedOrDropped) {
  RobotLocaliser loc(Bed());
  const Eigen::Matrix2d cov = Eigen::Matrix2d::Identity() * 1e-4;
  loc.AddOdometry(0.0, WheelState{});
  loc.AddDetection(0.00, Vec2(0.0, 0.0), cov, 0.0);
  loc.AddDetection(0.10, Vec2(0.0, 0.0), cov, 0.0);
  loc.AddDetection(0.05, Vec2(0.0, 0.0), cov, 0.0);  // arrives late, within the window
  loc.AdvanceTo(0.2);
  EXPECT_EQ(loc.stats().detections_late, 0);
  EXPECT_EQ(loc.stats().detections_fused, 2);  // the first one starts the filter
  loc.AddDetection(0.01, Vec2(0.0, 0.0), cov, 0.0);  // older than the posterior
  loc.AdvanceTo(0.3);
  EXPECT_EQ(loc.stats().detections_late, 1);
}

TEST(ClockOffset, LeastLatencyGivesTheOffset) {
  ClockOffset clock(10);
  // Sender clock 100 s behind; latencies 5..30 ms.
  const double lat[] = {0.030, 0.012, 0.005, 0.020, 0.008};
  for (int i = 0; i < 5; ++i) {
    const std::int64_t stamp = static_cast<std::int64_t>((i * 0.1) * 1e9);
    clock.Observe(stamp, i * 0.1 + 100.0 + lat[i]);
  }
  EXPECT_NEAR(clock.offset(), 100.005, 1e-9);
  EXPECT_NEAR(clock.ToServer(1'000'000'000), 101.005, 1e-9);
}

TEST(PredictForward, MatchesTheModelAndHoldsTheSpeedLimits) {
  controller::State x;
  x << 0, 0, 0, 1.0, 1.0;
  controller::Input u;
  u << 1.0, 1.0, 0.0, 0.0;
  // Straight, accelerating at 1 m/s^2 for 0.3 s: x = 0.3 + 0.5 * 0.09 = 0.345, v = 1.3.
  const controller::State a = PredictForward(Bed(), x, u, 0.3, -0.1, 1.4);
  EXPECT_NEAR(a(0), 0.345, 1e-9);
  EXPECT_NEAR(a(3), 1.3, 1e-9);
  // For 1 s the wheels reach the 1.4 m/s limit after 0.4 s and stay there.
  const controller::State b = PredictForward(Bed(), x, u, 1.0, -0.1, 1.4);
  EXPECT_NEAR(b(3), 1.4, 1e-12);
  EXPECT_NEAR(b(0), 1.0 * 0.4 + 0.5 * 0.16 + 1.4 * 0.6, 0.01);
  EXPECT_EQ(PredictForward(Bed(), x, u, 0.0, -0.1, 1.4), x);
}

}  // namespace
}  // namespace wardfleet::map
