#include "wardfleet/map/tracker.hpp"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <string>

#include "wardfleet/controller/checks.hpp"
#include "wardfleet/controller/types.hpp"
#include "wardfleet/map/assignment.hpp"

namespace wardfleet::map {

using controller::RequireIn;

namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kInf = std::numeric_limits<double>::infinity();
// Variance reported for a heading that is not observable: that of a uniform angle on the circle.
constexpr double kUnobservableHeadingVariance = kPi * kPi / 3.0;

// Indices of the filter state [x, y, vx, vy, omega].
enum FilterIndex : int { kFx = 0, kFy = 1, kFvx = 2, kFvy = 3, kFw = 4 };

using Vec5 = Eigen::Matrix<double, 5, 1>;
using Mat5 = Eigen::Matrix<double, 5, 5>;

// An angle difference taken modulo pi, in [-pi/2, pi/2]: the box heading's ambiguity resolved to
// the nearer of the two directions.
double WrapHalf(double angle) { return std::remainder(angle, kPi); }

// --- CVTR in closed form ----------------------------------------------------------------------
//
// With the velocity vector v rotating at omega, over dt = T:
//   p(T) = p + A(omega, T) v,  A = [S -C; C S],  S = sin(omega T)/omega, C = (1-cos(omega T))/omega
//   v(T) = R(omega T) v
// which is x' = |v| cos(theta), y' = |v| sin(theta), theta' = omega, |v|' = 0, omega' = 0 with
// v = |v| (cos theta, sin theta). S, C and their derivatives in omega have removable singularities
// at omega = 0: for |omega T| < 0.05 their Taylor series are used, above it the closed forms with
// 1 - cos a = 2 sin^2(a/2). Checked against long-double series for |omega T| <= 0.4: S, C and
// dC/domega within 5e-16 relative, dS/domega within 2e-13 (its closed form cancels to eps/a^2
// just above the switch; it enters only the Jacobian).
struct TurnCoefficients {
  double s, c;    // S and C
  double ds, dc;  // dS/domega and dC/domega
};

TurnCoefficients Coefficients(double w, double T) {
  const double a = w * T;
  if (std::abs(a) < 0.05) {
    const double a2 = a * a, a4 = a2 * a2, a6 = a4 * a2;
    return {T * (1.0 - a2 / 6.0 + a4 / 120.0 - a6 / 5040.0),
            T * a * (0.5 - a2 / 24.0 + a4 / 720.0 - a6 / 40320.0),
            T * T * a * (-1.0 / 3.0 + a2 / 30.0 - a4 / 840.0 + a6 / 45360.0),
            T * T * (0.5 - a2 / 8.0 + a4 / 144.0 - a6 / 5760.0)};
  }
  const double sa = std::sin(a), ca = std::cos(a), sh = std::sin(0.5 * a);
  const double one_minus_cos = 2.0 * sh * sh;
  return {sa / w, one_minus_cos / w, (a * ca - sa) / (w * w), (a * sa - one_minus_cos) / (w * w)};
}

// Caps the standard deviation of state `i` at `sigma_max` by scaling its row and column (the
// matrix stays positive semi-definite).
void CapVariance(Mat5& P, int i, double sigma_max) {
  const double var = P(i, i), cap = sigma_max * sigma_max;
  if (!(var > cap)) return;
  const double scale = std::sqrt(cap / var);
  P.row(i) *= scale;
  P.col(i) *= scale;
}

// One EKF prediction step of a mode over T >= 0 with white acceleration (each world axis, PSD
// q_accel) and white turn acceleration (PSD q_turn).
void PredictMode(const Vec5& x, const Mat5& P, double T, double q_accel, double q_turn,
                 double max_turn_rate, Vec5* x_out, Mat5* P_out) {
  const double w = x[kFw], vx = x[kFvx], vy = x[kFvy];
  const TurnCoefficients k = Coefficients(w, T);
  const double ca = std::cos(w * T), sa = std::sin(w * T);
  Vec5 xp;
  xp[kFx] = x[kFx] + k.s * vx - k.c * vy;
  xp[kFy] = x[kFy] + k.c * vx + k.s * vy;
  xp[kFvx] = ca * vx - sa * vy;
  xp[kFvy] = sa * vx + ca * vy;
  xp[kFw] = w;
  Mat5 F = Mat5::Identity();
  F(kFx, kFvx) = k.s;
  F(kFx, kFvy) = -k.c;
  F(kFy, kFvx) = k.c;
  F(kFy, kFvy) = k.s;
  F(kFx, kFw) = k.ds * vx - k.dc * vy;
  F(kFy, kFw) = k.dc * vx + k.ds * vy;
  F(kFvx, kFvx) = ca;
  F(kFvx, kFvy) = -sa;
  F(kFvy, kFvx) = sa;
  F(kFvy, kFvy) = ca;
  F(kFvx, kFw) = T * (-sa * vx - ca * vy);
  F(kFvy, kFw) = T * (ca * vx - sa * vy);
  // Discretised white-noise acceleration on each axis: [T^3/3 T^2/2; T^2/2 T] q.
  Mat5 Q = Mat5::Zero();
  for (int axis = 0; axis < 2; ++axis) {
    Q(kFx + axis, kFx + axis) = q_accel * T * T * T / 3.0;
    Q(kFx + axis, kFvx + axis) = Q(kFvx + axis, kFx + axis) = q_accel * T * T / 2.0;
    Q(kFvx + axis, kFvx + axis) = q_accel * T;
  }
  Q(kFw, kFw) = q_turn * T;
  Mat5 Pp = F * P * F.transpose() + Q;
  Pp = 0.5 * (Pp + Pp.transpose());
  CapVariance(Pp, kFw, max_turn_rate);
  *x_out = xp;
  *P_out = Pp;
}

// Mixture mean and covariance.
template <std::size_t N, typename Estimate>
void Combine(const std::array<Estimate, N>& modes, const std::array<double, N>& weights, Vec5* x,
             Mat5* P) {
  Vec5 mean = Vec5::Zero();
  for (std::size_t j = 0; j < N; ++j) mean += weights[j] * modes[j].x;
  Mat5 cov = Mat5::Zero();
  for (std::size_t j = 0; j < N; ++j) {
    const Vec5 d = modes[j].x - mean;
    cov += weights[j] * (modes[j].P + d * d.transpose());
  }
  *x = mean;
  *P = 0.5 * (cov + cov.transpose());
}

// Squared Mahalanobis distance of the position innovation and ln det S.
struct Gating {
  double d2 = kInf;
  double log_det = 0.0;
};

Gating GatePosition(const Vec5& x, const Mat5& P, const Detection& d) {
  const Eigen::Matrix2d S = P.topLeftCorner<2, 2>() + d.position_covariance;
  const Eigen::Vector2d nu = d.position - x.head<2>();
  Gating g;
  const double det = S.determinant();
  g.d2 = nu.dot(S.inverse() * nu);
  g.log_det = std::log(det);
  return g;
}

std::string FramePrefix(int isn_id, int index) {
  std::ostringstream os;
  os << "ISN " << isn_id;
  if (index >= 0) os << ", detection " << index;
  os << ": ";
  return os.str();
}

void ValidateFrame(int isn_id, double stamp, std::span<const Detection> detections) {
  if (!std::isfinite(stamp)) {
    std::ostringstream os;
    os << FramePrefix(isn_id, -1) << "frame stamp " << stamp << " is not finite";
    throw std::invalid_argument(os.str());
  }
  for (std::size_t i = 0; i < detections.size(); ++i) {
    const Detection& d = detections[i];
    const int index = static_cast<int>(i);
    auto fail = [&](const std::string& what) {
      throw std::invalid_argument(FramePrefix(isn_id, index) + what);
    };
    std::ostringstream os;
    const int c = static_cast<int>(d.object_class);
    if (c < 0 || c >= kNumObjectClasses) {
      os << "object_class " << c << " is not an ObjectClass";
      fail(os.str());
    }
    if (!d.position.allFinite()) {
      os << "position (" << d.position.x() << ", " << d.position.y() << ") is not finite";
      fail(os.str());
    }
    if (!std::isfinite(d.heading)) {
      os << "heading " << d.heading << " is not finite";
      fail(os.str());
    }
    if (!(std::isfinite(d.length) && d.length > 0.0 && std::isfinite(d.width) && d.width > 0.0)) {
      os << "box " << d.length << " x " << d.width << " is not positive and finite";
      fail(os.str());
    }
    const Eigen::Matrix2d& R = d.position_covariance;
    const double scale = std::max(std::abs(R(0, 0)), std::abs(R(1, 1)));
    if (!R.allFinite() || !(R(0, 0) > 0.0) || !(R.determinant() > 0.0) ||
        std::abs(R(0, 1) - R(1, 0)) > 1e-9 * scale) {
      os << "position_covariance [" << R(0, 0) << ", " << R(0, 1) << "; " << R(1, 0) << ", "
         << R(1, 1) << "] is not symmetric positive definite";
      fail(os.str());
    }
    if (d.robot_id < -1) {
      os << "robot_id " << d.robot_id << " is neither -1 nor a robot id (>= 0)";
      fail(os.str());
    }
    for (std::size_t k = 0; k < i && d.robot_id >= 0; ++k) {
      if (detections[k].robot_id == d.robot_id) {
        os << "robot_id " << d.robot_id << " was already given to detection " << k;
        fail(os.str());
      }
    }
  }
}

}  // namespace

