#pragma once
// The artificial potential field of paper Eq. (15)-(17), and its quadratic approximation in the
// robot's C.G. position (X, Y) for the linear MPC (Sec. III.C).

#include <Eigen/Core>

#include "wardfleet/controller/geometry.hpp"

namespace wardfleet::controller {

/// Eq. (15): APF = a / ((xx_i - xx)^2 + (yy_i - yy)^2)^b for the closest points of robot and
/// obstacle, with (xx, yy) = (X + p, Y + q), Eq. (16)-(17): the offsets p, q are held fixed, so the
/// field is a function of the C.G. position. The squared distance is floored at min_distance^2.
struct ApfQuadratic {
  double value = 0.0;                                 ///< Eq. (15) at the operating point
  Vec2 gradient = Vec2::Zero();                       ///< d APF / d(X, Y)
  Eigen::Matrix2d hessian = Eigen::Matrix2d::Zero();  ///< projected to positive semi-definite
};

/// The APF term of one obstacle or wall from the robot-obstacle distance query (robot = shape A).
/// When the shapes overlap, the closest points are replaced by `min_distance` along the
/// separating normal, so that the field still pushes the robot out.
ApfQuadratic ApfTerm(const DistanceResult& d, double a, double b, double min_distance);

/// The same field as a function of the robot's whole pose (X, Y, theta): the robot's closest
/// point moves with the C.G. and turns with the heading, p_a = (X, Y) + R(theta) b, so turning the
/// footprint towards a wall raises the field (wardfleet's `proposed` customisation; the paper's
/// quadratic is in (X, Y) only, docs/controller.md). `centre` is the C.G. at the operating point.
/// Gradient and Hessian are with respect to (X, Y, theta); the Hessian (J' H J plus the rotation's
/// own curvature) is projected to the nearest PSD matrix, as the paper does in (X, Y).
struct ApfPoseQuadratic {
  double value = 0.0;
  Eigen::Vector3d gradient = Eigen::Vector3d::Zero();
  Eigen::Matrix3d hessian = Eigen::Matrix3d::Zero();
};
ApfPoseQuadratic ApfPoseTerm(const DistanceResult& d, const Vec2& centre, double a, double b,
                             double min_distance);

/// Eq. (15) only (no derivatives), with the same floor.
double ApfValue(double distance, double a, double b, double min_distance);

/// The nearest positive semi-definite matrix in the Frobenius norm: eigendecomposition with the
/// negative eigenvalues set to zero (Sec. III.C, after Rasekhipour et al.).
Eigen::Matrix2d NearestPsd(const Eigen::Matrix2d& h);
Eigen::Matrix3d NearestPsd(const Eigen::Matrix3d& h);

}  // namespace wardfleet::controller
