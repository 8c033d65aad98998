#include "wardfleet/controller/mpc.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>

#include "wardfleet/controller/apf.hpp"
#include "wardfleet/controller/candidates.hpp"
#include "wardfleet/controller/model.hpp"

namespace wardfleet::controller {

const char* ToString(MpcStatus status) {
  switch (status) {
    case MpcStatus::kOptimal:
      return "optimal";
    case MpcStatus::kFallbackInfeasible:
      return "fallback_infeasible";
    case MpcStatus::kFallbackSolverLimit:
      return "fallback_solver_limit";
    case MpcStatus::kFallbackNumerical:
      return "fallback_numerical";
    case MpcStatus::kFallbackInvalidInput:
      return "fallback_invalid_input";
  }
  return "unknown";
}

namespace {

constexpr int kNx = kNumStates;
constexpr int kNu = kNumInputs;
// Separation constraints per horizon step: the two footprint corners nearest each of the two
// nearest walls and each of the two nearest obstacles.
constexpr int kSeparationRowsPerStep = 8;
// m/s; the nonlinear speed difference of a plan may exceed the bound by this before Step()
// re-linearises the constraint about the plan.
constexpr double kSpeedDifferenceSlack = 0.005;

bool AllFinite(const MpcInput& in) {
  if (!in.state.allFinite() || !in.previous_input.allFinite()) return false;
  for (const ReferencePoint& r : in.reference) {
    if (!std::isfinite(r.x) || !std::isfinite(r.y) || !std::isfinite(r.heading) ||
        !std::isfinite(r.v_f) || !std::isfinite(r.v_r)) {
      return false;
    }
  }
  for (const Obstacle& o : in.obstacles) {
    if (!std::isfinite(o.pose.x) || !std::isfinite(o.pose.y) || !std::isfinite(o.pose.heading) ||
        !o.velocity.allFinite() || !std::isfinite(o.turn_rate) || o.shape.size() < 3) {
      return false;
    }
  }
  for (const Segment& w : in.walls) {
    if (!w.a.allFinite() || !w.b.allFinite()) return false;
  }
  return true;
}

// Validate() before any member is sized from the values, so that a bad value is reported by
// name rather than as a bad size further down.
template <typename T>
T Validated(T value) {
  value.Validate();
  return value;
}

// The steering that drives the reference from point a to a + 1: each wheel along its velocity in
// the reference's rigid motion, rolling forward or backward as the reference's signed wheel speed
// says (at 90 degrees, steering -90 forward is steering +90 backward). A wheel that does not move
// there keeps its angle in *u.
void ReferenceSteering(std::span<const ReferencePoint> reference, std::size_t a,
                       const VehicleGeometry& geometry, const MpcSettings& s, Input* u) {
  const std::size_t b = std::min(a + 1, reference.size() - 1);
  const ReferencePoint& r0 = reference[a];
  const ReferencePoint& r1 = reference[b];
  const double c = std::cos(r0.heading), sn = std::sin(r0.heading);
  const Vec2 dw(r1.x - r0.x, r1.y - r0.y);
  const Vec2 body(c * dw.x() + sn * dw.y(), -sn * dw.x() + c * dw.y());
  const double turn = WrapAngle(r1.heading - r0.heading);
  const Vec2 wheel[2] = {body + Vec2(0.0, turn * geometry.l_f),
                         body - Vec2(0.0, turn * geometry.l_r)};
  const double speed[2] = {r1.v_f, r1.v_r};
  for (int w = 0; w < 2; ++w) {
    if (wheel[w].norm() <= 1e-4) continue;
    const bool backward = std::abs(speed[w]) > 1e-6 ? speed[w] < 0.0 : wheel[w].x() < 0.0;
    const Vec2 v = backward ? Vec2(-wheel[w]) : wheel[w];
    (*u)[kDeltaF + w] =
        std::clamp(std::atan2(v.y(), v.x()), s.u_min[kDeltaF + w], s.u_max[kDeltaF + w]);
  }
}

}  // namespace

class MpcController::Impl {
 public:
  Impl(VehicleGeometry geometry, MpcSettings settings)
      : geometry_(Validated(geometry)),
        s_(Validated(settings)),
        np_(settings.horizon_steps),
        nc_(settings.control_steps),
        nz_(kNu * settings.control_steps),
        solver_(kNu * settings.control_steps, MaxRows(settings)),
        scorer_(geometry, settings) {
    form_ = s_.variant == Variant::kPaper ? ModelForm::kPaperPrinted : ModelForm::kRigidBody;
    predict_over_horizon_ = s_.variant != Variant::kPlain;
    speed_difference_constraint_ = s_.variant != Variant::kPlain;
    remedy_ = s_.variant != Variant::kPaper;
    heading_terms_ = s_.apf_heading_terms && s_.variant != Variant::kPaper;
    wall_constraints_ = s_.wall_constraints && s_.variant != Variant::kPaper;
    obstacle_constraints_ = s_.obstacle_constraints && s_.variant != Variant::kPaper;
    heading_error_bound_ = s_.variant != Variant::kPaper ? s_.max_heading_error : 0.0;
    wall_apf_along_path_ = s_.variant != Variant::kPaper ? s_.wall_apf_along_path : 1.0;
    wall_apf_reference_clearance_ =
        s_.variant != Variant::kPaper ? s_.wall_apf_reference_clearance : 0.0;
    reference_seed_speed_ = s_.variant != Variant::kPaper ? s_.reference_seed_speed : 0.0;
    align_error_ = s_.variant != Variant::kPaper && reference_seed_speed_ > 0.0
                       ? s_.standstill_align_error
                       : 0.0;
    x0_.resize(np_ + 1);
    u0_.resize(np_);
    A_.resize(np_);
    B_.resize(np_);
    d_.resize(np_);
    plan_.assign(np_, Input::Zero());
    s_pred_.resize(kNx * np_);
    S_.resize(kNx * np_, nz_);
    W_.resize((kNx + 3) * np_, nz_);
    H_.resize(nz_, nz_);
    g_apf_.resize(nz_);
    g_.resize(nz_);
    z_.resize(nz_);
    best_z_.resize(nz_);
    track_residual_.resize(kNx * np_);
    const int m = MaxRows(s_);
    A_rows_.resize(m, nz_);
    lbA_.resize(m);
    ubA_.resize(m);
    lb_.resize(nz_);
    ub_.resize(nz_);
    for (int j = 0; j < nc_; ++j) {
      lb_.segment<kNu>(kNu * j) = s_.du_min;
      ub_.segment<kNu>(kNu * j) = s_.du_max;
    }
    result_.predicted_states.resize(np_);
    result_.planned_inputs.resize(np_);
    obstacle_extent_.reserve(64);
    warm_active_.reserve(nz_ + MaxRows(s_));
    for (auto& a : candidate_active_) a.reserve(nz_ + MaxRows(s_));
    refine_x_.resize(np_ + 1);
    refine_u_.resize(np_);
  }