const char* ToString(ObjectClass object_class) {
  switch (object_class) {
    case ObjectClass::kPerson:
      return "person";
    case ObjectClass::kBed:
      return "bed";
    case ObjectClass::kCart:
      return "cart";
    case ObjectClass::kRobot:
      return "robot";
    case ObjectClass::kOther:
      return "other";
  }
  return "unknown";
}

const char* ToString(TrackStatus status) {
  switch (status) {
    case TrackStatus::kTentative:
      return "tentative";
    case TrackStatus::kConfirmed:
      return "confirmed";
    case TrackStatus::kCoasting:
      return "coasting";
  }
  return "unknown";
}

void MotionNoise::Validate(std::string_view owner) const {
  RequireIn(owner, "quiet_accel_psd", quiet_accel_psd, 0.0, 100.0, true, false);
  RequireIn(owner, "maneuver_accel_psd", maneuver_accel_psd, quiet_accel_psd, 100.0, false, false);
  RequireIn(owner, "quiet_turn_psd", quiet_turn_psd, 0.0, 100.0, true, false);
  RequireIn(owner, "maneuver_turn_psd", maneuver_turn_psd, quiet_turn_psd, 100.0, false, false);
  RequireIn(owner, "max_turn_rate", max_turn_rate, 0.0, 10.0, true, false);
}

