#pragma once
// The robot's kinematic model (paper Sec. III.B, Eq. 1-7) with analytic Jacobians.
//
// Two forms:
//  - kPaperPrinted: Eq. (1)-(7) as printed. With V = (v_f cos d_f + v_r cos d_r)/2 and
//    tan(beta) = (l_r tan d_f + l_f tan d_r)/(l_f + l_r), Eq. (1)-(3) and (6) reduce exactly to
//      X' = V (cos th - tan(beta) sin th),  Y' = V (sin th + tan(beta) cos th),
//      th' = V (tan d_f - tan d_r)/(l_f + l_r),
//    which is singular where tan is: at d_f or d_r = +-pi/2.
//  - kRigidBody: the rigid-body motion that best fits both wheels' velocity vectors (longitudinal
//    components averaged, lateral velocity and yaw rate from the two lateral components):
//      v_x = V,  v_y = (l_r v_f sin d_f + l_f v_r sin d_r)/L,  w = (v_f sin d_f - v_r sin d_r)/L.
//    Wherever the paper's no-slip condition v_f cos d_f = v_r cos d_r holds, V tan d_f =
//    v_f sin d_f and V tan d_r = v_r sin d_r, so both forms agree exactly; this one has no
//    singularity over the whole input range (docs/controller.md).

#include "wardfleet/controller/settings.hpp"
#include "wardfleet/controller/types.hpp"

namespace wardfleet::controller {

enum class ModelForm { kRigidBody, kPaperPrinted };

/// zeta' = f(zeta, u), Eq. (1)-(5).
State Derivative(ModelForm form, const VehicleGeometry& geometry, const State& x, const Input& u);

/// f and its Jacobians df/dzeta (5x5) and df/du (5x4), analytic.
void DerivativeAndJacobians(ModelForm form, const VehicleGeometry& geometry, const State& x,
                            const Input& u, State* f, StateMatrix* dfdx, InputMatrix* dfdu);

/// Body-frame velocity of the C.G. (v_x forward, v_y left, m/s) and yaw rate (rad/s).
struct BodyVelocity {
  double v_x = 0.0;
  double v_y = 0.0;
  double yaw_rate = 0.0;
};
BodyVelocity BodyVelocityOf(ModelForm form, const VehicleGeometry& geometry, const State& x,
                            const Input& u);

/// The wheel speed difference of Eq. (18): v_f cos(delta_f) - v_r cos(delta_r), m/s.
double SpeedDifference(double v_f, double v_r, double delta_f, double delta_r);

/// The same motion described with the robot's other end as its front: heading + pi, the rear
/// module as the front one and the front as the rear, each wheel's speed negated (it rolls the
/// other way in the turned body frame) and its steering angle kept (the wheel's line relative to
/// the body axis is the same). For a robot with l_f == l_r (and its footprint centred on the
/// C.G.) Eq. (1)-(7) hold unchanged in the new description; applied twice, the identity.
/// zeta' = [X, Y, theta + pi, -v_r, -v_f].
State OtherEndLeading(const State& x);
/// u' = [-a_r, -a_f, delta_r, delta_f].
Input OtherEndLeading(const Input& u);
/// Whether the model is the same with either end leading: l_f == l_r (to 1 mm).
bool EitherEndMayLead(const VehicleGeometry& geometry);

/// Integrates the rigid-body model with classic RK4 over `duration` in `substeps` equal steps,
/// inputs held (zero-order hold). The simulation plant of paper-scenarios.md.
State IntegrateRk4(const VehicleGeometry& geometry, const State& x, const Input& u, double duration,
                   int substeps);

}  // namespace wardfleet::controller
