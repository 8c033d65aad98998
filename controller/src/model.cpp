#include "wardfleet/controller/model.hpp"

#include <cmath>

namespace wardfleet::controller {

double WrapAngle(double angle) {
  angle = std::remainder(angle, 2.0 * M_PI);  // in [-pi, pi]
  return angle <= -M_PI ? angle + 2.0 * M_PI : angle;
}

double SpeedDifference(double v_f, double v_r, double delta_f, double delta_r) {
  return v_f * std::cos(delta_f) - v_r * std::cos(delta_r);
}

namespace {

// Both forms share X' = v_x cos th - v_y sin th, Y' = v_x sin th + v_y cos th, th' = w with
// v_x = V; they differ in how v_y and w follow from the wheels. Each form fills the body velocity
// and its partial derivatives with respect to (v_f, v_r, d_f, d_r).
struct BodyTerms {
  double vx, vy, w;
  // d/d[v_f, v_r, d_f, d_r]
  Eigen::Vector4d dvx, dvy, dw;
};

BodyTerms Terms(ModelForm form, const VehicleGeometry& g, const State& x, const Input& u) {
  const double L = g.l_f + g.l_r;
  const double vf = x[kVf], vr = x[kVr], df = u[kDeltaF], dr = u[kDeltaR];
  const double cf = std::cos(df), sf = std::sin(df), cr = std::cos(dr), sr = std::sin(dr);
  BodyTerms t;
  // Eq. (6) times cos(beta): V = (v_f cos d_f + v_r cos d_r)/2.
  t.vx = 0.5 * (vf * cf + vr * cr);
  t.dvx << 0.5 * cf, 0.5 * cr, -0.5 * vf * sf, -0.5 * vr * sr;
  if (form == ModelForm::kRigidBody) {
    t.vy = (g.l_r * vf * sf + g.l_f * vr * sr) / L;
    t.dvy << g.l_r * sf / L, g.l_f * sr / L, g.l_r * vf * cf / L, g.l_f * vr * cr / L;
    t.w = (vf * sf - vr * sr) / L;
    t.dw << sf / L, -sr / L, vf * cf / L, -vr * cr / L;
  } else {
    // Eq. (7): tan(beta) = (l_r tan d_f + l_f tan d_r)/L; v_y = v_c sin(beta) = V tan(beta);
    // Eq. (3): w = V (tan d_f - tan d_r)/L.
    const double tf = std::tan(df), tr = std::tan(dr);
    const double sec2f = 1.0 + tf * tf, sec2r = 1.0 + tr * tr;
    const double tb = (g.l_r * tf + g.l_f * tr) / L;
    const Eigen::Vector4d dtb(0.0, 0.0, g.l_r * sec2f / L, g.l_f * sec2r / L);
    t.vy = t.vx * tb;
    t.dvy = t.dvx * tb + t.vx * dtb;
    const double k = (tf - tr) / L;
    const Eigen::Vector4d dk(0.0, 0.0, sec2f / L, -sec2r / L);
    t.w = t.vx * k;
    t.dw = t.dvx * k + t.vx * dk;
  }
  return t;
}

}  // namespace

BodyVelocity BodyVelocityOf(ModelForm form, const VehicleGeometry& geometry, const State& x,
                            const Input& u) {
  const BodyTerms t = Terms(form, geometry, x, u);
  return {t.vx, t.vy, t.w};
}

State Derivative(ModelForm form, const VehicleGeometry& geometry, const State& x, const Input& u) {
  const BodyTerms t = Terms(form, geometry, x, u);
  const double c = std::cos(x[kTheta]), s = std::sin(x[kTheta]);
  State f;
  f << t.vx * c - t.vy * s,  // Eq. (1)
      t.vx * s + t.vy * c,   // Eq. (2)
      t.w,                   // Eq. (3)
      u[kAf],                // Eq. (4)
      u[kAr];                // Eq. (5)
  return f;
}

void DerivativeAndJacobians(ModelForm form, const VehicleGeometry& geometry, const State& x,
                            const Input& u, State* f, StateMatrix* dfdx, InputMatrix* dfdu) {
  const BodyTerms t = Terms(form, geometry, x, u);
  const double c = std::cos(x[kTheta]), s = std::sin(x[kTheta]);
  *f << t.vx * c - t.vy * s, t.vx * s + t.vy * c, t.w, u[kAf], u[kAr];

  // Rows of d[X', Y', th']/d[v_f, v_r, d_f, d_r].
  const Eigen::Vector4d dX = t.dvx * c - t.dvy * s;
  const Eigen::Vector4d dY = t.dvx * s + t.dvy * c;
  dfdx->setZero();
  (*dfdx)(kX, kTheta) = -t.vx * s - t.vy * c;
  (*dfdx)(kY, kTheta) = t.vx * c - t.vy * s;
  (*dfdx)(kX, kVf) = dX[0];
  (*dfdx)(kX, kVr) = dX[1];
  (*dfdx)(kY, kVf) = dY[0];
  (*dfdx)(kY, kVr) = dY[1];
  (*dfdx)(kTheta, kVf) = t.dw[0];
  (*dfdx)(kTheta, kVr) = t.dw[1];

  dfdu->setZero();
  (*dfdu)(kX, kDeltaF) = dX[2];
  (*dfdu)(kX, kDeltaR) = dX[3];
  (*dfdu)(kY, kDeltaF) = dY[2];
  (*dfdu)(kY, kDeltaR) = dY[3];
  (*dfdu)(kTheta, kDeltaF) = t.dw[2];
  (*dfdu)(kTheta, kDeltaR) = t.dw[3];
  (*dfdu)(kVf, kAf) = 1.0;
  (*dfdu)(kVr, kAr) = 1.0;
}

State OtherEndLeading(const State& x) {
  State y;
  y << x[kX], x[kY], WrapAngle(x[kTheta] + M_PI), -x[kVr], -x[kVf];
  return y;
}

Input OtherEndLeading(const Input& u) {
  Input v;
  v << -u[kAr], -u[kAf], u[kDeltaR], u[kDeltaF];
  return v;
}

bool EitherEndMayLead(const VehicleGeometry& geometry) {
  return std::abs(geometry.l_f - geometry.l_r) <= 1e-3;
}

State IntegrateRk4(const VehicleGeometry& geometry, const State& x, const Input& u, double duration,
                   int substeps) {
  const double h = duration / substeps;
  State s = x;
  for (int i = 0; i < substeps; ++i) {
    const State k1 = Derivative(ModelForm::kRigidBody, geometry, s, u);
    const State k2 = Derivative(ModelForm::kRigidBody, geometry, s + 0.5 * h * k1, u);
    const State k3 = Derivative(ModelForm::kRigidBody, geometry, s + 0.5 * h * k2, u);
    const State k4 = Derivative(ModelForm::kRigidBody, geometry, s + h * k3, u);
    s += (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
  }
  return s;
}

}  // namespace wardfleet::controller