void TrackerSettings::Validate() const {
  const std::string_view o = "TrackerSettings";
  person.Validate("TrackerSettings.person");
  vehicle.Validate("TrackerSettings.vehicle");
  RequireIn(o, "quiet_mean_duration", quiet_mean_duration, 0.0, 1000.0, true, false);
  RequireIn(o, "maneuver_mean_duration", maneuver_mean_duration, 0.0, 1000.0, true, false);
  RequireIn(o, "initial_maneuver_probability", initial_maneuver_probability, 0.0, 1.0, false,
            false);
  RequireIn(o, "initial_speed_sigma", initial_speed_sigma, 0.0, 10.0, true, false);
  RequireIn(o, "initial_turn_rate_sigma", initial_turn_rate_sigma, 0.0, 10.0, true, false);
  RequireIn(o, "gate_chi2", gate_chi2, 0.0, 100.0, true, false);
  RequireIn(o, "clutter_density", clutter_density, 0.0, 100.0, true, false);
  RequireIn(o, "birth_exclusion_radius", birth_exclusion_radius, 0.0, 5.0, false, false);
  RequireIn(o, "confirm_hits", confirm_hits, 1, 50, false, false);
  RequireIn(o, "confirm_window", confirm_window, 0.0, 10.0, true, false);
  RequireIn(o, "tentative_max_unseen", tentative_max_unseen, 0.0, 60.0, true, false);
  RequireIn(o, "confirmed_max_unseen", confirmed_max_unseen, 0.0, 60.0, true, false);
  RequireIn(o, "coast_after", coast_after, 0.0, confirmed_max_unseen, true, false);
  RequireIn(o, "max_position_sigma", max_position_sigma, 0.0, 100.0, true, false);
  RequireIn(o, "motion_heading_min_speed", motion_heading_min_speed, 0.0, 5.0, true, false);
  RequireIn(o, "box_heading_sigma", box_heading_sigma, 0.0, kPi, true, false);
  RequireIn(o, "box_heading_gate_chi2", box_heading_gate_chi2, 0.0, 100.0, true, false);
  RequireIn(o, "body_heading_psd", body_heading_psd, 0.0, 100.0, true, false);
  RequireIn(o, "box_size_smoothing", box_size_smoothing, 0.0, 1.0, true, false);
  RequireIn(o, "reorder_window", reorder_window, 0.0, 1.0, false, false);
}

ObjectClass Tracker::TrackData::Class() const {
  int best = 0;
  for (int c = 1; c < kNumObjectClasses; ++c) {
    if (class_votes[static_cast<std::size_t>(c)] > class_votes[static_cast<std::size_t>(best)]) {
      best = c;
    }
  }
  return static_cast<ObjectClass>(best);
}

Tracker::Tracker(TrackerSettings settings)
    : settings_(settings), newest_stamp_(-kInf), applied_until_(-kInf) {
  settings_.Validate();
}

const MotionNoise& Tracker::NoiseFor(ObjectClass object_class) const {
  return object_class == ObjectClass::kPerson || object_class == ObjectClass::kOther
             ? settings_.person
             : settings_.vehicle;
}