  static int MaxRows(const MpcSettings& s) {
    // u bounds (Eq. 24) for N_c steps; v_f/v_r bounds (Eq. 25) and the heading bound for N_p
    // states; the wheel-speed difference (Eq. 26) at both ends of the N_p sample periods (at
    // most); and up to kSeparationRowsPerStep separation constraints per horizon step.
    return kNu * s.control_steps + 2 * s.horizon_steps + s.horizon_steps + 2 * s.horizon_steps +
           kSeparationRowsPerStep * s.horizon_steps;
  }

  const MpcResult& Step(const MpcInput& in);
  void Reset() {
    have_plan_ = false;
    last_side_ = 0;
    warm_active_.clear();
  }

  VehicleGeometry geometry_;
  MpcSettings s_;
  int np_, nc_, nz_;
  ModelForm form_ = ModelForm::kRigidBody;
  bool predict_over_horizon_ = true;
  bool speed_difference_constraint_ = true;
  bool remedy_ = true;
  bool heading_terms_ = true;
  bool wall_constraints_ = true;
  bool obstacle_constraints_ = true;
  double heading_error_bound_ = 0.0;  // rad; 0: none
  double wall_apf_along_path_ = 1.0;  // 1: the walls' APF as Eq. (15)
  double wall_apf_reference_clearance_ = 0.0;  // m; 0: the walls' APF as Eq. (15)
  double reference_seed_speed_ = 0.0;          // m/s; 0: always the held or previous inputs
  double align_error_ = 0.0;                   // rad; 0: no steering alignment at standstill
  DenseQpSolver solver_;
  CandidateScorer scorer_;
  QpObserver* observer_ = nullptr;

 private:
  void BuildOperatingTrajectory(const MpcInput& in);
  void BuildPrediction(const MpcInput& in);
  // The operating state and the obstacles' prediction time of horizon step i (state k+i+1);
  // without prediction (kPlain) both stay at the present.
  const State& OperatingState(int i) const { return predict_over_horizon_ ? x0_[i + 1] : x0_[0]; }
  double PredictionTime(int i) const {
    return predict_over_horizon_ ? (i + 1) * s_.sample_time : 0.0;
  }
  ConvexPolygon Footprint(const State& x) const {
    return ConvexPolygon::Rectangle(Pose2{x[kX], x[kY], x[kTheta]}, geometry_.length,
                                    geometry_.width);
  }
  // The z = 0 prediction's pose at step i minus the operating pose xo (heading wrapped): where
  // the linearisations of the APF and of the separation constraints start from.
  Eigen::Vector3d PoseOffset(int i, const State& xo) const {
    Eigen::Vector3d e = s_pred_.segment<3>(kNx * i) - xo.head<3>();
    e[2] = WrapAngle(e[2]);
    return e;
  }
  void AddApf(const MpcInput& in);
  int BuildConstraints(const MpcInput& in);
  int AddSeparationConstraints(const MpcInput& in, int row);
  int SpeedDifferenceRows(const MpcInput& in, int row, std::span<const State> lin_x,
                          std::span<const Input> lin_u);
  double PlanSpeedDifference(const MpcInput& in) const;
  void TrackingGradient(std::span<const ReferencePoint> reference, Eigen::VectorXd* g);
  const MpcResult& Fallback(const MpcInput& in, MpcStatus status);
  const MpcResult* AlignAtStandstill(const MpcInput& in);
  void FinishWith(const MpcInput& in, const Eigen::VectorXd& z);

