#include "wardfleet/controller/apf.hpp"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <random>

namespace wardfleet::controller {
namespace {

TEST(NearestPsd, ZeroesNegativeEigenvalues) {
  Eigen::Matrix2d h;
  h << 3, 0, 0, -1;
  const Eigen::Matrix2d p = NearestPsd(h);
  EXPECT_NEAR(p(0, 0), 3, 1e-12);
  EXPECT_NEAR(p(1, 1), 0, 1e-12);
  EXPECT_NEAR(p(0, 1), 0, 1e-12);
}

TEST(NearestPsd, KeepsPsdMatricesAndIsClosestInFrobenius) {
  std::mt19937 rng(1);
  std::normal_distribution<double> n(0, 1);
  for (int trial = 0; trial < 200; ++trial) {
    Eigen::Matrix2d h;
    h << n(rng), n(rng), 0, n(rng);
    h(1, 0) = h(0, 1);
    const Eigen::Matrix2d p = NearestPsd(h);
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(p);
    EXPECT_GE(eig.eigenvalues().minCoeff(), -1e-12);
    EXPECT_LT((p - p.transpose()).norm(), 1e-12);
    // No PSD matrix is closer (checked against random PSD candidates near p).
    const double best = (h - p).norm();
    for (int k = 0; k < 200; ++k) {
      Eigen::Matrix2d m;
      m << n(rng), n(rng), n(rng), n(rng);
      const Eigen::Matrix2d c = p + 0.3 * m * m.transpose() - 0.1 * Eigen::Matrix2d::Identity();
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> ec(c);
      if (ec.eigenvalues().minCoeff() < 0) continue;
      EXPECT_GE((h - c).norm(), best - 1e-12);
    }
    // A PSD input comes back unchanged.
    const Eigen::Matrix2d q = h * h.transpose();
    EXPECT_LT((NearestPsd(q) - q).norm(), 1e-10 * (1 + q.norm()));
  }
}

// Eq. (15) as a function of the C.G. (X, Y) with the offsets p, q of Eq. (16)-(17) fixed.
double Field(const Vec2& cg, const Vec2& offset, const Vec2& obstacle_point, double a, double b) {
  const Vec2 r = cg + offset - obstacle_point;
  return a / std::pow(r.squaredNorm(), b);
}

TEST(ApfTerm, GradientAndHessianMatchFiniteDifferencesOfEquation15) {
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> u(-2, 2);
  for (int trial = 0; trial < 100; ++trial) {
    const Vec2 cg(u(rng), u(rng)), offset(u(rng) * 0.5, u(rng) * 0.5);
    Vec2 obstacle(u(rng), u(rng));
    if ((cg + offset - obstacle).norm() < 0.3) obstacle += Vec2(1.0, 0.0);
    const double a = 3.0, b = 1.8;
    DistanceResult d;
    d.point_a = cg + offset;
    d.point_b = obstacle;
    d.distance = (d.point_a - d.point_b).norm();
    d.normal = (d.point_a - d.point_b) / d.distance;
    const ApfQuadratic q = ApfTerm(d, a, b, 0.05);
    EXPECT_NEAR(q.value, Field(cg, offset, obstacle, a, b), 1e-12 * q.value);
    const double h = 1e-5;
    Eigen::Matrix2d fd_hess;
    for (int i = 0; i < 2; ++i) {
      Vec2 e = Vec2::Zero();
      e[i] = h;
      const double g_fd =
          (Field(cg + e, offset, obstacle, a, b) - Field(cg - e, offset, obstacle, a, b)) / (2 * h);
      EXPECT_NEAR(q.gradient[i], g_fd, 1e-5 * (1 + std::abs(g_fd)));
      for (int j = 0; j < 2; ++j) {
        Vec2 f = Vec2::Zero();
        f[j] = h;
        fd_hess(i, j) =
            (Field(cg + e + f, offset, obstacle, a, b) - Field(cg + e - f, offset, obstacle, a, b) -
             Field(cg - e + f, offset, obstacle, a, b) +
             Field(cg - e - f, offset, obstacle, a, b)) /
            (4 * h * h);
      }
    }
    const Eigen::Matrix2d expected = NearestPsd(fd_hess);
    EXPECT_LT((q.hessian - expected).norm(), 1e-3 * (1 + expected.norm())) << "trial " << trial;
    // The projected Hessian has rank one along the line between the closest points: the field
    // gives no sideways curvature, the root of the paper's stall.
    EXPECT_NEAR(q.hessian.determinant(), 0.0, 1e-8 * (1 + q.hessian.squaredNorm()));
  }
}

TEST(ApfPoseTerm, GradientMatchesFiniteDifferencesInThePose) {
  // The robot's closest point turns with the heading: p_a = c + R(theta) b.
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> u(-1.5, 1.5);
  for (int trial = 0; trial < 100; ++trial) {
    const Vec2 c(u(rng), u(rng)), arm(u(rng), u(rng) * 0.4);
    const Vec2 obstacle = c + arm + Vec2(u(rng), u(rng)).normalized() * (0.4 + std::abs(u(rng)));
    const double a = 3.0, b = 1.8;
    auto field = [&](double x, double y, double dtheta) {
      const double cs = std::cos(dtheta), sn = std::sin(dtheta);
      const Vec2 pa = Vec2(x, y) + Vec2(cs * arm.x() - sn * arm.y(), sn * arm.x() + cs * arm.y());
      return a / std::pow((pa - obstacle).squaredNorm(), b);
    };
    DistanceResult d;
    d.point_a = c + arm;
    d.point_b = obstacle;
    d.distance = (d.point_a - d.point_b).norm();
    d.normal = (d.point_a - d.point_b) / d.distance;
    const ApfPoseQuadratic q = ApfPoseTerm(d, c, a, b, 0.05);
    const double h = 1e-6;
    const double fd[3] = {(field(c.x() + h, c.y(), 0) - field(c.x() - h, c.y(), 0)) / (2 * h),
                          (field(c.x(), c.y() + h, 0) - field(c.x(), c.y() - h, 0)) / (2 * h),
                          (field(c.x(), c.y(), h) - field(c.x(), c.y(), -h)) / (2 * h)};
    for (int i = 0; i < 3; ++i) {
      EXPECT_NEAR(q.gradient[i], fd[i], 1e-5 * (1 + std::abs(fd[i]))) << "trial " << trial;
    }
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(q.hessian);
    EXPECT_GE(eig.eigenvalues().minCoeff(), -1e-9 * (1 + q.hessian.norm()));
  }
}

TEST(ApfTerm, OverlapGivesAFiniteFieldPushingOut) {
  DistanceResult d;
  d.overlap = true;
  d.distance = 0.0;
  d.normal = Vec2(0.0, 1.0);
  d.penetration = 0.2;
  const ApfQuadratic q = ApfTerm(d, 3.0, 1.8, 0.05);
  EXPECT_TRUE(std::isfinite(q.value));
  EXPECT_TRUE(q.hessian.allFinite());
  EXPECT_LT(q.gradient.y(), 0.0);  // decreasing the cost means moving along +normal
  EXPECT_NEAR(q.gradient.x(), 0.0, 1e-9);
  EXPECT_NEAR(q.value, ApfValue(0.0, 3.0, 1.8, 0.05), 1e-9 * q.value);
}

}  // namespace
}  // namespace wardfleet::controller