FrameStatus Tracker::ProcessFrame(int isn_id, double stamp, std::span<const Detection> detections) {
  ValidateFrame(isn_id, stamp, detections);
  if (stamp < applied_until_) {
    ++stats_.frames_dropped_late;
    return FrameStatus::kDroppedLate;
  }
  Frame frame{isn_id, stamp, std::vector<Detection>(detections.begin(), detections.end())};
  const auto at = std::upper_bound(pending_.begin(), pending_.end(), stamp,
                                   [](double s, const Frame& f) { return s < f.stamp; });
  pending_.insert(at, std::move(frame));
  newest_stamp_ = std::max(newest_stamp_, stamp);
  ReleaseFrames(newest_stamp_ - settings_.reorder_window);
  return FrameStatus::kAccepted;
}

void Tracker::AdvanceTo(double now) {
  if (!std::isfinite(now)) {
    std::ostringstream os;
    os << "Tracker::AdvanceTo: now = " << now << " is not finite";
    throw std::invalid_argument(os.str());
  }
  // Frames stamped up to here have had reorder_window to arrive; tracks are judged at that time
  // (not at `now`, which would be ahead of frames still on their way).
  const double complete = now - settings_.reorder_window;
  ReleaseFrames(complete);
  DeleteStale(complete);
}

void Tracker::ReleaseFrames(double up_to) {
  while (!pending_.empty() && pending_.front().stamp <= up_to) {
    const Frame frame = std::move(pending_.front());
    pending_.erase(pending_.begin());
    applied_until_ = std::max(applied_until_, frame.stamp);
    ApplyFrame(frame);
  }
}

bool Tracker::IsStale(const TrackData& track, const Prediction& prediction, double stamp) const {
  const double unseen = stamp - track.stamp;
  const double max_unseen =
      track.confirmed ? settings_.confirmed_max_unseen : settings_.tentative_max_unseen;
  if (unseen > max_unseen) return true;
  // Largest eigenvalue of the 2x2 position covariance, in closed form.
  const Mat5& P = prediction.combined.P;
  const double mean = 0.5 * (P(kFx, kFx) + P(kFy, kFy)), half = 0.5 * (P(kFx, kFx) - P(kFy, kFy));
  const double worst = mean + std::hypot(half, P(kFx, kFy));
  return worst > settings_.max_position_sigma * settings_.max_position_sigma;
}

void Tracker::DeleteStale(double stamp) {
  const auto old_size = tracks_.size();
  std::erase_if(tracks_, [&](const TrackData& t) { return IsStale(t, Predict(t, stamp), stamp); });
  stats_.tracks_deleted += static_cast<long>(old_size - tracks_.size());
}

// IMM interaction (mixing) over the interval, then each mode's CVTR prediction. The mode switching
// is a continuous-time Markov chain with the mean durations of the settings, so the result does
// not depend on how often the filter is stepped.
Tracker::Prediction Tracker::Predict(const TrackData& track, double stamp) const {
  const double T = std::max(0.0, stamp - track.stamp);
  const double p_qm = 1.0 - std::exp(-T / settings_.quiet_mean_duration);
  const double p_mq = 1.0 - std::exp(-T / settings_.maneuver_mean_duration);
  const double pi[kNumModes][kNumModes] = {{1.0 - p_qm, p_qm}, {p_mq, 1.0 - p_mq}};
  const MotionNoise& noise = NoiseFor(track.Class());
  const double q_accel[kNumModes] = {noise.quiet_accel_psd, noise.maneuver_accel_psd};
  const double q_turn[kNumModes] = {noise.quiet_turn_psd, noise.maneuver_turn_psd};
  Prediction out;
  for (int j = 0; j < kNumModes; ++j) {
    const auto sj = static_cast<std::size_t>(j);
    double c = 0.0;
    for (int i = 0; i < kNumModes; ++i) {
      c += pi[i][j] * track.mode_probability[static_cast<std::size_t>(i)];
    }
    out.probability[sj] = c;
    std::array<double, kNumModes> mix{};
    for (int i = 0; i < kNumModes; ++i) {
      const auto si = static_cast<std::size_t>(i);
      mix[si] = c > 0.0 ? pi[i][j] * track.mode_probability[si] / c : (i == j ? 1.0 : 0.0);
    }
    Vec5 x0;
    Mat5 P0;
    Combine(track.modes, mix, &x0, &P0);
    PredictMode(x0, P0, T, q_accel[j], q_turn[j], noise.max_turn_rate, &out.modes[sj].x,
                &out.modes[sj].P);
  }
  Combine(out.modes, out.probability, &out.combined.x, &out.combined.P);
  return out;
}