  // Operating trajectory zeta_0(k+i), u_0(k+i) and the linearisation of Eq. (10)-(13).
  std::vector<State> x0_;
  std::vector<Input> u0_;
  std::vector<StateMatrix> A_;
  std::vector<InputMatrix> B_;
  std::vector<State> d_;
  // Condensed prediction: zeta(k+i+1) = s_pred_[5i..5i+4] + S_[5i..5i+4, :] z.
  Eigen::VectorXd s_pred_;
  Eigen::MatrixXd S_;
  Eigen::MatrixXd W_;  // square-root rows of the cost Hessian: tracking and APF
  Eigen::MatrixXd H_;
  Eigen::VectorXd g_apf_, g_, z_, best_z_, track_residual_;
  Eigen::MatrixXd A_rows_;
  Eigen::VectorXd lbA_, ubA_, lb_, ub_;
  std::vector<double> obstacle_extent_;
  std::vector<State> refine_x_;
  std::vector<Input> refine_u_;
  bool have_plan_ = false;
  std::vector<Input> plan_;
  int last_side_ = 0;
  // Active sets (DenseQpSolver::active_set) of the last applied solution and of each candidate.
  std::vector<int> warm_active_;
  std::vector<int> candidate_active_[CandidateScorer::kMaxCandidates];
  int num_rows_ = 0;
  int speed_difference_row_ = 0;  // first row of Eq. (26)
  MpcResult result_;
};

void MpcController::Impl::BuildOperatingTrajectory(const MpcInput& in) {
  const double ts = s_.sample_time;
  x0_[0] = in.state;
  // At standstill the bilinear model linearised about held inputs cannot see what steering does
  // (no speed) nor what speed does with the wheels straight: a route that starts with a turn in
  // place made the bed crab or wait. There the operating inputs are those that would drive the
  // reference instead: each wheel steered along its velocity in the reference's rigid motion,
  // accelerated towards its reference speed.
  const bool from_reference =
      predict_over_horizon_ && reference_seed_speed_ > 0.0 &&
      std::abs(in.state[kVf]) < reference_seed_speed_ &&
      std::abs(in.state[kVr]) < reference_seed_speed_;
  Input held = in.previous_input;
  for (int i = 0; i < np_; ++i) {
    if (from_reference) {
      Input u = held;
      const std::size_t a = static_cast<std::size_t>(i);
      ReferenceSteering(in.reference, a, geometry_, s_, &u);
      u0_[i] = u;
      held = u;
    } else if (predict_over_horizon_ && have_plan_) {
      // The previously generated inputs, shifted by one step (Sec. III.B), the last one held.
      u0_[i] = plan_[std::min(i + 1, np_ - 1)];
    } else {
      u0_[i] = in.previous_input;
    }
  }
  for (int i = 0; i < np_; ++i) {
    if (from_reference) {
      // Accelerations towards the reference's wheel speeds along the rollout.
      const ReferencePoint& r = in.reference[static_cast<std::size_t>(i)];
      const double target[2] = {r.v_f, r.v_r};
      for (int w = 0; w < 2; ++w) {
        u0_[i][kAf + w] = std::clamp((target[w] - x0_[i][kVf + w]) / ts, s_.u_min[kAf + w],
                                     s_.u_max[kAf + w]);
      }
    }
    State f;
    DerivativeAndJacobians(form_, geometry_, x0_[i], u0_[i], &f, &A_[i], &B_[i]);
    // Eq. (10)-(13): A_k = I + Ts df/dzeta, B_k = Ts df/du, zeta_hat = zeta_0 + Ts f,
    // d_k = zeta_hat - A_k zeta_0 - B_k u_0.
    A_[i] = StateMatrix::Identity() + ts * A_[i];
    B_[i] *= ts;
    const State x_hat = x0_[i] + ts * f;
    d_[i] = x_hat - A_[i] * x0_[i] - B_[i] * u0_[i];
    // Without prediction (kPlain), every step is linearised at the current state.
    x0_[i + 1] = predict_over_horizon_ ? x_hat : in.state;
  }
}

void MpcController::Impl::BuildPrediction(const MpcInput& in) {
  // Augmented model Eq. (14) condensed: u(k+i) = u(k-1) + sum_{j <= min(i, Nc-1)} du(k+j), so
  // zeta(k+i+1) = A_i zeta(k+i) + B_i u(k+i) + d_i is affine in z = [du(k); ...; du(k+Nc-1)].
  S_.setZero();
  State s = in.state;
  for (int i = 0; i < np_; ++i) {
    const int cols = kNu * std::min(i + 1, nc_);
    auto Si = S_.block(kNx * i, 0, kNx, nz_);
    if (i > 0) {
      const int prev_cols = kNu * std::min(i, nc_);
      Si.leftCols(prev_cols).noalias() =
          A_[i] * S_.block(kNx * (i - 1), 0, kNx, nz_).leftCols(prev_cols);
    }
    for (int j = 0; j * kNu < cols; ++j) Si.block<kNx, kNu>(0, kNu * j) += B_[i];
    s = A_[i] * s + B_[i] * in.previous_input + d_[i];
    s_pred_.segment<kNx>(kNx * i) = s;
  }
}

void MpcController::Impl::AddApf(const MpcInput& in) {
  // Eq. (15)-(17) for every obstacle and wall at every horizon step, approximated as a quadratic
  // about the operating trajectory: in (X, Y) as in the paper, or in (X, Y, theta) with
  // apf_heading_terms. Its PSD Hessian enters W_ as square-root rows.
  g_apf_.setZero();
  const double cutoff = s_.apf_cutoff_distance;
  const double robot_radius = 0.5 * std::hypot(geometry_.length, geometry_.width);
  auto accumulate = [&](const DistanceResult& d, const Vec2& centre, double a, double b,
                        Eigen::Vector3d* grad, Eigen::Matrix3d* hess) {
    if (heading_terms_) {
      const ApfPoseQuadratic q = ApfPoseTerm(d, centre, a, b, s_.apf_min_distance);
      *grad += q.gradient;
      *hess += q.hessian;
    } else {
      const ApfQuadratic q = ApfTerm(d, a, b, s_.apf_min_distance);
      grad->head<2>() += q.gradient;
      hess->topLeftCorner<2, 2>() += q.hessian;
    }
  };
  for (int i = 0; i < np_; ++i) {
    const State& xo = OperatingState(i);
    const double t = PredictionTime(i);
    const Vec2 p0(xo[kX], xo[kY]);
    const ConvexPolygon robot = Footprint(xo);
    Eigen::Vector3d grad = Eigen::Vector3d::Zero();
    Eigen::Matrix3d hess = Eigen::Matrix3d::Zero();
    for (std::size_t k = 0; k < in.obstacles.size(); ++k) {
      const Obstacle& o = in.obstacles[k];
      const Pose2 pose = PredictPose(o, t);
      const double reach = robot_radius + obstacle_extent_[k] + cutoff;
      if ((Vec2(pose.x, pose.y) - p0).squaredNorm() > reach * reach) continue;
      const DistanceResult d = Distance(robot, o.shape.Transformed(pose));
      if (d.distance > cutoff) continue;
      accumulate(d, p0, s_.a_obs, s_.b_obs, &grad, &hess);
    }
    Eigen::Vector3d wall_grad = Eigen::Vector3d::Zero();
    Eigen::Matrix3d wall_hess = Eigen::Matrix3d::Zero();
    const ReferencePoint& r = in.reference[static_cast<std::size_t>(i)];
    const ConvexPolygon at_reference =
        ConvexPolygon::Rectangle(Pose2{r.x, r.y, r.heading}, geometry_.length, geometry_.width);
    for (const Segment& w : in.walls) {
      if (PointSegmentDistance(p0, w) > robot_radius + cutoff) continue;
      DistanceResult d = Distance(robot, w);
      if (d.distance > cutoff) continue;
      if (wall_apf_reference_clearance_ > 0.0 && !d.overlap) {
        // Where the reference passes closer than wall_apf_reference_clearance to this wall, the
        // wall's field is that of the wall moved back by the difference: the route was planned
        // to pass there, and the wall's full field held the robot off it (the bed's heading
        // 15 degrees behind a route that turns it in a 3 m corridor towards a door). The field
        // keeps its direction and growth; the separation constraints keep the real margin.
        const double shift =
            wall_apf_reference_clearance_ - Distance(at_reference, w).distance;
        if (shift > 0.0) {
          d.distance += shift;
          d.point_b -= shift * d.normal;
          if (d.distance > cutoff) continue;
        }
      }
      accumulate(d, p0, s_.a_boundary, s_.b_boundary, &wall_grad, &wall_hess);
    }
    if (wall_apf_along_path_ < 1.0) {
      // The walls' push back along the reference direction scaled by wall_apf_along_path: the
      // reference runs where the walls leave room, so that push only holds the robot back (at a
      // door both jambs lie ahead of its nose and it stopped in front of them). Across the
      // reference, in the heading, a push forward and the curvature are Eq. (15) as is.
      const double h = in.reference[static_cast<std::size_t>(i)].heading;
      const Eigen::Vector3d t(std::cos(h), std::sin(h), 0.0);
      const double back = wall_grad.dot(t);  // > 0: moving along the reference costs
      if (back > 0.0) wall_grad -= (1.0 - wall_apf_along_path_) * back * t;
    }
    grad += wall_grad;
    hess += wall_hess;
    // Quadratic in the predicted pose q = s + S z about q0:
    //   g'(q - q0) + 1/2 (q - q0)' H (q - q0),  q - q0 = e + S_pose z.
    const auto Spose = S_.block(kNx * i, 0, 3, nz_);
    const Eigen::Vector3d e = PoseOffset(i, xo);
    g_apf_.noalias() += Spose.transpose() * (grad + hess * e);
    // H = sum_k lambda_k v_k v_k' (each term is PSD, so is the sum): rows sqrt(lambda_k) v_k' S.
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig;
    eig.computeDirect(hess);
    for (int k = 0; k < 3; ++k) {
      const double lambda = std::max(eig.eigenvalues()[k], 0.0);
      W_.row(kNx * np_ + 3 * i + k).noalias() =
          std::sqrt(lambda) * eig.eigenvectors().col(k).transpose() * Spose;
    }
  }
}

int MpcController::Impl::BuildConstraints(const MpcInput& in) {
  int row = 0;
  A_rows_.setZero();
  const Input& u_prev = in.previous_input;
  // Eq. (24): u_min <= u(k-1) + sum_{l<=j} du(k+l) <= u_max, j < N_c.
  for (int j = 0; j < nc_; ++j) {
    for (int k = 0; k < kNu; ++k, ++row) {
      for (int l = 0; l <= j; ++l) A_rows_(row, kNu * l + k) = 1.0;
      lbA_[row] = s_.u_min[k] - u_prev[k];
      ubA_[row] = s_.u_max[k] - u_prev[k];
    }
  }
  // Eq. (25): eta_min <= eta(k+i) <= eta_max on the wheel speeds (X, Y, theta are unbounded).
  for (int i = 0; i < np_; ++i) {
    for (int k : {kVf, kVr}) {
      A_rows_.row(row) = S_.row(kNx * i + k);
      lbA_[row] = s_.wheel_speed_min - s_pred_[kNx * i + k];
      ubA_[row] = s_.wheel_speed_max - s_pred_[kNx * i + k];
      ++row;
    }
  }
  if (heading_error_bound_ > 0.0) {
    // |theta(k+i) - theta_ref(k+i)| <= max_heading_error: a bed does not turn across its
    // corridor. Where the robot is already farther off, no farther than it is now.
    const double now = std::abs(WrapAngle(in.state[kTheta] - in.reference[0].heading));
    const double b = std::max(heading_error_bound_, now + 1e-3);
    for (int i = 0; i < np_; ++i) {
      const double theta = s_pred_[kNx * i + kTheta];
      const double ref =
          theta + WrapAngle(in.reference[static_cast<std::size_t>(i)].heading - theta);
      A_rows_.row(row) = S_.row(kNx * i + kTheta);
      lbA_[row] = ref - b - theta;
      ubA_[row] = ref + b - theta;
      ++row;
    }
  }
  speed_difference_row_ = row;
  if (speed_difference_constraint_) row = SpeedDifferenceRows(in, row, x0_, u0_);
  return AddSeparationConstraints(in, row);
}

int MpcController::Impl::SpeedDifferenceRows(const MpcInput& in, int row,
                                             std::span<const State> lin_x,
                                             std::span<const Input> lin_u) {
  // Eq. (18)-(19), (26): |v_f cos d_f - v_r cos d_r| <= bound, linearised about (lin_x, lin_u):
  // the operating trajectory, or the first solution when Step() refines. Steering is held over
  // each period and the speeds change linearly, so the difference is linear in time within a
  // period: bounding it at both ends bounds it throughout.
  const Input& u_prev = in.previous_input;
  const double bound = s_.speed_difference_bound;
  for (int i = 0; i < np_; ++i) {
    const int ju = std::min(i, nc_ - 1);  // du(k+l), l <= ju, make up u(k+i)
    const double df0 = lin_u[i][kDeltaF], dr0 = lin_u[i][kDeltaR];
    for (int end = 0; end < 2; ++end) {
      // From N_c on the steering is held, so the start of period i is the end of period i - 1
      // in the decision variables: a second, nearly parallel row only slows the dual method.
      if (end == 0 && i >= nc_) continue;
      const int state_index = i + end;  // zeta(k+i) or zeta(k+i+1)
      const State& xo = lin_x[state_index];
      const double vf0 = xo[kVf], vr0 = xo[kVr];
      const double g0 = SpeedDifference(vf0, vr0, df0, dr0);
      const double gvf = std::cos(df0), gvr = -std::cos(dr0);
      const double gdf = -vf0 * std::sin(df0), gdr = vr0 * std::sin(dr0);
      double constant = g0 + gdf * (u_prev[kDeltaF] - df0) + gdr * (u_prev[kDeltaR] - dr0);
      A_rows_.row(row).setZero();
      if (state_index > 0) {
        const int base = kNx * (state_index - 1);
        A_rows_.row(row) = gvf * S_.row(base + kVf) + gvr * S_.row(base + kVr);
        constant += gvf * (s_pred_[base + kVf] - vf0) + gvr * (s_pred_[base + kVr] - vr0);
      }
      for (int l = 0; l <= ju; ++l) {
        A_rows_(row, kNu * l + kDeltaF) += gdf;
        A_rows_(row, kNu * l + kDeltaR) += gdr;
      }
      double b = bound;
      if (state_index == 0) {
        // The current speeds are measured, not decided: where they already violate the bound
        // with the current steering, only require no worse, so that the QP stays feasible.
        b = std::max(bound, std::abs(SpeedDifference(in.state[kVf], in.state[kVr], u_prev[kDeltaF],
                                                     u_prev[kDeltaR])));
      }
      lbA_[row] = -b - constant;
      ubA_[row] = b - constant;
      ++row;
    }
  }
  return row;
}

double MpcController::Impl::PlanSpeedDifference(const MpcInput& in) const {
  // The nonlinear Eq. (18) along the applied plan, at both ends of every period.
  double worst = 0.0;
  for (int i = 0; i < np_; ++i) {
    const Input& u = plan_[i];
    const State& a = i == 0 ? in.state : result_.predicted_states[i - 1];
    const State& b = result_.predicted_states[i];
    worst = std::max({worst, std::abs(SpeedDifference(a[kVf], a[kVr], u[kDeltaF], u[kDeltaR])),
                      std::abs(SpeedDifference(b[kVf], b[kVr], u[kDeltaF], u[kDeltaR]))});
  }
  return worst;
}

int MpcController::Impl::AddSeparationConstraints(const MpcInput& in, int row) {
  if (!wall_constraints_ && !obstacle_constraints_) return row;
  // For each horizon step, the nearest walls and obstacles within range, each as a separating
  // line at the operating pose: its point p on the wall or obstacle and its unit normal n towards
  // the robot. The two footprint corners nearest the line must stay on the robot's side,
  // n'(c(X, Y, theta) - p) >= r, linearised: c = c0 + [I, perp(c0 - cg0)] (q - q0).
  struct Separation {
    double distance = std::numeric_limits<double>::infinity();
    Vec2 n = Vec2::UnitX(), p = Vec2::Zero();
    double margin = 0.0;
  };
  constexpr int kPerKind = kSeparationRowsPerStep / 4;  // lines per kind; two corners each
  auto keep_nearest = [](std::array<Separation, kPerKind>* list, const Separation& s) {
    for (int k = 0; k < kPerKind; ++k) {
      if (s.distance < (*list)[k].distance) {
        for (int m = kPerKind - 1; m > k; --m) (*list)[m] = (*list)[m - 1];
        (*list)[k] = s;
        return;
      }
    }
  };
  const Vec2 cg_now = in.state.head<2>();
  const double range = s_.separation_range;
  for (int i = 0; i < np_; ++i) {
    const State& xo = OperatingState(i);
    const double t = PredictionTime(i);
    const Vec2 cg(xo[kX], xo[kY]);
    const ConvexPolygon robot = Footprint(xo);
    const double robot_radius = robot.BoundingRadius();
    std::array<Separation, kPerKind> walls, obstacles;
    if (wall_constraints_) {
      for (const Segment& seg : in.walls) {
        if (PointSegmentDistance(cg, seg) > range + robot_radius) continue;
        const DistanceResult d = Distance(robot, seg);
        Separation sep{d.overlap ? -d.penetration : d.distance, d.normal, d.point_b,
                       s_.wall_margin};
        if (sep.distance > range) continue;
        // The free side is the side the robot is on now: an operating trajectory that crosses
        // the wall (a previous plan, or the linearisation's error) must not turn the line round.
        Vec2 on_wall_now;
        PointSegmentDistance(cg_now, seg, &on_wall_now);
        const Vec2 away_now = cg_now - on_wall_now;
        if (away_now.norm() < 1e-9) continue;
        if (d.overlap || sep.n.dot(away_now) <= 0.0) {
          PointSegmentDistance(cg, seg, &sep.p);
          sep.n = away_now.normalized();
        }
        keep_nearest(&walls, sep);
      }
    }
    if (obstacle_constraints_) {
      for (std::size_t k = 0; k < in.obstacles.size(); ++k) {
        const Obstacle& o = in.obstacles[k];
        const Pose2 pose = PredictPose(o, t);
        if ((Vec2(pose.x, pose.y) - cg).norm() > range + robot_radius + obstacle_extent_[k]) {
          continue;
        }
        const ConvexPolygon shape = o.shape.Transformed(pose);
        const DistanceResult d = Distance(robot, shape);
        Separation sep{d.overlap ? -d.penetration : d.distance, d.normal, d.point_b,
                       s_.obstacle_margin + std::max(0.0, o.extra_margin)};
        if (sep.distance > range) continue;
        if (d.overlap) {
          // The operating pose is inside the obstacle: separate along the line from the
          // obstacle to where the robot is now, through the obstacle's extreme point.
          const Vec2 away = cg_now - shape.Centroid();
          if (away.norm() < 1e-9) continue;
          sep.n = away.normalized();
          double best = -std::numeric_limits<double>::infinity();
          for (const Vec2& v : shape.vertices()) {
            if (sep.n.dot(v) > best) {
              best = sep.n.dot(v);
              sep.p = v;
            }
          }
        }
        keep_nearest(&obstacles, sep);
      }
    }
    const auto Spose = S_.block(kNx * i, 0, 3, nz_);
    const Eigen::Vector3d e = PoseOffset(i, xo);
    for (const auto* list : {&walls, &obstacles}) {
      for (const Separation& sep : *list) {
        if (!std::isfinite(sep.distance)) continue;
        // The two corners with the smallest signed distance along n.
        std::array<std::pair<double, int>, 4> corners;
        for (int c = 0; c < 4; ++c) corners[c] = {sep.n.dot(robot.vertex(c) - sep.p), c};
        std::sort(corners.begin(), corners.end());
        for (int c = 0; c < 2; ++c) {
          const double h = corners[c].first;
          const Vec2 arm = robot.vertex(corners[c].second) - cg;
          const Eigen::RowVector3d jn(sep.n.x(), sep.n.y(),
                                      sep.n.x() * -arm.y() + sep.n.y() * arm.x());
          // Where the operating trajectory is already closer than the margin, no closer than
          // that (the QP stays feasible: the shifted previous plan is one of its points), and
          // never on the far side.
          const double required = std::min(sep.margin, std::max(h, 0.0));
          A_rows_.row(row).noalias() = jn * Spose;
          lbA_[row] = required - h - jn.dot(e);
          ubA_[row] = std::numeric_limits<double>::infinity();
          ++row;
        }
      }
    }
  }
  return row;
}

void MpcController::Impl::TrackingGradient(std::span<const ReferencePoint> reference,
                                           Eigen::VectorXd* g) {
  // d/dz of sum_i ||zeta(k+i+1) - eta_ref||_Q^2 at z = 0: 2 S' Q (s - r).
  for (int i = 0; i < np_; ++i) {
    const ReferencePoint& r = reference[static_cast<std::size_t>(i)];
    const double theta = s_pred_[kNx * i + kTheta];
    const double e[kNx] = {s_pred_[kNx * i + kX] - r.x, s_pred_[kNx * i + kY] - r.y,
                           WrapAngle(theta - r.heading), s_pred_[kNx * i + kVf] - r.v_f,
                           s_pred_[kNx * i + kVr] - r.v_r};
    for (int k = 0; k < kNx; ++k) track_residual_[kNx * i + k] = 2.0 * s_.q_diag[k] * e[k];
  }
  g->noalias() = S_.transpose() * track_residual_;
  *g += g_apf_;
}

const MpcResult& MpcController::Impl::Fallback(const MpcInput& in, MpcStatus status) {
  result_.status = status;
  result_.chosen_candidate = -1;
  result_.command = SafeFallback(in.state, in.previous_input, s_);
  State x = in.state.allFinite() ? in.state : State::Zero();
  for (int i = 0; i < np_; ++i) {
    Input u = result_.command;
    // Braking holds at standstill rather than reversing.
    for (int w = 0; w < 2; ++w) {
      if (x[kVf + w] * (x[kVf + w] + s_.sample_time * u[kAf + w]) < 0.0) {
        u[kAf + w] = -x[kVf + w] / s_.sample_time;
      }
    }
    x = x + s_.sample_time * Derivative(ModelForm::kRigidBody, geometry_, x, u);
    result_.predicted_states[i] = x;
    result_.planned_inputs[i] = u;
  }
  have_plan_ = false;
  last_side_ = 0;
  warm_active_.clear();
  return result_;
}

const MpcResult* MpcController::Impl::AlignAtStandstill(const MpcInput& in) {
  // At standstill a wheel steered far from where the reference's first motion needs it cannot be
  // turned there by the linearised QP (at zero speed steering changes nothing in the model, and
  // at the wrong angle speed moves the robot the wrong way: a bed asked to turn in place crabbed
  // out of its bay). A drive module is steered before it rolls, so here the wheels are held at
  // rest and turned towards that steering at the rate limit; the QP takes over once both are
  // within standstill_align_error of it.
  if (align_error_ <= 0.0 || !predict_over_horizon_) return nullptr;
  if (std::abs(in.state[kVf]) >= reference_seed_speed_ ||
      std::abs(in.state[kVr]) >= reference_seed_speed_) {
    return nullptr;
  }
  const Input& prev = in.previous_input;
  Input target = prev;
  bool moves = false;
  for (std::size_t a = 0; a + 1 < in.reference.size() && a < static_cast<std::size_t>(np_); ++a) {
    const ReferencePoint& r0 = in.reference[a];
    const ReferencePoint& r1 = in.reference[a + 1];
    if (std::hypot(r1.x - r0.x, r1.y - r0.y) + std::abs(WrapAngle(r1.heading - r0.heading)) >
        1e-3) {
      ReferenceSteering(in.reference, a, geometry_, s_, &target);
      moves = true;
      break;
    }
  }
  if (!moves) return nullptr;
  const double error = std::max(std::abs(target[kDeltaF] - prev[kDeltaF]),
                                std::abs(target[kDeltaR] - prev[kDeltaR]));
  if (error <= align_error_) return nullptr;
  Input u = SafeFallback(in.state, prev, s_);
  for (int w = 0; w < 2; ++w) {
    const int k = kDeltaF + w;
    u[k] = std::clamp(prev[k] + std::clamp(target[k] - prev[k], s_.du_min[k], s_.du_max[k]),
                      s_.u_min[k], s_.u_max[k]);
  }
  result_.status = MpcStatus::kOptimal;
  result_.chosen_candidate = -1;
  result_.command = u;
  State x = in.state;
  for (int i = 0; i < np_; ++i) {
    Input ui = u;
    for (int w = 0; w < 2; ++w) {
      if (x[kVf + w] * (x[kVf + w] + s_.sample_time * ui[kAf + w]) < 0.0) {
        ui[kAf + w] = -x[kVf + w] / s_.sample_time;
      }
    }
    x = x + s_.sample_time * Derivative(ModelForm::kRigidBody, geometry_, x, ui);
    result_.predicted_states[i] = x;
    result_.planned_inputs[i] = ui;
  }
  have_plan_ = false;
  warm_active_.clear();
  return &result_;
}

void MpcController::Impl::FinishWith(const MpcInput& in, const Eigen::VectorXd& z) {
  Input u = in.previous_input;
  for (int i = 0; i < np_; ++i) {
    if (i < nc_) u += z.segment<kNu>(kNu * i);
    plan_[i] = u;
    result_.planned_inputs[i] = u;
    result_.predicted_states[i] =
        s_pred_.segment<kNx>(kNx * i) + S_.block(kNx * i, 0, kNx, nz_) * z;
  }
  // The QP holds the limits to its tolerance; clamp the last 1e-9 so the command is exactly legal.
  result_.command = plan_[0].cwiseMax(s_.u_min).cwiseMin(s_.u_max);
  have_plan_ = true;
  if (speed_difference_constraint_) {
    const int row = speed_difference_row_ + 1;  // zeta(k+1) with u(k)
    // The row is E du + constant with bounds -b - constant .. b - constant.
    const double constant = -0.5 * (lbA_[row] + ubA_[row]);
    result_.linearised_speed_difference = A_rows_.row(row).dot(z) + constant;
  }
}

const MpcResult& MpcController::Impl::Step(const MpcInput& in) {
  if (static_cast<int>(in.reference.size()) < np_) {
    throw std::invalid_argument("MpcController::Step: the reference has " +
                                std::to_string(in.reference.size()) +
                                " points, the horizon needs " + std::to_string(np_));
  }
  result_.candidates.clear();
  result_.qp_iterations = 0;
  result_.linearised_speed_difference = 0.0;
  if (!AllFinite(in)) return Fallback(in, MpcStatus::kFallbackInvalidInput);

  // Each obstacle's reach from its reference point, for the cheap distance pre-checks.
  obstacle_extent_.clear();
  for (const Obstacle& o : in.obstacles) {
    obstacle_extent_.push_back(o.shape.BoundingRadius() + o.shape.Centroid().norm());
  }
  if (const MpcResult* aligned = AlignAtStandstill(in)) return *aligned;
  BuildOperatingTrajectory(in);
  BuildPrediction(in);
  if (!s_pred_.allFinite() || !S_.allFinite()) return Fallback(in, MpcStatus::kFallbackNumerical);

  // Tracking rows of W: sqrt(2 q_k) S_i,k; APF rows follow in AddApf.
  for (int i = 0; i < np_; ++i) {
    for (int k = 0; k < kNx; ++k) {
      W_.row(kNx * i + k) = std::sqrt(2.0 * s_.q_diag[k]) * S_.row(kNx * i + k);
    }
  }
  AddApf(in);
  H_.setZero();
  H_.selfadjointView<Eigen::Lower>().rankUpdate(W_.transpose());
  for (int j = 0; j < nc_; ++j) {
    for (int k = 0; k < kNu; ++k) H_(kNu * j + k, kNu * j + k) += 2.0 * s_.r_diag[k];
  }
  H_.triangularView<Eigen::StrictlyUpper>() = H_.transpose();
  if (!H_.allFinite() || !g_apf_.allFinite()) return Fallback(in, MpcStatus::kFallbackNumerical);
  num_rows_ = BuildConstraints(in);
  if (!solver_.SetHessian(H_)) return Fallback(in, MpcStatus::kFallbackNumerical);
  solver_.SetConstraints(A_rows_.topRows(num_rows_), lbA_.head(num_rows_), ubA_.head(num_rows_),
                         lb_, ub_);

  // Candidate ways round (docs/controller.md); the first is always the reference itself.
  std::span<const ReferencePoint> full = in.reference;
  const int available = static_cast<int>(full.size());
  const int horizon_and_lookahead = remedy_ ? std::min(available, np_ + s_.lookahead_steps) : np_;
  scorer_.Prepare(in.state, full.first(static_cast<std::size_t>(horizon_and_lookahead)),
                  in.obstacles, in.walls, predict_over_horizon_, remedy_);
  const int num_candidates = scorer_.num_candidates();

  int best = -1;
  double best_score = std::numeric_limits<double>::infinity();
  QpStatus first_failure = QpStatus::kOptimal;
  for (int c = 0; c < num_candidates; ++c) {
    TrackingGradient(scorer_.reference(c).first(static_cast<std::size_t>(np_)), &g_);
    // Hot start: the first candidate from the active set applied in the last step, the others
    // from the first candidate's (their QPs differ only in g).
    const std::vector<int>& guess = c == 0 ? warm_active_ : candidate_active_[0];
    const QpInfo info =
        guess.empty() ? solver_.Solve(g_, &z_) : solver_.SolveWithHotStart(g_, guess, &z_);
    const std::span<const int> active = solver_.active_set();
    candidate_active_[c].assign(active.begin(), active.end());
    result_.qp_iterations += info.iterations;
    CandidateReport report;
    report.lateral_shift = scorer_.shift(c);
    report.qp_status = info.status;
    report.qp_iterations = info.iterations;
    if (observer_ != nullptr) {
      char label[64];
      std::snprintf(label, sizeof label, "candidate %d, shift %+.2f m", c, report.lateral_shift);
      const Eigen::MatrixXd a = A_rows_.topRows(num_rows_);
      const Eigen::VectorXd la = lbA_.head(num_rows_), ua = ubA_.head(num_rows_);
      observer_->OnQp(QpRecord{label, &H_, &g_, &a, &la, &ua, &lb_, &ub_, &z_, info});
    }
    if (info.status != QpStatus::kOptimal) {
      if (first_failure == QpStatus::kOptimal) first_failure = info.status;
      report.score = std::numeric_limits<double>::infinity();
      result_.candidates.push_back(report);
      continue;
    }
    if (num_candidates > 1) {
      for (int i = 0; i < np_; ++i) {
        result_.predicted_states[i] =
            s_pred_.segment<kNx>(kNx * i) + S_.block(kNx * i, 0, kNx, nz_) * z_;
      }
      report.score = scorer_.Score(c, result_.predicted_states, z_);
    }
    // Hysteresis: the side in use keeps its place unless another is clearly cheaper.
    const double compared = scorer_.side(c) == last_side_
                                ? report.score * (1.0 - s_.candidate_hysteresis)
                                : report.score;
    if (best < 0 || compared < best_score) {
      best = c;
      best_score = compared;
      best_z_ = z_;
    }
    result_.candidates.push_back(report);
  }
  if (best < 0) {
    const MpcStatus status = first_failure == QpStatus::kInfeasible ? MpcStatus::kFallbackInfeasible
                             : first_failure == QpStatus::kIterationLimit
                                 ? MpcStatus::kFallbackSolverLimit
                                 : MpcStatus::kFallbackNumerical;
    return Fallback(in, status);
  }
  result_.status = MpcStatus::kOptimal;
  result_.chosen_candidate = best;
  last_side_ = scorer_.side(best);
  warm_active_ = candidate_active_[best];
  FinishWith(in, best_z_);
  if (speed_difference_constraint_ &&
      PlanSpeedDifference(in) > s_.speed_difference_bound + kSpeedDifferenceSlack) {
    // The constraint was linearised about the previous plan; where the new plan moved far from
    // it, the nonlinear Eq. (18) exceeds the bound. Linearise again about the new plan and solve
    // once more (same H: only the rows change), keeping the first solution if that fails.
    refine_x_[0] = in.state;
    for (int i = 0; i < np_; ++i) {
      refine_x_[i + 1] = result_.predicted_states[i];
      refine_u_[i] = plan_[i];
    }
    SpeedDifferenceRows(in, speed_difference_row_, refine_x_, refine_u_);
    solver_.SetConstraints(A_rows_.topRows(num_rows_), lbA_.head(num_rows_), ubA_.head(num_rows_),
                           lb_, ub_);
    TrackingGradient(scorer_.reference(best).first(static_cast<std::size_t>(np_)), &g_);
    const QpInfo info = solver_.SolveWithHotStart(g_, warm_active_, &z_);
    result_.qp_iterations += info.iterations;
    if (observer_ != nullptr) {
      const Eigen::MatrixXd a = A_rows_.topRows(num_rows_);
      const Eigen::VectorXd la = lbA_.head(num_rows_), ua = ubA_.head(num_rows_);
      observer_->OnQp(QpRecord{"candidate " + std::to_string(best) + " refined", &H_, &g_, &a, &la,
                               &ua, &lb_, &ub_, &z_, info});
    }
    if (info.status == QpStatus::kOptimal) {
      FinishWith(in, z_);
      const std::span<const int> active = solver_.active_set();
      warm_active_.assign(active.begin(), active.end());
    }
  }
  return result_;
}

MpcController::MpcController(VehicleGeometry geometry, MpcSettings settings)
    : impl_(std::make_unique<Impl>(geometry, settings)) {}
MpcController::~MpcController() = default;
MpcController::MpcController(MpcController&&) noexcept = default;
MpcController& MpcController::operator=(MpcController&&) noexcept = default;

const MpcResult& MpcController::Step(const MpcInput& input) { return impl_->Step(input); }
void MpcController::Reset() { impl_->Reset(); }
void MpcController::set_qp_observer(QpObserver* observer) { impl_->observer_ = observer; }
const MpcSettings& MpcController::settings() const { return impl_->s_; }
const VehicleGeometry& MpcController::geometry() const { return impl_->geometry_; }

Input MpcController::SafeFallback(const State& state, const Input& previous_input,
                                  const MpcSettings& s) {
  Input u;
  const Input prev = previous_input.allFinite() ? previous_input : Input::Zero();
  for (int w = 0; w < 2; ++w) {
    const double v = state[kVf + w];
    // Towards standstill in one period if the limits allow; with an unknown speed, brake as if
    // moving forward.
    double a = std::isfinite(v) ? -v / s.sample_time : s.u_min[kAf + w];
    a = std::clamp(a, s.u_min[kAf + w], s.u_max[kAf + w]);
    a = std::clamp(a, prev[kAf + w] + s.du_min[kAf + w], prev[kAf + w] + s.du_max[kAf + w]);
    u[kAf + w] = std::clamp(a, s.u_min[kAf + w], s.u_max[kAf + w]);
    u[kDeltaF + w] = std::clamp(prev[kDeltaF + w], s.u_min[kDeltaF + w], s.u_max[kDeltaF + w]);
  }
  return u;
}

}  // namespace wardfleet::controller
