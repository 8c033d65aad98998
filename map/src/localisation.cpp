#include "wardfleet/map/localisation.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>

#include "wardfleet/controller/checks.hpp"
#include "wardfleet/controller/model.hpp"

namespace wardfleet::map {

using controller::Require;

namespace {

constexpr double kPi = std::numbers::pi;

// `measured` + k pi nearest to `reference`.
double NearestModPi(double measured, double reference) {
  return reference + controller::WrapAngle(2.0 * (measured - reference)) / 2.0;
}

}  // namespace

// --- ClockOffset ---------------------------------------------------------------------------------

void ClockOffset::Observe(std::int64_t stamp_ns, double arrival) {
  offsets_.push_back(arrival - static_cast<double>(stamp_ns) * 1e-9);
  while (offsets_.size() > window_) offsets_.pop_front();
}

double ClockOffset::offset() const {
  if (offsets_.empty()) throw std::logic_error("ClockOffset: no observation yet");
  return *std::min_element(offsets_.begin(), offsets_.end());
}

double ClockOffset::ToServer(std::int64_t stamp_ns) const {
  return static_cast<double>(stamp_ns) * 1e-9 + offset();
}

// --- Settings ------------------------------------------------------------------------------------

void LocaliserSettings::Validate() const {
  constexpr const char* kOwner = "LocaliserSettings";
  Require(heading_sigma > 0 && heading_sigma <= kPi, kOwner, "heading_sigma", heading_sigma,
          "expected (0, pi] rad");
  Require(speed_noise >= 0 && std::isfinite(speed_noise), kOwner, "speed_noise", speed_noise,
          "expected >= 0 m/s");
  Require(speed_noise_fraction >= 0 && speed_noise_fraction <= 1, kOwner, "speed_noise_fraction",
          speed_noise_fraction, "expected [0, 1]");
  Require(yaw_rate_noise >= 0 && std::isfinite(yaw_rate_noise), kOwner, "yaw_rate_noise",
          yaw_rate_noise, "expected >= 0 rad/s");
  Require(gate_chi2 > 0 && gate_chi2 <= 1000, kOwner, "gate_chi2", gate_chi2, "expected (0, 1000]");
  Require(max_rejections >= 1, kOwner, "max_rejections", max_rejections, "expected >= 1");
  Require(resolve_log_ratio > 0 && std::isfinite(resolve_log_ratio), kOwner, "resolve_log_ratio",
          resolve_log_ratio, "expected > 0");
  Require(prior_log_bonus >= 0 && std::isfinite(prior_log_bonus), kOwner, "prior_log_bonus",
          prior_log_bonus, "expected >= 0");
  Require(reorder_window >= 0 && reorder_window <= 1, kOwner, "reorder_window", reorder_window,
          "expected [0, 1] s");
  Require(odometry_history > reorder_window && std::isfinite(odometry_history), kOwner,
          "odometry_history", odometry_history, "expected > reorder_window s");
  Require(max_extrapolation > 0 && std::isfinite(max_extrapolation), kOwner, "max_extrapolation",
          max_extrapolation, "expected > 0 s");
}

// --- RobotLocaliser ------------------------------------------------------------------------------

RobotLocaliser::RobotLocaliser(const controller::VehicleGeometry& geometry,
                               LocaliserSettings settings)
    : geometry_(geometry), settings_(settings) {
  geometry_.Validate();
  settings_.Validate();
}

void RobotLocaliser::AddOdometry(double t, const WheelState& wheels) {
  ++stats_.odometry;
  auto it = std::upper_bound(odometry_.begin(), odometry_.end(), t,
                             [](double v, const Odo& o) { return v < o.t; });
  odometry_.insert(it, Odo{t, wheels});
  const double latest = odometry_.back().t;
  // Keep the sample in force at the posterior's time and everything after it, within the history.
  while (odometry_.size() >= 2 && ((initialised() && odometry_[1].t <= posterior_t_) ||
                                   odometry_.front().t < latest - settings_.odometry_history)) {
    odometry_.pop_front();
  }
}

std::optional<double> RobotLocaliser::last_odometry() const {
  if (odometry_.empty()) return std::nullopt;
  return odometry_.back().t;
}

void RobotLocaliser::AddDetection(double t, const Vec2& position, const Eigen::Matrix2d& covariance,
                                  double box_heading, std::optional<double> heading_prior) {
  Fix fix{t, position, covariance, box_heading, heading_prior};
  auto it = std::upper_bound(pending_.begin(), pending_.end(), t,
                             [](double v, const Fix& f) { return v < f.t; });
  pending_.insert(it, fix);
  newest_fix_ = std::max(newest_fix_, t);
}

void RobotLocaliser::AdvanceTo(double now) {
  const double up_to = std::max(now, newest_fix_) - settings_.reorder_window;
  std::size_t n = 0;
  while (n < pending_.size() && pending_[n].t <= up_to) ++n;
  for (std::size_t i = 0; i < n; ++i) Apply(pending_[i]);
  pending_.erase(pending_.begin(), pending_.begin() + static_cast<std::ptrdiff_t>(n));
  // Without detections (out of the ISNs' sight, or between frames) the posterior moves on through
  // the odometry to the same horizon, so that it never needs odometry older than the history
  // kept: dead reckoning, its covariance growing, until the next detection.
  if (initialised() && up_to > posterior_t_) {
    for (Hypothesis& h : hypotheses_) Predict(h, posterior_t_, up_to);
    posterior_t_ = up_to;
  }
}

void RobotLocaliser::Start(const Fix& fix) {
  hypotheses_.clear();
  for (int k = 0; k < 2; ++k) {
    Hypothesis h;
    h.x << fix.position.x(), fix.position.y(), controller::WrapAngle(fix.box_heading + k * kPi);
    h.P.setZero();
    h.P.topLeftCorner<2, 2>() = fix.covariance;
    h.P(2, 2) = settings_.heading_sigma * settings_.heading_sigma;
    if (fix.heading_prior &&
        std::abs(controller::WrapAngle(h.x(2) - *fix.heading_prior)) < kPi / 2) {
      h.log_likelihood = settings_.prior_log_bonus;
    }
    hypotheses_.push_back(h);
  }
  posterior_t_ = fix.t;
  last_fix_ = fix.t;
  rejections_ = 0;
  prior_ = fix.heading_prior.has_value();
}

const WheelState* RobotLocaliser::WheelsAt(double t, double t_to) const {
  // The latest sample at or before t (or the first one, if all are later: the robot's first report
  // is the best guess of what it did just before). Too old relative to t_to: none (standing).
  const Odo* in_force = nullptr;
  for (const Odo& o : odometry_) {
    if (o.t <= t) {
      in_force = &o;
    } else {
      break;
    }
  }
  if (in_force == nullptr && !odometry_.empty()) in_force = &odometry_.front();
  if (in_force == nullptr || t_to - in_force->t > settings_.max_extrapolation) return nullptr;
  return &in_force->wheels;
}

void RobotLocaliser::Predict(Hypothesis& h, double t0, double t1) const {
  if (!(t1 > t0)) return;
  // Segment boundaries: the odometry samples' times within (t0, t1).
  std::vector<double> cuts{t0};
  for (const Odo& o : odometry_) {
    if (o.t > t0 && o.t < t1) cuts.push_back(o.t);
  }
  cuts.push_back(t1);
  constexpr double kMaxStep = 0.01;
  for (std::size_t s = 0; s + 1 < cuts.size(); ++s) {
    const double a = cuts[s], b = cuts[s + 1];
    const WheelState* w = WheelsAt(a, a);
    controller::BodyVelocity bv;
    double speed = 0.0;
    if (w != nullptr) {
      controller::State zeta;
      zeta << h.x(0), h.x(1), h.x(2), w->v_f, w->v_r;
      controller::Input u;
      u << 0.0, 0.0, w->delta_f, w->delta_r;
      bv = controller::BodyVelocityOf(controller::ModelForm::kRigidBody, geometry_, zeta, u);
      speed = std::hypot(bv.v_x, bv.v_y);
    }
    const int steps = std::max(1, static_cast<int>(std::ceil((b - a) / kMaxStep)));
    const double dt = (b - a) / steps;
    const double q_pos = (settings_.speed_noise * settings_.speed_noise +
                          std::pow(settings_.speed_noise_fraction * speed, 2)) *
                         dt;
    const double q_heading = settings_.yaw_rate_noise * settings_.yaw_rate_noise * dt;
    for (int i = 0; i < steps; ++i) {
      const double th = h.x(2) + 0.5 * bv.yaw_rate * dt;  // midpoint heading
      const double c = std::cos(th), sn = std::sin(th);
      Eigen::Matrix3d F = Eigen::Matrix3d::Identity();
      F(0, 2) = -(bv.v_x * sn + bv.v_y * c) * dt;
      F(1, 2) = (bv.v_x * c - bv.v_y * sn) * dt;
      h.x(0) += (bv.v_x * c - bv.v_y * sn) * dt;
      h.x(1) += (bv.v_x * sn + bv.v_y * c) * dt;
      h.x(2) = controller::WrapAngle(h.x(2) + bv.yaw_rate * dt);
      h.P = F * h.P * F.transpose();
      h.P(0, 0) += q_pos;
      h.P(1, 1) += q_pos;
      h.P(2, 2) += q_heading;
    }
  }
}

void RobotLocaliser::Apply(const Fix& fix) {
  if (!initialised()) {
    Start(fix);
    return;
  }
  if (fix.t < posterior_t_) {
    ++stats_.detections_late;
    return;
  }
  for (Hypothesis& h : hypotheses_) Predict(h, posterior_t_, fix.t);
  posterior_t_ = fix.t;

  // Position update of each hypothesis; gate on the best.
  double best_d2 = std::numeric_limits<double>::infinity();
  struct Innovation {
    Eigen::Vector2d y;
    Eigen::Matrix2d S;
    double d2;
  };
  std::vector<Innovation> innovations;
  for (const Hypothesis& h : hypotheses_) {
    Innovation in;
    in.y = fix.position - h.x.head<2>();
    in.S = h.P.topLeftCorner<2, 2>() + fix.covariance;
    in.d2 = in.y.dot(in.S.ldlt().solve(in.y));
    best_d2 = std::min(best_d2, in.d2);
    innovations.push_back(in);
  }
  if (!(best_d2 <= settings_.gate_chi2)) {
    ++stats_.detections_gated;
    if (++rejections_ >= settings_.max_rejections) {
      ++stats_.restarts;
      Fix restart = fix;
      // What the filter knew of the heading, it still knows (an ambiguous one stays ambiguous).
      const bool known = hypotheses_.size() == 1 || prior_ || fix.heading_prior.has_value();
      if (!restart.heading_prior) restart.heading_prior = hypotheses_.front().x(2);
      Start(restart);
      prior_ = known;
    }
    return;
  }
  rejections_ = 0;
  for (std::size_t k = 0; k < hypotheses_.size(); ++k) {
    Hypothesis& h = hypotheses_[k];
    const Innovation& in = innovations[k];
    // Position: H = [I 0].
    const Eigen::Matrix<double, 3, 2> K = h.P.leftCols<2>() * in.S.inverse();
    h.x += K * in.y;
    h.P = (Eigen::Matrix3d::Identity() - K * Eigen::Matrix<double, 2, 3>::Identity()) * h.P;
    h.log_likelihood += -0.5 * (in.d2 + std::log(in.S.determinant()));
    // Heading: the box heading, pi-ambiguity resolved against this hypothesis.
    const double z = NearestModPi(fix.box_heading, h.x(2));
    const double r = settings_.heading_sigma * settings_.heading_sigma;
    const double s = h.P(2, 2) + r;
    const Eigen::Vector3d Kh = h.P.col(2) / s;
    h.x += Kh * controller::WrapAngle(z - h.x(2));
    h.x(2) = controller::WrapAngle(h.x(2));
    h.P = h.P - Kh * h.P.row(2);
    h.P = 0.5 * (h.P + h.P.transpose());
  }
  if (hypotheses_.size() == 2) {
    const double diff = hypotheses_[0].log_likelihood - hypotheses_[1].log_likelihood;
    if (std::abs(diff) > settings_.resolve_log_ratio) {
      hypotheses_.erase(hypotheses_.begin() + (diff > 0 ? 1 : 0));
    }
  }
  const double top = std::max_element(hypotheses_.begin(), hypotheses_.end(),
                                      [](const Hypothesis& a, const Hypothesis& b) {
                                        return a.log_likelihood < b.log_likelihood;
                                      })
                         ->log_likelihood;
  for (Hypothesis& h : hypotheses_) h.log_likelihood -= top;
  last_fix_ = fix.t;
  ++stats_.detections_fused;
}

PoseEstimate RobotLocaliser::EstimateAt(double t) const {
  if (!initialised()) throw std::logic_error("RobotLocaliser::EstimateAt before any detection");
  Hypothesis h = *std::max_element(
      hypotheses_.begin(), hypotheses_.end(),
      [](const Hypothesis& a, const Hypothesis& b) { return a.log_likelihood < b.log_likelihood; });
  Predict(h, posterior_t_, t);
  PoseEstimate e;
  e.t = std::max(t, posterior_t_);
  e.pose = Pose2{h.x(0), h.x(1), h.x(2)};
  e.covariance = h.P;
  if (const WheelState* w = WheelsAt(e.t, e.t)) e.wheels = *w;
  e.heading_resolved = hypotheses_.size() == 1;
  e.heading_ambiguous = hypotheses_.size() == 2 && !prior_;
  return e;
}

// --- Prediction forward --------------------------------------------------------------------------

controller::State PredictForward(const controller::VehicleGeometry& geometry,
                                 const controller::State& start, const controller::Input& in_force,
                                 double dt, double v_min, double v_max) {
  controller::State x = start;
  if (!(dt > 0)) return x;
  constexpr double kStep = 0.02;
  const int steps = std::max(1, static_cast<int>(std::ceil(dt / kStep)));
  const double h = dt / steps;
  for (int i = 0; i < steps; ++i) {
    x = controller::IntegrateRk4(geometry, x, in_force, h, 1);
    x(controller::kVf) = std::clamp(x(controller::kVf), v_min, v_max);
    x(controller::kVr) = std::clamp(x(controller::kVr), v_min, v_max);
  }
  x(controller::kTheta) = controller::WrapAngle(x(controller::kTheta));
  return x;
}

}  // namespace wardfleet::map
