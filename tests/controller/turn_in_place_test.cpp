#include "wardfleet/controller/turn_in_place.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "wardfleet/controller/model.hpp"

namespace wardfleet::controller {
namespace {

const VehicleGeometry kBed{};
const VehicleGeometry kCart{0.45, 0.45, 1.2, 0.7};

// A route that turns in place from `heading` by `change` at 0.35 rad/s (0.035 rad per point), then
// drives straight on in its final heading at 0.05 m per point.
std::vector<ReferencePoint> TurnThenDrive(double x, double y, double heading, double change) {
  std::vector<ReferencePoint> pts;
  const int n = static_cast<int>(std::ceil(std::abs(change) / 0.035));
  for (int i = 0; i <= n; ++i) {
    pts.push_back({x, y, WrapAngle(heading + change * i / n), 0.0, 0.0});
  }
  const double h = heading + change;
  for (int i = 1; i <= 40; ++i) {
    pts.push_back({x + 0.05 * i * std::cos(h), y + 0.05 * i * std::sin(h), WrapAngle(h), 0.5, 0.5});
  }
  return pts;
}

struct TurnRun {
  bool ended = false;
  int steps = 0;
  State final_state;
  Input final_input;
  double target = 0.0;
  double max_translation = 0.0;       // m, of the C.G. from where it started
  double max_bound_excess = 0.0;      // beyond u_min/u_max
  double max_rate_excess = 0.0;       // beyond du_min/du_max
  double min_wheel_speed = 0.0;       // m/s
  double max_wheel_speed = 0.0;       // m/s
  double max_speed_difference = 0.0;  // |Eq. 18| on the plant
  std::vector<TurnPhase> phases;
};

// Closed loop on the RK4 plant (the rigid-body model) until the manoeuvre hands over.
TurnRun Drive(const VehicleGeometry& g, const MpcSettings& ms, State x, Input u,
              const std::vector<ReferencePoint>& route, TurnInPlaceSettings ts = {}) {
  TurnInPlace turn(g, ms, ts);
  TurnRun run;
  const State start = x;
  for (int k = 0; k < 600; ++k) {
    const TurnStep step = turn.Step(x, u, route);
    if (k == 0) run.target = turn.target_heading();
    if (!step.active) {
      run.ended = step.ended;
      break;
    }
    if (run.phases.empty() || run.phases.back() != step.phase) run.phases.push_back(step.phase);
    for (int i = 0; i < kNumInputs; ++i) {
      run.max_bound_excess = std::max(
          {run.max_bound_excess, step.command[i] - ms.u_max[i], ms.u_min[i] - step.command[i]});
      const double du = step.command[i] - u[i];
      run.max_rate_excess = std::max({run.max_rate_excess, du - ms.du_max[i], ms.du_min[i] - du});
    }
    u = step.command;
    // The plant every 10 ms, as in the closed-loop tests.
    for (int j = 0; j < 10; ++j) {
      x = IntegrateRk4(g, x, u, 0.1 * ms.sample_time, 10);
      run.max_translation =
          std::max(run.max_translation, std::hypot(x[kX] - start[kX], x[kY] - start[kY]));
      run.min_wheel_speed = std::min({run.min_wheel_speed, x[kVf], x[kVr]});
      run.max_wheel_speed = std::max({run.max_wheel_speed, x[kVf], x[kVr]});
      run.max_speed_difference =
          std::max(run.max_speed_difference,
                   std::abs(SpeedDifference(x[kVf], x[kVr], u[kDeltaF], u[kDeltaR])));
    }
    run.steps = k + 1;
  }
  run.final_state = x;
  run.final_input = u;
  return run;
}

void ExpectAGoodTurn(const TurnRun& run, const MpcSettings& ms, double target) {
  ASSERT_TRUE(run.ended);
  EXPECT_NEAR(run.target, target, 1e-12);
  EXPECT_NEAR(run.final_state[kTheta], target, 0.02);  // heading_tolerance 0.01 plus the last step
  EXPECT_LT(std::abs(run.final_state[kVf]), 0.01);     // at rest
  EXPECT_LT(std::abs(run.final_state[kVr]), 0.01);
  EXPECT_LT(run.max_translation, 0.03);                       // the C.G. stays in place
  EXPECT_LE(run.max_bound_excess, 1e-12);                     // Eq. (24)
  EXPECT_LE(run.max_rate_excess, 1e-12);                      // Eq. (23)
  EXPECT_GE(run.min_wheel_speed, ms.wheel_speed_min - 1e-9);  // Eq. (25)
  EXPECT_LE(run.max_wheel_speed, ms.wheel_speed_max + 1e-9);
  EXPECT_LT(run.max_speed_difference, ms.speed_difference_bound);  // Eq. (18) at +-pi/2: 0
  EXPECT_NEAR(run.final_input[kDeltaF], 0.0, 1e-3);                // steered back
  EXPECT_NEAR(run.final_input[kDeltaR], 0.0, 1e-3);
  const std::vector<TurnPhase> expected{TurnPhase::kSteerIn, TurnPhase::kTurn,
                                        TurnPhase::kSteerOut};
  EXPECT_EQ(run.phases, expected);
}

State AtRest(double x, double y, double heading) {
  State s;
  s << x, y, heading, 0.0, 0.0;
  return s;
}

// The bed out of bay_05: 157 degrees counter-clockwise.
TEST(TurnInPlace, TheBedTurnsCounterClockwiseInPlaceAndEndsAtRestAtTheHeading) {
  const MpcSettings ms;
  const double change = 157.0 * M_PI / 180.0;
  const TurnRun run =
      Drive(kBed, ms, AtRest(3.0, 4.0, 0.3), Input::Zero(), TurnThenDrive(3.0, 4.0, 0.3, change));
  ExpectAGoodTurn(run, ms, 0.3 + change);
  // Steering in from 0 to 90 degrees at 15 degrees a step: 6 steps; out again: 6; the turn at
  // 0.35 rad/s with ramps of 0.35 / (0.4 / 1.2) = 1.05 s: 2.74 / 0.35 + 1.05 = 8.9 s.
  EXPECT_GE(run.steps, 6 + 6 + 85);
  EXPECT_LE(run.steps, 6 + 6 + 95);
}

TEST(TurnInPlace, TheBedTurnsClockwiseAcrossPi) {
  const MpcSettings ms;
  // From 170 degrees by -200 degrees: through the wrap at pi, the route's own direction kept.
  const double from = 170.0 * M_PI / 180.0, change = -200.0 * M_PI / 180.0;
  const TurnRun run = Drive(kBed, ms, AtRest(-2.0, 1.0, from), Input::Zero(),
                            TurnThenDrive(-2.0, 1.0, from, change));
  ExpectAGoodTurn(run, ms, from + change);
}

TEST(TurnInPlace, TheCartTurnsBothWays) {
  const MpcSettings ms;
  for (double change : {1.2, -1.2, 3.0, -0.7}) {
    SCOPED_TRACE(change);
    const TurnRun run = Drive(kCart, ms, AtRest(1.0, 1.0, -0.5), Input::Zero(),
                              TurnThenDrive(1.0, 1.0, -0.5, change));
    ExpectAGoodTurn(run, ms, -0.5 + change);
  }
}

TEST(TurnInPlace, StartsFromWheelsSteeredAnywhereAndFromACreep) {
  const MpcSettings ms;
  State x = AtRest(0.0, 0.0, 0.0);
  x[kVf] = 0.03;  // below rest_speed
  x[kVr] = 0.02;
  Input u = Input::Zero();
  u[kDeltaF] = -0.4;  // the wrong way for a counter-clockwise turn
  u[kDeltaR] = 0.6;
  const TurnRun run = Drive(kBed, ms, x, u, TurnThenDrive(0.0, 0.0, 0.0, 2.0));
  ExpectAGoodTurn(run, ms, 2.0);
}

TEST(TurnInPlace, KeepsTheSlowerLimitsOfOtherSettings) {
  MpcSettings ms;
  ms.du_max << 0.3, 0.3, 0.1, 0.1;  // a slow steering servo, a gentle drive
  ms.du_min = -ms.du_max;
  ms.u_max[kAf] = ms.u_max[kAr] = 0.2;
  ms.u_min = -ms.u_max;
  const TurnRun run =
      Drive(kBed, ms, AtRest(0.0, 0.0, 1.0), Input::Zero(), TurnThenDrive(0.0, 0.0, 1.0, -2.5));
  ExpectAGoodTurn(run, ms, 1.0 - 2.5);
}

// The exact configuration matters: 4 degrees short of pi/2 the instantaneous centre lies
// r = (l_f + l_r)/2 * cot(86 deg) = 0.084 m beside the C.G., which moves along an arc of
// 2.74 * r = 0.23 m, ending 2 r sin(2.74 / 2) = 0.16 m from where it started.
TEST(TurnInPlace, ShortOfNinetyDegreesTheCentreMoves) {
  const MpcSettings ms;
  TurnInPlaceSettings ts;
  ts.steering_angle = 86.0 * M_PI / 180.0;
  const double change = 157.0 * M_PI / 180.0;
  const TurnRun run = Drive(kBed, ms, AtRest(0.0, 0.0, 0.0), Input::Zero(),
                            TurnThenDrive(0.0, 0.0, 0.0, change), ts);
  ASSERT_TRUE(run.ended);
  EXPECT_NEAR(run.final_state[kTheta], change, 0.02);
  const double r = 1.2 / std::tan(ts.steering_angle);
  EXPECT_NEAR(run.max_translation, 2.0 * r * std::sin(0.5 * change), 0.01);
}

TEST(TurnInPlace, DetectsOnlyATurnInPlaceAtRest) {
  const TurnInPlace turn(kBed, MpcSettings{});
  const std::vector<ReferencePoint> route = TurnThenDrive(5.0, 5.0, 0.0, 2.74);
  ASSERT_TRUE(turn.Detect(AtRest(5.0, 5.0, 0.0), route));
  EXPECT_NEAR(*turn.Detect(AtRest(5.0, 5.0, 0.0), route), 2.74, 1e-9);
  // The robot standing a little off the reference, or already turned part of the way.
  EXPECT_NEAR(*turn.Detect(AtRest(5.1, 4.9, 0.2), route), 2.54, 1e-9);
  // Moving: the MPC's business.
  State moving = AtRest(5.0, 5.0, 0.0);
  moving[kVf] = 0.2;
  EXPECT_FALSE(turn.Detect(moving, route));
  // A turn smaller than min_turn (0.6 rad).
  EXPECT_FALSE(turn.Detect(AtRest(5.0, 5.0, 0.0), TurnThenDrive(5.0, 5.0, 0.0, 0.5)));
  // A curve: 90 degrees over a quarter circle of 1 m radius translates too much.
  std::vector<ReferencePoint> curve;
  for (int i = 0; i <= 30; ++i) {
    const double a = 0.5 * M_PI * i / 30;
    curve.push_back({std::sin(a), 1.0 - std::cos(a), a, 0.3, 0.3});
  }
  EXPECT_FALSE(turn.Detect(AtRest(0.0, 0.0, 0.0), curve));
  EXPECT_FALSE(turn.Detect(AtRest(0.0, 0.0, 0.0), {}));
}

TEST(TurnInPlace, PredictsWhatItDoes) {
  const MpcSettings ms;
  TurnInPlace turn(kBed, ms);
  const std::vector<ReferencePoint> route = TurnThenDrive(0.0, 0.0, 0.0, 1.5);
  State x = AtRest(0.0, 0.0, 0.0);
  Input u = Input::Zero();
  TurnStep step = turn.Step(x, u, route);
  ASSERT_TRUE(step.active);
  u = step.command;
  const std::vector<State> predicted = turn.Predict(x, u, 40);
  ASSERT_EQ(predicted.size(), 40u);
  for (int i = 0; i < 40; ++i) {
    if (i > 0) {
      step = turn.Step(x, u, route);
      if (step.active) {
        u = step.command;
      } else {
        for (int w = 0; w < 2; ++w) u[kAf + w] = -x[kVf + w] / ms.sample_time;
      }
    }
    x = IntegrateRk4(kBed, x, u, ms.sample_time, 10);
    EXPECT_LT((x - predicted[static_cast<std::size_t>(i)]).norm(), 1e-12) << i;
  }
  EXPECT_GT(predicted.back()[kTheta], 0.3);  // it does turn within the 4 s
}

TEST(TurnInPlace, GivesUpWhenHeld) {
  // A robot that does not turn (held by something): the manoeuvre hands over after its bound.
  const MpcSettings ms;
  TurnInPlace turn(kBed, ms);
  const std::vector<ReferencePoint> route = TurnThenDrive(0.0, 0.0, 0.0, 1.0);
  const State x = AtRest(0.0, 0.0, 0.0);
  Input u = Input::Zero();
  int steps = 0;
  for (; steps < 1000; ++steps) {
    const TurnStep step = turn.Step(x, u, steps == 0 ? route : std::span<const ReferencePoint>{});
    if (!step.active) {
      EXPECT_TRUE(step.ended);
      break;
    }
    u = step.command;
  }
  EXPECT_LT(steps, 1000);
  EXPECT_FALSE(turn.active());
  // Then the MPC has it for extra_steps (50) steps before a manoeuvre may start again.
  for (int k = 0; k < 50; ++k) EXPECT_FALSE(turn.Step(x, u, route).active) << k;
  EXPECT_TRUE(turn.Step(x, u, route).active);
}

TEST(TurnInPlace, ABadSettingIsNamedWithItsValue) {
  TurnInPlaceSettings s;
  s.steering_angle = 2.0;
  try {
    s.Validate();
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("TurnInPlaceSettings.steering_angle = 2"),
              std::string::npos)
        << e.what();
  }
  s = {};
  s.turn_rate = -1.0;
  EXPECT_THROW(s.Validate(), std::invalid_argument);
  s = {};
  s.stop_speed = 0.2;  // above rest_speed
  EXPECT_THROW(s.Validate(), std::invalid_argument);
  MpcSettings narrow;
  narrow.u_max[kDeltaF] = 0.5;  // cannot reach a turning configuration
  narrow.u_min = -narrow.u_max;
  EXPECT_THROW(TurnInPlace(kBed, narrow), std::invalid_argument);
  TurnInPlaceSettings fast;
  fast.turn_rate = 1.5;  // 1.5 * 1.2 = 1.8 m/s > wheel_speed_max
  EXPECT_THROW(TurnInPlace(kBed, MpcSettings{}, fast), std::invalid_argument);
}

}  // namespace
}  // namespace wardfleet::controller
