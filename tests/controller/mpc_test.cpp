#include "wardfleet/controller/mpc.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <vector>

#include "wardfleet/controller/model.hpp"

namespace wardfleet::controller {
namespace {

constexpr double kV = 5.0 / 3.6;  // 5 km/h

// A straight reference along +x at y = y_ref starting one step ahead of x0.
std::vector<ReferencePoint> Straight(double x0, double y_ref, int n, double ts = 0.1) {
  std::vector<ReferencePoint> r(static_cast<std::size_t>(n));
  for (int j = 0; j < n; ++j) r[j] = {x0 + (j + 1) * kV * ts, y_ref, 0.0, kV, kV};
  return r;
}

State Cruising(double x, double y) {
  State s;
  s << x, y, 0.0, kV, kV;
  return s;
}

bool WithinLimits(const Input& u, const Input& prev, const MpcSettings& s) {
  for (int i = 0; i < kNumInputs; ++i) {
    if (!(u[i] >= s.u_min[i] - 1e-9 && u[i] <= s.u_max[i] + 1e-9)) return false;
    const double du = u[i] - prev[i];
    if (!(du >= s.du_min[i] - 1e-9 && du <= s.du_max[i] + 1e-9)) return false;
  }
  return true;
}

TEST(Mpc, OnTheReferenceItHoldsCourse) {
  MpcController mpc({}, {});
  const auto ref = Straight(0.0, 0.0, 40);
  const MpcResult& r = mpc.Step({Cruising(0, 0), Input::Zero(), ref, {}, {}});
  ASSERT_EQ(r.status, MpcStatus::kOptimal);
  EXPECT_NEAR(r.command.norm(), 0.0, 1e-6);
  ASSERT_EQ(r.predicted_states.size(), 20u);
  EXPECT_NEAR(r.predicted_states.back()[kX], 20 * kV * 0.1, 1e-6);
  EXPECT_EQ(r.candidates.size(), 1u);
}

TEST(Mpc, ItSteersBackTowardsTheReference) {
  MpcController mpc({}, {});
  const auto ref = Straight(0.0, 0.0, 40);
  const MpcResult& r = mpc.Step({Cruising(0, 1.0), Input::Zero(), ref, {}, {}});
  ASSERT_EQ(r.status, MpcStatus::kOptimal);
  EXPECT_LT(r.predicted_states.back()[kY], 1.0 - 0.05);
  // Going right (-y) at heading 0 needs a negative steering component.
  EXPECT_LT(r.command[kDeltaF] + r.command[kDeltaR], 0.0);
  EXPECT_TRUE(WithinLimits(r.command, Input::Zero(), mpc.settings()));
}

TEST(Mpc, ThePredictionMatchesTheNonlinearModelClosely) {
  // Eq. (10)-(14): the linear prediction of the applied plan stays close to the nonlinear rollout.
  MpcController mpc({}, {});
  const auto ref = Straight(0.0, 0.0, 40);
  State x = Cruising(0, 0.8);
  Input u = Input::Zero();
  for (int k = 0; k < 5; ++k) {
    const MpcResult& r = mpc.Step({x, u, Straight(x[kX], 0.0, 40), {}, {}});
    ASSERT_EQ(r.status, MpcStatus::kOptimal);
    u = r.command;
    x = IntegrateRk4(VehicleGeometry{}, x, u, 0.1, 100);
  }
  const MpcResult& r = mpc.Step({x, u, Straight(x[kX], 0.0, 40), {}, {}});
  State xs = x;
  double worst = 0.0;
  for (int i = 0; i < 20; ++i) {
    xs = IntegrateRk4(VehicleGeometry{}, xs, r.planned_inputs[i], 0.1, 100);
    worst = std::max(worst, (xs.head<2>() - r.predicted_states[i].head<2>()).norm());
  }
  EXPECT_LT(worst, 0.05);  // m over 2 s
}

TEST(Mpc, ABlockingObstacleGetsCandidateWaysRoundAndTheOpenSideIsChosen) {
  // A box across the lower two thirds of a 5 m corridor: only the left (+y) gap fits the robot.
  MpcController mpc({}, {});
  const std::vector<Segment> walls{{Vec2(-5, -2.5), Vec2(45, -2.5)},
                                   {Vec2(-5, 2.5), Vec2(45, 2.5)}};
  const std::vector<Obstacle> obstacles{Obstacle::Box(1, Pose2{5.0, -0.9, M_PI / 2}, 2.0, 0.8)};
  const auto ref = Straight(0.0, 0.0, 40);
  const MpcResult& r = mpc.Step({Cruising(0, 0), Input::Zero(), ref, obstacles, walls});
  ASSERT_EQ(r.status, MpcStatus::kOptimal);
  ASSERT_GE(r.candidates.size(), 2u);
  ASSERT_GE(r.chosen_candidate, 0);
  EXPECT_GT(r.candidates[r.chosen_candidate].lateral_shift, 0.3);
  for (const CandidateReport& c : r.candidates) {
    EXPECT_LT(c.lateral_shift, 2.5);  // never through the wall
  }
}

TEST(Mpc, ThePaperVariantHasNoCandidates) {
  MpcSettings s;
  s.variant = Variant::kPaper;
  MpcController mpc({}, s);
  const std::vector<Obstacle> obstacles{Obstacle::Box(1, Pose2{5.0, -0.9, M_PI / 2}, 2.0, 0.8)};
  const auto ref = Straight(0.0, 0.0, 40);
  const MpcResult& r = mpc.Step({Cruising(0, 0), Input::Zero(), ref, obstacles, {}});
  EXPECT_EQ(r.candidates.size(), 1u);
}

TEST(Mpc, AnInfeasibleQpGivesTheSafeFallback) {
  // 1.9 m/s is above eta_max = 1.4 and cannot be brought down within a step: Eq. (25) is
  // infeasible. The fallback brakes within the limits and keeps the steering.
  MpcController mpc({}, {});
  State x;
  x << 0, 0, 0, 1.9, 1.9;
  Input prev;
  prev << 0.0, 0.0, 0.1, -0.05;
  const auto ref = Straight(0.0, 0.0, 40);
  const MpcResult& r = mpc.Step({x, prev, ref, {}, {}});
  EXPECT_EQ(r.status, MpcStatus::kFallbackInfeasible);
  EXPECT_TRUE(IsFallback(r.status));
  EXPECT_NEAR(r.command[kAf], -0.8, 1e-12);  // rate limit from a = 0
  EXPECT_NEAR(r.command[kAr], -0.8, 1e-12);
  EXPECT_EQ(r.command[kDeltaF], 0.1);
  EXPECT_EQ(r.command[kDeltaR], -0.05);
  EXPECT_TRUE(WithinLimits(r.command, prev, mpc.settings()));
  EXPECT_EQ(r.chosen_candidate, -1);
}

TEST(Mpc, NonFiniteInputGivesTheFallbackNotGarbage) {
  MpcController mpc({}, {});
  State x = Cruising(0, 0);
  x[kY] = std::numeric_limits<double>::quiet_NaN();
  const auto ref = Straight(0.0, 0.0, 40);
  const MpcResult& r = mpc.Step({x, Input::Zero(), ref, {}, {}});
  EXPECT_EQ(r.status, MpcStatus::kFallbackInvalidInput);
  EXPECT_TRUE(r.command.allFinite());
  EXPECT_LT(r.command[kAf], 0.0);
  std::vector<Obstacle> bad{Obstacle::Box(1, Pose2{5.0, 0.0, 0.0}, 1.0, 1.0)};
  bad[0].velocity.x() = std::numeric_limits<double>::infinity();
  const MpcResult& r2 = mpc.Step({Cruising(0, 0), Input::Zero(), ref, bad, {}});
  EXPECT_EQ(r2.status, MpcStatus::kFallbackInvalidInput);
}

TEST(Mpc, ThePaperModelAtNinetyDegreesFallsBackInsteadOfBlowingUp) {
  MpcSettings s;
  s.variant = Variant::kPaper;
  MpcController mpc({}, s);
  Input prev;
  prev << 0, 0, M_PI / 2, M_PI / 2;
  const auto ref = Straight(0.0, 0.0, 40);
  const MpcResult& r = mpc.Step({Cruising(0, 0), prev, ref, {}, {}});
  EXPECT_TRUE(r.command.allFinite());
  EXPECT_TRUE(WithinLimits(r.command, prev, s));
  // The proposed model is well defined there and solves.
  MpcController proposed({}, {});
  const MpcResult& p = proposed.Step({Cruising(0, 0), prev, ref, {}, {}});
  EXPECT_EQ(p.status, MpcStatus::kOptimal);
}

TEST(Mpc, TooShortAReferenceIsAContractError) {
  MpcController mpc({}, {});
  const auto ref = Straight(0.0, 0.0, 5);
  EXPECT_THROW(mpc.Step({Cruising(0, 0), Input::Zero(), ref, {}, {}}), std::invalid_argument);
}

TEST(Mpc, BadSettingsThrowAtConstructionNamingTheField) {
  MpcSettings s;
  s.control_steps = 0;
  try {
    MpcController mpc({}, s);
    FAIL() << "accepted control_steps = 0";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("MpcSettings.control_steps = 0"), std::string::npos)
        << e.what();
  }
  VehicleGeometry g;
  g.length = 0.0;
  EXPECT_THROW(MpcController(g, {}), std::invalid_argument);
}

class CountingObserver : public QpObserver {
 public:
  void OnQp(const QpRecord& r) override {
    ++count;
    EXPECT_EQ(r.hessian->rows(), 40);
    EXPECT_EQ(r.constraint_matrix->cols(), 40);
    EXPECT_EQ(r.constraint_lower->size(), r.constraint_matrix->rows());
    EXPECT_FALSE(r.label.empty());
  }
  int count = 0;
};

TEST(Mpc, TheObserverSeesEveryCandidateQp) {
  MpcController mpc({}, {});
  CountingObserver observer;
  mpc.set_qp_observer(&observer);
  const std::vector<Obstacle> obstacles{Obstacle::Box(1, Pose2{5.0, -0.9, M_PI / 2}, 2.0, 0.8)};
  const auto ref = Straight(0.0, 0.0, 40);
  const MpcResult& r = mpc.Step({Cruising(0, 0), Input::Zero(), ref, obstacles, {}});
  EXPECT_EQ(observer.count, static_cast<int>(r.candidates.size()));
}

}  // namespace
}  // namespace wardfleet::controller
