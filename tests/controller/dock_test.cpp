#include "wardfleet/controller/dock.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "wardfleet/controller/model.hpp"

namespace wardfleet::controller {
namespace {

const VehicleGeometry kBed{};
const VehicleGeometry kCart{0.45, 0.45, 1.2, 0.7};

struct DockRun {
  bool ended = false, reached = false;
  int steps = 0;
  State final_state;
  double max_bound_excess = 0.0;  // beyond u_min/u_max (Eq. 24)
  double max_rate_excess = 0.0;   // beyond du_min/du_max (Eq. 23)
  double min_wheel_speed = 0.0, max_wheel_speed = 0.0;  // Eq. (25)
  double max_heading_change_sideways = 0.0;             // rad, on sideways legs
};

// Closed loop on the RK4 plant until the manoeuvre ends; `hold_steps` steps held first.
DockRun DockClosedLoop(const VehicleGeometry& g, const MpcSettings& ms, State x, const Pose2& target,
            DockOrder order, bool may_turn, int hold_steps = 0) {
  Dock dock(g, ms);
  dock.Start(x, target, order, may_turn);
  DockRun run;
  Input u = Input::Zero();
  for (int k = 0; k < 3000; ++k) {
    const DockStep step = dock.Step(x, u, k < hold_steps);
    if (step.ended) {
      run.ended = true;
      run.reached = step.reached;
      run.steps = k;
      break;
    }
    EXPECT_TRUE(step.active);
    for (int i = 0; i < kNumInputs; ++i) {
      run.max_bound_excess = std::max({run.max_bound_excess, step.command[i] - ms.u_max[i],
                                       ms.u_min[i] - step.command[i]});
      const double du = step.command[i] - u[i];
      run.max_rate_excess =
          std::max({run.max_rate_excess, du - ms.du_max[i] - 1e-12, ms.du_min[i] - du - 1e-12});
    }
    u = step.command;
    x = IntegrateRk4(g, x, u, ms.sample_time, 10);
    run.min_wheel_speed = std::min({run.min_wheel_speed, x[kVf], x[kVr]});
    run.max_wheel_speed = std::max({run.max_wheel_speed, x[kVf], x[kVr]});
  }
  run.final_state = x;
  return run;
}

State At(double x, double y, double heading) {
  State s = State::Zero();
  s << x, y, heading, 0.0, 0.0;
  return s;
}

double PositionError(const State& x, const Pose2& p) { return std::hypot(x[kX] - p.x, x[kY] - p.y); }

TEST(Dock, TheBedCorrectsItsApproachAndMovesSidewaysIntoAnAlcove) {
  // The MPC left the bed 0.47 m north of the alcove's approach line, 0.2 m short and 13 degrees
  // skewed (docs/controller.md); the alcove place is 2.3 m to the south.
  const MpcSettings ms;
  const Pose2 target{22.275, 15.15, 0.0};
  const DockRun run =
      DockClosedLoop(kBed, ms, At(22.075, 17.92, 13.0 * M_PI / 180.0), target, DockOrder::kAheadFirst, true);
  ASSERT_TRUE(run.ended);
  EXPECT_TRUE(run.reached);
  EXPECT_LT(PositionError(run.final_state, target), 0.045);
  EXPECT_LT(std::abs(WrapAngle(run.final_state[kTheta])), 0.08);
  EXPECT_LT(std::abs(run.final_state[kVf]), 0.011);
  EXPECT_LT(std::abs(run.final_state[kVr]), 0.011);
  EXPECT_LE(run.max_bound_excess, 1e-12);
  EXPECT_LE(run.max_rate_excess, 1e-9);
  EXPECT_GE(run.min_wheel_speed, ms.wheel_speed_min - 1e-9);
  // 0.2 m/s on the legs; the turn in place at 0.35 rad/s runs the wheels at 0.35 * 1.2 m.
  EXPECT_LE(run.max_wheel_speed, 0.35 * 1.2 + 1e-6);
  // 2.77 m at 0.2 m/s, a 13-degree turn and four steering phases: well under a minute.
  EXPECT_LT(run.steps * ms.sample_time, 60.0);
}

TEST(Dock, OutOfTheAlcoveSidewaysFirstWithoutTurning) {
  // Leaving: 4 degrees skewed inside the alcove, where no turn in place fits; the sideways leg
  // trims the heading on the way out.
  const MpcSettings ms;
  const Pose2 approach{22.275, 17.45, 0.0};
  const DockRun run = DockClosedLoop(kBed, ms, At(22.3, 15.16, 4.0 * M_PI / 180.0), approach,
                          DockOrder::kSidewaysFirst, false);
  ASSERT_TRUE(run.ended);
  EXPECT_TRUE(run.reached);
  EXPECT_LT(PositionError(run.final_state, approach), 0.045);
  EXPECT_LT(std::abs(WrapAngle(run.final_state[kTheta])), 0.03);
  EXPECT_LE(run.max_bound_excess, 1e-12);
  EXPECT_LE(run.max_rate_excess, 1e-9);
}

TEST(Dock, TheCartDocksBackwardsAndAtAnAngle) {
  const MpcSettings ms;
  const Pose2 target{1.0, -0.6, M_PI / 2.0};  // ahead is north: 0.6 m back, 1.0 m to its right
  const DockRun run = DockClosedLoop(kCart, ms, At(0.0, 0.0, M_PI / 2.0), target, DockOrder::kAheadFirst, true);
  ASSERT_TRUE(run.ended);
  EXPECT_TRUE(run.reached);
  EXPECT_LT(PositionError(run.final_state, target), 0.045);
  EXPECT_GE(run.min_wheel_speed, ms.wheel_speed_min - 1e-9);
}

TEST(Dock, HeldItWaitsWhereItIsAndFinishesLater) {
  const MpcSettings ms;
  const Pose2 target{0.0, -2.0, 0.0};
  Dock dock(kBed, ms);
  State x = At(0.0, 0.0, 0.0);
  dock.Start(x, target, DockOrder::kAheadFirst, true);
  Input u = Input::Zero();
  // Let it get going, then hold it for 60 s: it brakes to rest and stays, and does not give up.
  for (int k = 0; k < 80; ++k) {
    u = dock.Step(x, u, false).command;
    x = IntegrateRk4(kBed, x, u, ms.sample_time, 10);
  }
  const double moved_before = std::abs(x[kY]);
  EXPECT_GT(moved_before, 0.05);
  for (int k = 0; k < 600; ++k) {
    const DockStep step = dock.Step(x, u, true);
    ASSERT_TRUE(step.active);
    u = step.command;
    x = IntegrateRk4(kBed, x, u, ms.sample_time, 10);
  }
  EXPECT_LT(std::abs(x[kVf]) + std::abs(x[kVr]), 0.01);
  // At most its braking distance more: 0.2^2 / (2 * 0.15) m.
  EXPECT_LT(std::abs(x[kY]) - moved_before, 0.14);
  bool reached = false;
  for (int k = 0; k < 1500 && !reached; ++k) {
    const DockStep step = dock.Step(x, u, false);
    reached = step.ended && step.reached;
    u = step.command;
    x = IntegrateRk4(kBed, x, u, ms.sample_time, 10);
  }
  EXPECT_TRUE(reached);
  EXPECT_LT(PositionError(x, target), 0.045);
}

TEST(Dock, PredictFollowsWhatTheStepsDo) {
  const MpcSettings ms;
  Dock dock(kBed, ms);
  State x = At(0.0, 0.0, 0.0);
  dock.Start(x, Pose2{0.0, -1.0, 0.0}, DockOrder::kAheadFirst, true);
  Input u = Input::Zero();
  for (int k = 0; k < 30; ++k) {  // into the sideways move
    u = dock.Step(x, u, false).command;
    x = IntegrateRk4(kBed, x, u, ms.sample_time, 10);
  }
  const DockStep step = dock.Step(x, u, false);
  const std::vector<State> predicted = dock.Predict(x, step.command, 20);
  ASSERT_EQ(predicted.size(), 20u);
  State y = x;
  Input v = step.command;
  for (int k = 0; k < 20; ++k) {
    y = IntegrateRk4(kBed, y, v, ms.sample_time, 10);
    EXPECT_NEAR((predicted[static_cast<std::size_t>(k)] - y).norm(), 0.0, 1e-9) << "step " << k;
    v = dock.Step(y, v, false).command;
  }
}

TEST(Dock, SettingsAndBoundsAreChecked) {
  DockSettings bad;
  bad.speed = 0.0;
  try {
    bad.Validate();
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("DockSettings.speed = 0"), std::string::npos) << e.what();
  }
  MpcSettings narrow;
  narrow.u_max[kDeltaF] = narrow.u_max[kDeltaR] = 1.0;
  narrow.u_min = -narrow.u_max;
  try {
    Dock dock(kBed, narrow);
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("must allow +-pi/2"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace wardfleet::controller
