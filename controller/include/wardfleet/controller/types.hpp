#pragma once
// State, input and reference types of the paper's robot model (Eq. 8 and 9).

#include <Eigen/Core>

namespace wardfleet::controller {

inline constexpr int kNumStates = 5;  // N_zeta
inline constexpr int kNumInputs = 4;  // N_u

/// zeta = eta = [X, Y, theta, v_f, v_r]^T, Eq. (8): C.G. position in the world frame (m), heading
/// from +x counter-clockwise (rad), front and rear wheel speeds (m/s).
using State = Eigen::Matrix<double, kNumStates, 1>;
/// u = [a_f, a_r, delta_f, delta_r]^T, Eq. (9): wheel accelerations (m/s^2) and steering angles
/// relative to the body (rad).
using Input = Eigen::Matrix<double, kNumInputs, 1>;
using StateMatrix = Eigen::Matrix<double, kNumStates, kNumStates>;
using InputMatrix = Eigen::Matrix<double, kNumStates, kNumInputs>;

enum StateIndex : int { kX = 0, kY = 1, kTheta = 2, kVf = 3, kVr = 4 };
enum InputIndex : int { kAf = 0, kAr = 1, kDeltaF = 2, kDeltaR = 3 };

/// One point of the reference trajectory eta_Ref (Eq. 20), sampled at the controller's Ts.
struct ReferencePoint {
  double x = 0.0;        ///< m, world frame
  double y = 0.0;        ///< m, world frame
  double heading = 0.0;  ///< rad, the heading the robot should have here
  double v_f = 0.0;      ///< m/s, front wheel speed
  double v_r = 0.0;      ///< m/s, rear wheel speed
};

/// Wraps an angle to (-pi, pi].
double WrapAngle(double angle);

}  // namespace wardfleet::controller
