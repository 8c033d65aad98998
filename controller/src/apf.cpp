#include "wardfleet/controller/apf.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

namespace wardfleet::controller {

double ApfValue(double distance, double a, double b, double min_distance) {
  const double d = std::max(distance, min_distance);
  return a / std::pow(d * d, b);
}

namespace {

// Eq. (15) in r = (xx - xx_i, yy - yy_i), from the obstacle's closest point to the robot's:
// f = a s^-b with s = |r|^2;  grad = -2ab s^(-b-1) r,
// Hess = -2ab s^(-b-1) I + 4ab(b+1) s^(-b-2) r r'. Its eigenvalues are 2ab(2b+1) s^(-b-1) along r
// and -2ab s^(-b-1) across, so the nearest PSD matrix keeps the first: 2ab(2b+1) s^(-b-1) r r'/s
// (closed form, checked against NearestPsd in the tests).
struct RawField {
  double value;
  Vec2 gradient;
  Eigen::Matrix2d hessian;      // as it is (indefinite)
  Eigen::Matrix2d psd_hessian;  // projected
};

RawField Field(const DistanceResult& d, double a, double b, double min_distance) {
  Vec2 r = d.point_a - d.point_b;
  if (d.overlap || d.distance < min_distance) r = d.normal * min_distance;
  const double s = r.squaredNorm();
  const double value = a * std::pow(s, -b);
  const double k1 = 2.0 * b * value / s;  // 2ab s^(-b-1)
  const Eigen::Matrix2d rr = r * r.transpose() / s;
  return {value, -k1 * r, k1 * (2.0 * (b + 1.0) * rr - Eigen::Matrix2d::Identity()),
          k1 * (2.0 * b + 1.0) * rr};
}

}  // namespace

ApfQuadratic ApfTerm(const DistanceResult& d, double a, double b, double min_distance) {
  const RawField f = Field(d, a, b, min_distance);
  return {f.value, f.gradient, f.psd_hessian};
}

ApfPoseQuadratic ApfPoseTerm(const DistanceResult& d, const Vec2& centre, double a, double b,
                             double min_distance) {
  const RawField f = Field(d, a, b, min_distance);
  // p_a = c + R(theta) b_body: dp_a/dtheta = perp(p_a - c), d2p_a/dtheta2 = -(p_a - c).
  const Vec2 arm = d.point_a - centre;
  const Vec2 turn(-arm.y(), arm.x());
  Eigen::Matrix<double, 2, 3> J;
  J << 1.0, 0.0, turn.x(), 0.0, 1.0, turn.y();
  ApfPoseQuadratic q;
  q.value = f.value;
  q.gradient = J.transpose() * f.gradient;
  // The Hessian of Eq. (15) in the pose, J' H J plus the rotation's own curvature
  // grad' d2p_a/dtheta2, projected to the nearest PSD matrix as the paper does in (X, Y).
  Eigen::Matrix3d h = J.transpose() * f.hessian * J;
  h(2, 2) += f.gradient.dot(-arm);
  q.hessian = NearestPsd(h);
  return q;
}

Eigen::Matrix2d NearestPsd(const Eigen::Matrix2d& h) {
  const Eigen::Matrix2d sym = 0.5 * (h + h.transpose());
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig;
  eig.computeDirect(sym);
  const Eigen::Vector2d lambda = eig.eigenvalues().cwiseMax(0.0);
  return eig.eigenvectors() * lambda.asDiagonal() * eig.eigenvectors().transpose();
}

Eigen::Matrix3d NearestPsd(const Eigen::Matrix3d& h) {
  const Eigen::Matrix3d sym = 0.5 * (h + h.transpose());
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig;
  eig.computeDirect(sym);  // closed form for 3x3: this runs for every APF term
  const Eigen::Vector3d lambda = eig.eigenvalues().cwiseMax(0.0);
  return eig.eigenvectors() * lambda.asDiagonal() * eig.eigenvectors().transpose();
}

}  // namespace wardfleet::controller