void Tracker::Update(TrackData& track, const Prediction& prediction, const Detection& detection,
                     double stamp) {
  track.class_votes[static_cast<std::size_t>(detection.object_class)] += 1;
  const ObjectClass cls = track.Class();
  const MotionNoise& noise = NoiseFor(cls);
  const bool box_valid = settings_.box_heading_valid[static_cast<std::size_t>(cls)];
  const double v_min = settings_.motion_heading_min_speed;
  const double dt = std::max(0.0, stamp - track.stamp);
  const Eigen::Matrix2d& R = detection.position_covariance;

  std::array<double, kNumModes> log_weight{};
  for (int j = 0; j < kNumModes; ++j) {
    const auto sj = static_cast<std::size_t>(j);
    Vec5 x = prediction.modes[sj].x;
    Mat5 P = prediction.modes[sj].P;
    // Position update (Joseph form).
    const Eigen::Matrix2d S = P.topLeftCorner<2, 2>() + R;
    const Eigen::Matrix2d S_inv = S.inverse();
    const Eigen::Vector2d nu = detection.position - x.head<2>();
    const Eigen::Matrix<double, 5, 2> K = P.leftCols<2>() * S_inv;
    x += K * nu;
    Mat5 I_KH = Mat5::Identity();
    I_KH.leftCols<2>() -= K;
    P = I_KH * P * I_KH.transpose() + K * R * K.transpose();
    log_weight[sj] = std::log(std::max(prediction.probability[sj], 1e-300)) -
                     0.5 * (nu.dot(S_inv * nu) + std::log(S.determinant())) - std::log(2.0 * kPi);
    // Box heading as a measurement of the direction of motion (its pi ambiguity resolved to the
    // nearer direction), only where that direction is observable.
    const double speed2 = x[kFvx] * x[kFvx] + x[kFvy] * x[kFvy];
    if (settings_.fuse_box_heading && box_valid && speed2 >= v_min * v_min) {
      const double h = std::atan2(x[kFvy], x[kFvx]);
      const double innovation = WrapHalf(detection.heading - h);
      Vec5 H = Vec5::Zero();
      H[kFvx] = -x[kFvy] / speed2;
      H[kFvy] = x[kFvx] / speed2;
      const double r = settings_.box_heading_sigma * settings_.box_heading_sigma;
      const double s = H.dot(P * H) + r;
      if (innovation * innovation / s <= settings_.box_heading_gate_chi2) {
        const Vec5 k = P * H / s;
        x += k * innovation;
        const Mat5 A = Mat5::Identity() - k * H.transpose();
        P = A * P * A.transpose() + r * k * k.transpose();
      }
    }
    x[kFw] = std::clamp(x[kFw], -noise.max_turn_rate, noise.max_turn_rate);
    P = 0.5 * (P + P.transpose());
    CapVariance(P, kFw, noise.max_turn_rate);
    // At rest the turn rate is unobservable (it only turns the velocity vector) and means nothing
    // for where the object will go when it starts: restart it at 0 +- initial_turn_rate_sigma,
    // uncorrelated, instead of letting its variance grow to the cap.
    if (x[kFvx] * x[kFvx] + x[kFvy] * x[kFvy] < v_min * v_min) {
      x[kFw] = 0.0;
      P.row(kFw).setZero();
      P.col(kFw).setZero();
      P(kFw, kFw) = settings_.initial_turn_rate_sigma * settings_.initial_turn_rate_sigma;
    }
    track.modes[sj].x = x;
    track.modes[sj].P = P;
  }
  // Mode probabilities from the position likelihoods (log-sum-exp: no underflow to 0/0).
  const double top = *std::max_element(log_weight.begin(), log_weight.end());
  double sum = 0.0;
  for (double& w : log_weight) sum += (w = std::exp(w - top));
  for (int j = 0; j < kNumModes; ++j) {
    const auto sj = static_cast<std::size_t>(j);
    track.mode_probability[sj] = std::clamp(log_weight[sj] / sum, 1e-6, 1.0 - 1e-6);
  }

  Vec5 x;
  Mat5 P;
  Combine(track.modes, track.mode_probability, &x, &P);
  const double speed = std::hypot(x[kFvx], x[kFvy]);
  const bool moving = speed >= v_min;

  // Body orientation (classes with a valid box heading): a scalar filter modulo pi that turns
  // with the track while it moves, pointed along the motion when moving.
  if (box_valid) {
    const double r = settings_.box_heading_sigma * settings_.box_heading_sigma;
    if (!track.has_body_heading) {
      track.has_body_heading = true;
      track.body_heading = detection.heading;
      track.body_heading_variance = r;
    } else {
      if (moving) track.body_heading += x[kFw] * dt;
      track.body_heading_variance += settings_.body_heading_psd * dt;
      const double gain = track.body_heading_variance / (track.body_heading_variance + r);
      track.body_heading += gain * WrapHalf(detection.heading - track.body_heading);
      track.body_heading_variance *= 1.0 - gain;
    }
    if (moving && std::abs(controller::WrapAngle(track.body_heading -
                                                 std::atan2(x[kFvy], x[kFvx]))) > kPi / 2) {
      track.body_heading += kPi;
    }
    track.body_heading = controller::WrapAngle(track.body_heading);
  }
  if (moving) {
    track.held_heading = std::atan2(x[kFvy], x[kFvx]);
  } else if (track.has_body_heading) {
    track.held_heading = track.body_heading;
  }

  const double a = settings_.box_size_smoothing;
  track.length += a * (detection.length - track.length);
  track.width += a * (detection.width - track.width);
  track.stamp = stamp;
  ++track.hits;
  track.recent_hits.push_back(stamp);
  if (static_cast<int>(track.recent_hits.size()) > settings_.confirm_hits) {
    track.recent_hits.erase(track.recent_hits.begin());
  }
  if (!track.confirmed && static_cast<int>(track.recent_hits.size()) == settings_.confirm_hits &&
      stamp - track.recent_hits.front() <= settings_.confirm_window) {
    track.confirmed = true;
    ++stats_.tracks_confirmed;
  }
}

