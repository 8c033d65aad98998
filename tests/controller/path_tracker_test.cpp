#include "wardfleet/controller/path_tracker.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "wardfleet/controller/model.hpp"

namespace wardfleet::controller {
namespace {

const VehicleGeometry kBed{};

struct TrackRun {
  bool reached = false;
  double seconds = 0.0;
  double worst_offset = 0.0;      // m, from the path (nearest point)
  double worst_heading = 0.0;     // rad, from the nearest point's heading
  double max_bound_excess = 0.0;  // Eq. (24)
  double max_rate_excess = 0.0;   // Eq. (23)
  double min_wheel_speed = 0.0, max_wheel_speed = 0.0;
};

TrackRun Track(const std::vector<ReferencePoint>& path, const MpcSettings& ms = {}) {
  const PathTracker tracker(kBed, ms);
  State x = State::Zero();
  x << path.front().x, path.front().y, path.front().heading, 0.0, 0.0;
  Input u = Input::Zero();
  TrackRun run;
  std::size_t near = 0;
  for (int k = 0; k < 3000; ++k) {
    near = tracker.Nearest(x, path, near, 60);
    const std::span<const ReferencePoint> ahead = std::span(path).subspan(near);
    const Input c = tracker.Command(x, u, ahead, false);
    for (int i = 0; i < kNumInputs; ++i) {
      run.max_bound_excess = std::max({run.max_bound_excess, c[i] - ms.u_max[i], ms.u_min[i] - c[i]});
      const double du = c[i] - u[i];
      run.max_rate_excess =
          std::max({run.max_rate_excess, du - ms.du_max[i] - 1e-12, ms.du_min[i] - du - 1e-12});
    }
    u = c;
    x = IntegrateRk4(kBed, x, u, ms.sample_time, 10);
    run.min_wheel_speed = std::min({run.min_wheel_speed, x[kVf], x[kVr]});
    run.max_wheel_speed = std::max({run.max_wheel_speed, x[kVf], x[kVr]});
    const ReferencePoint& p = path[tracker.Nearest(x, path, near, 60)];
    run.worst_offset = std::max(run.worst_offset, std::hypot(p.x - x[kX], p.y - x[kY]));
    run.worst_heading = std::max(run.worst_heading, std::abs(WrapAngle(p.heading - x[kTheta])));
    const ReferencePoint& end = path.back();
    if (std::hypot(end.x - x[kX], end.y - x[kY]) < 0.05 &&
        std::abs(WrapAngle(end.heading - x[kTheta])) < 0.03) {
      run.reached = true;
      run.seconds = (k + 1) * ms.sample_time;
      break;
    }
  }
  return run;
}

TEST(PathTracker, TheBedShiftsSidewaysWhileKeepingItsHeadingAsIntoADoorAtAnAngle) {
  // 1.46 m to the right over 3 m ahead with the heading held: a motion only a drive that steers
  // both ends can make (the cross corridor to room_20's door, docs/controller.md).
  std::vector<ReferencePoint> path;
  for (int i = 0; i <= 300; ++i) {
    const double s = i / 300.0;
    path.push_back({3.0 * s, -1.46 * s * s * (3.0 - 2.0 * s), 0.0, 0.0, 0.0});
  }
  const TrackRun run = Track(path);
  EXPECT_TRUE(run.reached);
  EXPECT_LT(run.worst_offset, 0.06);
  EXPECT_LT(run.worst_heading, 0.05);
  EXPECT_LE(run.max_bound_excess, 1e-12);
  EXPECT_LE(run.max_rate_excess, 1e-9);
  EXPECT_GE(run.min_wheel_speed, MpcSettings{}.wheel_speed_min - 1e-9);
  EXPECT_LE(run.max_wheel_speed, 0.25 + 1e-9);
}

TEST(PathTracker, ATurnInPlaceThenAheadAndThroughACurve) {
  std::vector<ReferencePoint> path;
  for (int i = 0; i <= 90; ++i) path.push_back({0.0, 0.0, i * M_PI / 180.0, 0.0, 0.0});
  for (int i = 1; i <= 100; ++i) path.push_back({0.0, 0.02 * i, M_PI / 2.0, 0.0, 0.0});
  for (int i = 1; i <= 90; ++i) {  // a quarter circle of 1.5 m to the left
    const double a = i * M_PI / 180.0;
    path.push_back({-1.5 + 1.5 * std::cos(a), 2.0 + 1.5 * std::sin(a), M_PI / 2.0 + a, 0.0, 0.0});
  }
  const TrackRun run = Track(path);
  EXPECT_TRUE(run.reached);
  EXPECT_LT(run.worst_offset, 0.06);
  EXPECT_LT(run.worst_heading, 0.08);
  EXPECT_LE(run.max_bound_excess, 1e-12);
  EXPECT_LE(run.max_rate_excess, 1e-9);
}

TEST(PathTracker, ComfortLimitsSlowItButItStillFollows) {
  MpcSettings ms;
  ms.du_max[kDeltaF] = ms.du_max[kDeltaR] = 0.035;  // 0.35 rad/s
  ms.du_min = -ms.du_max;
  ms.u_max[kAf] = ms.u_max[kAr] = 0.2;
  ms.u_min[kAf] = ms.u_min[kAr] = -0.2;
  std::vector<ReferencePoint> path;
  for (int i = 0; i <= 300; ++i) {
    const double s = i / 300.0;
    path.push_back({3.0 * s, -1.0 * s * s * (3.0 - 2.0 * s), 0.0, 0.0, 0.0});
  }
  const TrackRun run = Track(path, ms);
  EXPECT_TRUE(run.reached);
  EXPECT_LT(run.worst_offset, 0.08);
  EXPECT_LE(run.max_rate_excess, 1e-9);
}

TEST(PathTracker, HeldItBrakesAndPredictMatchesTheSteps) {
  const MpcSettings ms;
  const PathTracker tracker(kBed, ms);
  std::vector<ReferencePoint> path;
  for (int i = 0; i <= 200; ++i) path.push_back({0.02 * i, 0.0, 0.0, 0.0, 0.0});
  State x = State::Zero();
  Input u = Input::Zero();
  for (int k = 0; k < 40; ++k) {
    u = tracker.Command(x, u, path, false);
    x = IntegrateRk4(kBed, x, u, ms.sample_time, 10);
  }
  EXPECT_GT(x[kVf], 0.1);
  const Input c = tracker.Command(x, u, path, false);
  const std::vector<State> predicted = tracker.Predict(x, c, path, 20, false);
  ASSERT_EQ(predicted.size(), 20u);
  State y = x;
  Input v = c;
  for (int k = 0; k < 20; ++k) {
    y = IntegrateRk4(kBed, y, v, ms.sample_time, 10);
    EXPECT_LT((predicted[static_cast<std::size_t>(k)] - y).norm(), 1e-9) << k;
    v = tracker.Command(y, v, path, false);
  }
  for (int k = 0; k < 30; ++k) {
    u = tracker.Command(x, u, path, true);
    x = IntegrateRk4(kBed, x, u, ms.sample_time, 10);
  }
  EXPECT_LT(std::abs(x[kVf]) + std::abs(x[kVr]), 1e-6);
  TrackSettings bad;
  bad.lookahead = -1.0;
  try {
    bad.Validate();
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("TrackSettings.lookahead = -1"), std::string::npos);
  }
}

}  // namespace
}  // namespace wardfleet::controller
