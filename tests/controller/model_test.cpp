#include "wardfleet/controller/model.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace wardfleet::controller {
namespace {

const VehicleGeometry kBed{};

State RandomState(std::mt19937& rng) {
  std::uniform_real_distribution<double> pos(-10, 10), th(-M_PI, M_PI), v(-0.1, 1.4);
  State x;
  x << pos(rng), pos(rng), th(rng), v(rng), v(rng);
  return x;
}

Input RandomInput(std::mt19937& rng, double max_steer) {
  std::uniform_real_distribution<double> a(-1, 1), d(-max_steer, max_steer);
  Input u;
  u << a(rng), a(rng), d(rng), d(rng);
  return u;
}

void ExpectJacobiansMatchFiniteDifferences(ModelForm form, double max_steer) {
  std::mt19937 rng(3);
  for (int trial = 0; trial < 200; ++trial) {
    const State x = RandomState(rng);
    const Input u = RandomInput(rng, max_steer);
    State f;
    StateMatrix A;
    InputMatrix B;
    DerivativeAndJacobians(form, kBed, x, u, &f, &A, &B);
    EXPECT_LT((f - Derivative(form, kBed, x, u)).norm(), 1e-14);
    const double h = 1e-6;
    for (int i = 0; i < kNumStates; ++i) {
      State xp = x, xm = x;
      xp[i] += h;
      xm[i] -= h;
      const State fd = (Derivative(form, kBed, xp, u) - Derivative(form, kBed, xm, u)) / (2 * h);
      EXPECT_LT((fd - A.col(i)).norm(), 1e-7 * (1.0 + fd.norm())) << "state " << i;
    }
    for (int i = 0; i < kNumInputs; ++i) {
      Input up = u, um = u;
      up[i] += h;
      um[i] -= h;
      const State fd = (Derivative(form, kBed, x, up) - Derivative(form, kBed, x, um)) / (2 * h);
      EXPECT_LT((fd - B.col(i)).norm(), 1e-7 * (1.0 + fd.norm())) << "input " << i;
    }
  }
}

TEST(Model, RigidBodyJacobiansMatchFiniteDifferences) {
  ExpectJacobiansMatchFiniteDifferences(ModelForm::kRigidBody, M_PI / 2);
}

TEST(Model, PaperJacobiansMatchFiniteDifferences) {
  ExpectJacobiansMatchFiniteDifferences(ModelForm::kPaperPrinted, 1.2);
}

TEST(Model, PaperFormIsEquation1To7AsPrinted) {
  // Eq. (1)-(7) evaluated literally, with v_c and beta.
  std::mt19937 rng(5);
  for (int trial = 0; trial < 100; ++trial) {
    const State x = RandomState(rng);
    const Input u = RandomInput(rng, 1.3);
    const double L = kBed.l_f + kBed.l_r;
    const double beta =
        std::atan((kBed.l_r * std::tan(u[kDeltaF]) + kBed.l_f * std::tan(u[kDeltaR])) / L);
    const double vc =
        (x[kVf] * std::cos(u[kDeltaF]) + x[kVr] * std::cos(u[kDeltaR])) / (2 * std::cos(beta));
    const State f = Derivative(ModelForm::kPaperPrinted, kBed, x, u);
    EXPECT_NEAR(f[kX], vc * std::cos(x[kTheta] + beta), 1e-10);
    EXPECT_NEAR(f[kY], vc * std::sin(x[kTheta] + beta), 1e-10);
    EXPECT_NEAR(f[kTheta], vc * std::cos(beta) * (std::tan(u[kDeltaF]) - std::tan(u[kDeltaR])) / L,
                1e-10);
    EXPECT_EQ(f[kVf], u[kAf]);
    EXPECT_EQ(f[kVr], u[kAr]);
  }
}

TEST(Model, RigidBodyEqualsThePaperWhereverNoSlipHolds) {
  // No slip: v_f cos(d_f) = v_r cos(d_r). Pick d_f, d_r, v_f; v_r follows.
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> d(-1.4, 1.4), v(0.0, 1.4);
  for (int trial = 0; trial < 500; ++trial) {
    State x = RandomState(rng);
    Input u = RandomInput(rng, 1.4);
    u[kDeltaF] = d(rng);
    u[kDeltaR] = d(rng);
    x[kVf] = v(rng);
    x[kVr] = x[kVf] * std::cos(u[kDeltaF]) / std::cos(u[kDeltaR]);
    ASSERT_NEAR(SpeedDifference(x[kVf], x[kVr], u[kDeltaF], u[kDeltaR]), 0.0, 1e-12);
    const State a = Derivative(ModelForm::kRigidBody, kBed, x, u);
    const State b = Derivative(ModelForm::kPaperPrinted, kBed, x, u);
    EXPECT_LT((a - b).norm(), 1e-12 * (1.0 + a.norm())) << "trial " << trial;
  }
}

TEST(Model, RigidBodyStaysDefinedAtNinetyDegreesWhereThePaperIsSingular) {
  State x;
  x << 0, 0, 0, 1.0, 1.0;
  Input u;
  u << 0, 0, M_PI / 2, M_PI / 2;  // crab sideways
  const State a = Derivative(ModelForm::kRigidBody, kBed, x, u);
  ASSERT_TRUE(a.allFinite());
  EXPECT_NEAR(a[kX], 0.0, 1e-12);
  EXPECT_NEAR(a[kY], 1.0, 1e-12);  // pure sideways motion at the wheel speed
  EXPECT_NEAR(a[kTheta], 0.0, 1e-12);
  // Eq. (3), (6), (7) divide by cos(delta): the printed model's Jacobians blow up there (the
  // sec^2 of tan), which makes its linearisation meaningless; the rigid-body one stays moderate.
  State f;
  StateMatrix A;
  InputMatrix B;
  DerivativeAndJacobians(ModelForm::kPaperPrinted, kBed, x, u, &f, &A, &B);
  EXPECT_GT(B.norm(), 1e10);
  DerivativeAndJacobians(ModelForm::kRigidBody, kBed, x, u, &f, &A, &B);
  EXPECT_TRUE(B.allFinite());
  EXPECT_LT(B.norm(), 10.0);
}

TEST(Model, LinearisationErrorIsSecondOrder) {
  // Eq. (10)-(13): zeta(k+1) ~ A zeta + B u + d about (zeta_0, u_0); the error of the Euler step
  // shrinks with the square of the distance from the operating point.
  std::mt19937 rng(13);
  const double ts = 0.1;
  for (int trial = 0; trial < 50; ++trial) {
    const State x0 = RandomState(rng);
    const Input u0 = RandomInput(rng, 1.0);
    State f;
    StateMatrix J;
    InputMatrix K;
    DerivativeAndJacobians(ModelForm::kRigidBody, kBed, x0, u0, &f, &J, &K);
    const StateMatrix A = StateMatrix::Identity() + ts * J;
    const InputMatrix B = ts * K;
    const State d = x0 + ts * f - A * x0 - B * u0;
    State dx = State::Random() * 0.2;
    Input du = Input::Random() * 0.2;
    double previous = -1.0;
    for (int halving = 0; halving < 4; ++halving) {
      const State x = x0 + dx;
      const Input u = u0 + du;
      const State exact = x + ts * Derivative(ModelForm::kRigidBody, kBed, x, u);
      const double err = (exact - (A * x + B * u + d)).norm();
      if (previous > 1e-12) {
        EXPECT_LT(err, 0.3 * previous);  // ~1/4 per halving
      }
      previous = err;
      dx /= 2;
      du /= 2;
    }
  }
}

TEST(Model, Rk4FollowsTheExactCircle) {
  // Opposite steering of +-d at equal wheel speeds: a circle of radius L / (2 tan d)... about the
  // C.G.: yaw rate w = 2 v sin(d) / L and speed v cos(d), radius v cos(d) / w.
  const double v = 1.0, d = 0.3, L = kBed.l_f + kBed.l_r;
  State x;
  x << 0, 0, 0, v, v;
  Input u;
  u << 0, 0, d, -d;
  const double w = 2 * v * std::sin(d) / L, radius = v * std::cos(d) / w;
  const double t = 5.0;
  const State end = IntegrateRk4(kBed, x, u, t, 5000);
  EXPECT_NEAR(end[kX], radius * std::sin(w * t), 1e-9);
  EXPECT_NEAR(end[kY], radius * (1 - std::cos(w * t)), 1e-9);
  EXPECT_NEAR(end[kTheta], w * t, 1e-12);
}

// A symmetric robot described with its other end leading moves exactly as it does described with
// its front leading: random states and inputs, integrated both ways for a second, agree in the
// plane and in heading, and the wheel speeds come back swapped and negated.
TEST(Model, TheOtherEndLeadingDescribesTheSameMotion) {
  ASSERT_TRUE(EitherEndMayLead(kBed));
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> pos(-5.0, 5.0), ang(-M_PI, M_PI), speed(-1.0, 1.0),
      acc(-0.5, 0.5), steer(-1.4, 1.4);
  for (int i = 0; i < 200; ++i) {
    State x;
    x << pos(rng), pos(rng), ang(rng), speed(rng), speed(rng);
    Input u;
    u << acc(rng), acc(rng), steer(rng), steer(rng);
    EXPECT_TRUE(OtherEndLeading(OtherEndLeading(x)).isApprox(x, 1e-12));
    EXPECT_TRUE(OtherEndLeading(OtherEndLeading(u)).isApprox(u, 1e-12));
    const State a = IntegrateRk4(kBed, x, u, 1.0, 20);
    const State b =
        OtherEndLeading(IntegrateRk4(kBed, OtherEndLeading(x), OtherEndLeading(u), 1.0, 20));
    EXPECT_NEAR(a[kX], b[kX], 1e-9) << i;
    EXPECT_NEAR(a[kY], b[kY], 1e-9) << i;
    EXPECT_NEAR(WrapAngle(a[kTheta] - b[kTheta]), 0.0, 1e-9) << i;
    EXPECT_NEAR(a[kVf], b[kVf], 1e-9) << i;
    EXPECT_NEAR(a[kVr], b[kVr], 1e-9) << i;
  }
  // Driving rear first at 1 m/s is driving front first at 1 m/s in the other description.
  State back;
  back << 0.0, 0.0, 0.0, -1.0, -1.0;
  const State turned = OtherEndLeading(back);
  EXPECT_NEAR(turned[kTheta], M_PI, 1e-12);
  EXPECT_EQ(turned[kVf], 1.0);
  EXPECT_EQ(turned[kVr], 1.0);
  VehicleGeometry lopsided = kBed;
  lopsided.l_r = kBed.l_f - 0.2;
  EXPECT_FALSE(EitherEndMayLead(lopsided));
}

TEST(Model, WrapAngle) {
  EXPECT_NEAR(WrapAngle(3 * M_PI / 2), -M_PI / 2, 1e-12);
  EXPECT_NEAR(WrapAngle(-3 * M_PI / 2), M_PI / 2, 1e-12);
  EXPECT_NEAR(WrapAngle(M_PI), M_PI, 1e-12);
  EXPECT_NEAR(WrapAngle(-M_PI), M_PI, 1e-12);
}

}  // namespace
}  // namespace wardfleet::controller