Tracker::TrackData Tracker::NewTrack(const Detection& detection, double stamp) const {
  TrackData t;
  ModeEstimate m;
  m.x << detection.position.x(), detection.position.y(), 0.0, 0.0, 0.0;
  m.P.setZero();
  m.P.topLeftCorner<2, 2>() = detection.position_covariance;
  m.P(kFvx, kFvx) = m.P(kFvy, kFvy) = settings_.initial_speed_sigma * settings_.initial_speed_sigma;
  m.P(kFw, kFw) = settings_.initial_turn_rate_sigma * settings_.initial_turn_rate_sigma;
  t.modes = {m, m};
  t.mode_probability = {1.0 - settings_.initial_maneuver_probability,
                        settings_.initial_maneuver_probability};
  t.mode_probability[0] = std::clamp(t.mode_probability[0], 1e-6, 1.0 - 1e-6);
  t.mode_probability[1] = 1.0 - t.mode_probability[0];
  t.stamp = t.first_seen = stamp;
  t.robot_id = detection.robot_id;
  t.class_votes[static_cast<std::size_t>(detection.object_class)] = 1;
  t.hits = 1;
  t.recent_hits = {stamp};
  t.length = detection.length;
  t.width = detection.width;
  if (settings_.box_heading_valid[static_cast<std::size_t>(detection.object_class)]) {
    t.has_body_heading = true;
    t.body_heading = controller::WrapAngle(detection.heading);
    t.body_heading_variance = settings_.box_heading_sigma * settings_.box_heading_sigma;
    t.held_heading = t.body_heading;
  }
  return t;
}

void Tracker::StartTrack(const Detection& detection, double stamp) {
  TrackData t = NewTrack(detection, stamp);
  t.id = next_id_++;
  ++stats_.tracks_born;
  // An identified robot needs no confirmation; nor does anything when one hit confirms.
  if (detection.robot_id >= 0 || settings_.confirm_hits == 1) {
    t.confirmed = true;
    ++stats_.tracks_confirmed;
  }
  tracks_.push_back(std::move(t));
}

void Tracker::ApplyFrame(const Frame& frame) {
  const double t = frame.stamp;
  ++stats_.frames_applied;

  // Predict every track to the frame; drop the stale ones.
  std::vector<Prediction> predictions;
  predictions.reserve(tracks_.size());
  {
    std::vector<TrackData> kept;
    kept.reserve(tracks_.size());
    for (TrackData& track : tracks_) {
      Prediction p = Predict(track, t);
      if (IsStale(track, p, t)) {
        ++stats_.tracks_deleted;
        continue;
      }
      kept.push_back(std::move(track));
      predictions.push_back(std::move(p));
    }
    tracks_ = std::move(kept);
  }
  const int n = static_cast<int>(tracks_.size());
  const std::vector<Detection>& dets = frame.detections;
  const int m = static_cast<int>(dets.size());
  if (m == 0) return;

  // Gating of every detection against every track's predicted position.
  std::vector<Gating> gate(static_cast<std::size_t>(n) * static_cast<std::size_t>(m));
  auto at = [&](int k, int i) -> Gating& {
    return gate[static_cast<std::size_t>(k) * static_cast<std::size_t>(m) +
                static_cast<std::size_t>(i)];
  };
  for (int k = 0; k < n; ++k) {
    const ModeEstimate& c = predictions[static_cast<std::size_t>(k)].combined;
    for (int i = 0; i < m; ++i) {
      at(k, i) = GatePosition(c.x, c.P, dets[static_cast<std::size_t>(i)]);
    }
  }
  // A pair is assignable when it passes the chi-square gate and its likelihood exceeds the clutter
  // density: d^2 + ln det S <= -2 ln(2 pi clutter_density).
  const double max_nll = -2.0 * std::log(2.0 * kPi * settings_.clutter_density);
  auto assignable = [&](const Gating& g) {
    return g.d2 <= settings_.gate_chi2 && g.d2 + g.log_det <= max_nll;
  };
  std::vector<char> track_updated(static_cast<std::size_t>(n), 0);
  std::vector<char> det_used(static_cast<std::size_t>(m), 0);

  // 1. Identified robots go to their own track.
  for (int i = 0; i < m; ++i) {
    const Detection& d = dets[static_cast<std::size_t>(i)];
    if (d.robot_id < 0) continue;
    det_used[static_cast<std::size_t>(i)] = 1;
    int k = -1;
    for (int j = 0; j < n; ++j) {
      if (tracks_[static_cast<std::size_t>(j)].robot_id == d.robot_id) k = j;
    }
    if (k < 0) {
      // Not yet known by id: adopt the nearest gated anonymous track (the same robot seen before
      // it was identified), else start one.
      double best = settings_.gate_chi2;
      for (int j = 0; j < n; ++j) {
        if (tracks_[static_cast<std::size_t>(j)].robot_id < 0 &&
            !track_updated[static_cast<std::size_t>(j)] && assignable(at(j, i)) &&
            at(j, i).d2 <= best) {
          best = at(j, i).d2;
          k = j;
        }
      }
      if (k < 0) {
        StartTrack(d, t);
        continue;
      }
      TrackData& adopted = tracks_[static_cast<std::size_t>(k)];
      adopted.robot_id = d.robot_id;
      if (!adopted.confirmed) {
        adopted.confirmed = true;
        ++stats_.tracks_confirmed;
      }
    }
    TrackData& track = tracks_[static_cast<std::size_t>(k)];
    track_updated[static_cast<std::size_t>(k)] = 1;
    if (assignable(at(k, i))) {
      Update(track, predictions[static_cast<std::size_t>(k)], d, t);
      ++stats_.detections_assigned;
    } else {
      // The robot is far from where its track says (relocated, or back after a long absence):
      // restart its filter at the detection, keeping its id.
      TrackData fresh = NewTrack(d, t);
      fresh.id = track.id;
      fresh.confirmed = true;
      fresh.first_seen = track.first_seen;
      fresh.hits = track.hits + 1;
      fresh.class_votes = track.class_votes;
      fresh.class_votes[static_cast<std::size_t>(d.object_class)] += 1;
      track = std::move(fresh);
    }
  }

  // 2. Optimal assignment of the other detections to the tracks not yet updated, on the gated
  // pairs; the cost is the negative log-likelihood d^2 + ln det S (up to a constant).
  std::vector<int> rows, cols;
  for (int k = 0; k < n; ++k) {
    if (!track_updated[static_cast<std::size_t>(k)]) rows.push_back(k);
  }
  for (int i = 0; i < m; ++i) {
    if (!det_used[static_cast<std::size_t>(i)]) cols.push_back(i);
  }
  Eigen::MatrixXd cost(static_cast<Eigen::Index>(rows.size()),
                       static_cast<Eigen::Index>(cols.size()));
  for (std::size_t r = 0; r < rows.size(); ++r) {
    for (std::size_t c = 0; c < cols.size(); ++c) {
      const Gating& g = at(rows[r], cols[c]);
      cost(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(c)) =
          assignable(g) ? g.d2 + g.log_det : kInf;
    }
  }
  const AssignmentResult assignment = SolveAssignment(cost);
  for (std::size_t r = 0; r < rows.size(); ++r) {
    const int c = assignment.row_to_col[r];
    if (c < 0) continue;
    const int k = rows[r], i = cols[static_cast<std::size_t>(c)];
    Update(tracks_[static_cast<std::size_t>(k)], predictions[static_cast<std::size_t>(k)],
           dets[static_cast<std::size_t>(i)], t);
    det_used[static_cast<std::size_t>(i)] = 1;
    ++stats_.detections_assigned;
  }

  // 3. A detection left over starts a tentative track unless it lies in a track's gate or within
  // birth_exclusion_radius of one (then it is most likely that track's object, e.g. a detection
  // that lost the assignment to a nearer one).
  const double r2 = settings_.birth_exclusion_radius * settings_.birth_exclusion_radius;
  for (int i = 0; i < m; ++i) {
    if (det_used[static_cast<std::size_t>(i)]) continue;
    const Detection& d = dets[static_cast<std::size_t>(i)];
    bool excluded = false;
    for (int k = 0; k < n && !excluded; ++k) {
      const Vec5& x = predictions[static_cast<std::size_t>(k)].combined.x;
      excluded =
          at(k, i).d2 <= settings_.gate_chi2 || (d.position - x.head<2>()).squaredNorm() < r2;
    }
    if (!excluded) StartTrack(d, t);
  }
}

Track Tracker::Report(const TrackData& track, const Prediction& prediction, double stamp) const {
  const Vec5& x = prediction.combined.x;
  const Mat5& P = prediction.combined.P;
  const ObjectClass cls = track.Class();
  const double speed = std::hypot(x[kFvx], x[kFvy]);
  const bool moving = speed >= settings_.motion_heading_min_speed;
  const double heading = moving ? std::atan2(x[kFvy], x[kFvx]) : track.held_heading;

  // Jacobian of [x, y, heading, speed, omega] in [x, y, vx, vy, omega].
  Mat5 J = Mat5::Zero();
  J(kTrackX, kFx) = 1.0;
  J(kTrackY, kFy) = 1.0;
  J(kTrackTurnRate, kFw) = 1.0;
  const Vec2 u = speed > 1e-9 ? Vec2(x[kFvx] / speed, x[kFvy] / speed)
                              : Vec2(std::cos(heading), std::sin(heading));
  J(kTrackSpeed, kFvx) = u.x();
  J(kTrackSpeed, kFvy) = u.y();
  if (moving) {
    J(kTrackHeading, kFvx) = -u.y() / speed;
    J(kTrackHeading, kFvy) = u.x() / speed;
  }
  Track out;
  out.id = track.id;
  out.object_class = cls;
  out.robot_id = track.robot_id;
  out.status = !track.confirmed                              ? TrackStatus::kTentative
               : stamp - track.stamp > settings_.coast_after ? TrackStatus::kCoasting
                                                             : TrackStatus::kConfirmed;
  out.state << x[kFx], x[kFy], heading, speed, x[kFw];
  out.covariance = J * P * J.transpose();
  if (!moving) out.covariance(kTrackHeading, kTrackHeading) = kUnobservableHeadingVariance;
  out.velocity = Vec2(x[kFvx], x[kFvy]);
  const double dt = std::max(0.0, stamp - track.stamp);
  out.body_heading = track.has_body_heading
                         ? controller::WrapAngle(track.body_heading + (moving ? x[kFw] * dt : 0.0))
                         : heading;
  out.length = track.length;
  out.width = track.width;
  out.stamp = std::max(stamp, track.stamp);
  out.first_seen = track.first_seen;
  out.last_update = track.stamp;
  out.hits = track.hits;
  out.maneuver_probability = track.mode_probability[1];
  return out;
}

std::vector<Track> Tracker::Tracks(double stamp) const {
  std::vector<Track> out;
  out.reserve(tracks_.size());
  for (const TrackData& track : tracks_) {
    const Prediction p = Predict(track, stamp);
    if (IsStale(track, p, stamp)) continue;
    out.push_back(Report(track, p, stamp));
  }
  std::sort(out.begin(), out.end(), [](const Track& a, const Track& b) { return a.id < b.id; });
  return out;
}

std::vector<controller::Obstacle> Tracker::ToObstacles(double stamp, RobotTracks robots) const {
  std::vector<controller::Obstacle> out;
  for (const Track& t : Tracks(stamp)) {
    if (t.status == TrackStatus::kTentative) continue;
    if (robots == RobotTracks::kExclude && t.robot_id >= 0) continue;
    const bool oriented = settings_.box_heading_valid[static_cast<std::size_t>(t.object_class)];
    const double side = std::max(t.length, t.width);
    const controller::Pose2 pose{t.state[kTrackX], t.state[kTrackY],
                                 oriented ? t.body_heading : t.state[kTrackHeading]};
    const bool moving = t.state[kTrackSpeed] >= settings_.motion_heading_min_speed;
    out.push_back(controller::Obstacle::Box(t.id, pose, oriented ? t.length : side,
                                            oriented ? t.width : side, t.velocity,
                                            moving ? t.state[kTrackTurnRate] : 0.0));
  }
  return out;
}

}  // namespace wardfleet::map
