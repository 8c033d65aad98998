#include "wardfleet/controller/turn_in_place.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "wardfleet/controller/checks.hpp"
#include "wardfleet/controller/model.hpp"

namespace wardfleet::controller {

namespace {

// rad; a wheel motion this far beyond the steering bounds is still steered to the bound and
// rolled forward.
constexpr double kSteerSlack = 0.2;

}  // namespace

const char* ToString(TurnPhase phase) {
  switch (phase) {
    case TurnPhase::kIdle:
      return "idle";
    case TurnPhase::kSteerIn:
      return "steer_in";
    case TurnPhase::kTurn:
      return "turn";
    case TurnPhase::kSteerOut:
      return "steer_out";
    case TurnPhase::kAlign:
      return "align";
  }
  return "unknown";
}

void TurnInPlaceSettings::Validate() const {
  constexpr const char* kOwner = "TurnInPlaceSettings";
  RequireIn(kOwner, "min_turn", min_turn, 0.0, 2.0 * M_PI, true);
  RequireIn(kOwner, "max_translation", max_translation, 0.0, 1.0, true);
  RequireIn(kOwner, "rest_speed", rest_speed, 0.0, 0.5, true);
  RequireIn(kOwner, "turn_rate", turn_rate, 0.0, 2.0, true);
  RequireIn(kOwner, "wheel_acceleration", wheel_acceleration, 0.0, 10.0, true);
  RequireIn(kOwner, "steering_angle", steering_angle, M_PI / 4.0, M_PI / 2.0, false);
  RequireIn(kOwner, "heading_tolerance", heading_tolerance, 0.0, 0.2, true);
  RequireIn(kOwner, "stop_speed", stop_speed, 0.0, rest_speed, true);
  RequireIn(kOwner, "steering_tolerance", steering_tolerance, 0.0, 0.1, true);
  RequireIn(kOwner, "align_angle", align_angle, 0.0, M_PI, true);
  RequireIn(kOwner, "align_distance", align_distance, 0.0, 1.0, true);
  RequireIn(kOwner, "extra_steps", extra_steps, 0.0, 10000.0, false);
}

TurnInPlace::TurnInPlace(VehicleGeometry geometry, const MpcSettings& mpc,
                         TurnInPlaceSettings settings)
    : g_(geometry), s_(settings) {
  g_.Validate();
  mpc.Validate();
  s_.Validate();
  u_min_ = mpc.u_min;
  u_max_ = mpc.u_max;
  du_min_ = mpc.du_min;
  du_max_ = mpc.du_max;
  ts_ = mpc.sample_time;
  v_min_ = mpc.wheel_speed_min;
  v_max_ = mpc.wheel_speed_max;
  // The acceleration a wheel may be given: within Eq. (24)'s bounds and half of Eq. (23)'s rate
  // limit, so that the profile may go from speeding up to slowing down in one step.
  accel_ = s_.wheel_acceleration;
  for (int w = 0; w < 2; ++w) {
    accel_ = std::min({accel_, u_max_[kAf + w], -u_min_[kAf + w], 0.5 * du_max_[kAf + w],
                       -0.5 * du_min_[kAf + w]});
  }
  // Both turning configurations (front +angle, rear -angle and the mirror image) must lie within
  // the steering bounds at an angle whose sine keeps the wheel speeds finite.
  for (int k = kDeltaF; k <= kDeltaR; ++k) {
    const double reach = std::min(u_max_[k], -u_min_[k]);
    if (reach < M_PI / 4.0) {
      std::ostringstream os;
      os << "TurnInPlace: the steering bounds of MpcSettings (u_min[" << k << "] = " << u_min_[k]
         << ", u_max[" << k << "] = " << u_max_[k]
         << ") must allow at least +-pi/4 to turn in place";
      throw std::invalid_argument(os.str());
    }
  }
  // The turn's yaw rate must keep both wheels within Eq. (25)'s speed bound.
  if (s_.turn_rate * std::max(g_.l_f, g_.l_r) / std::sin(s_.steering_angle) > v_max_) {
    std::ostringstream os;
    os << "TurnInPlaceSettings.turn_rate = " << s_.turn_rate
       << " rad/s would drive a wheel faster than MpcSettings.wheel_speed_max = " << v_max_;
    throw std::invalid_argument(os.str());
  }
}

std::optional<double> TurnInPlace::Detect(const State& x,
                                          std::span<const ReferencePoint> route_ahead) const {
  if (!x.allFinite() || route_ahead.empty()) return std::nullopt;
  if (!(std::abs(x[kVf]) < s_.rest_speed && std::abs(x[kVr]) < s_.rest_speed)) return std::nullopt;
  // The reference's own C.G. motion decides what is "in place" (the robot may stand a little off
  // it); the change is accumulated point to point, so that a turn of more than pi keeps the
  // direction the route turns in.
  const ReferencePoint& first = route_ahead.front();
  double change = 0.0, last_heading = x[kTheta], turn = 0.0;
  for (const ReferencePoint& p : route_ahead) {
    if (std::hypot(p.x - first.x, p.y - first.y) > s_.max_translation) break;
    change += WrapAngle(p.heading - last_heading);
    last_heading = p.heading;
    turn = change;
  }
  if (std::abs(turn) < s_.min_turn) return std::nullopt;
  return turn;
}

std::optional<std::pair<double, double>> TurnInPlace::FirstMotionSteering(
    const Input& prev, std::span<const ReferencePoint> route_ahead) const {
  if (route_ahead.size() < 2) return std::nullopt;
  // The first motion: from the first point to the first one align_distance away (plane and
  // heading), each wheel along its velocity in that rigid motion (wheel velocity = body velocity
  // + omega x wheel position), rolling forward or backward as the reference's wheel speed says.
  const ReferencePoint& r0 = route_ahead.front();
  const ReferencePoint* r1 = nullptr;
  for (const ReferencePoint& p : route_ahead) {
    if (std::hypot(p.x - r0.x, p.y - r0.y) +
            std::max(g_.l_f, g_.l_r) * std::abs(WrapAngle(p.heading - r0.heading)) >=
        s_.align_distance) {
      r1 = &p;
      break;
    }
  }
  if (r1 == nullptr) return std::nullopt;
  const double c = std::cos(r0.heading), sn = std::sin(r0.heading);
  const double dx = r1->x - r0.x, dy = r1->y - r0.y;
  const double bx = c * dx + sn * dy, by = -sn * dx + c * dy;
  const double turn = WrapAngle(r1->heading - r0.heading);
  const double wx[2] = {bx, bx}, wy[2] = {by + turn * g_.l_f, by - turn * g_.l_r};
  double target[2] = {prev[kDeltaF], prev[kDeltaR]};
  for (int w = 0; w < 2; ++w) {
    if (std::hypot(wx[w], wy[w]) < 1e-6) continue;
    // Rolling forward wherever the steering bounds (nearly) allow it: Eq. (25) lets the drive
    // roll backwards only at a creep. A sideways motion with a little backward in it (a crab out
    // of an alcove) is thus steered to the bound and rolled forward, not steered the other way
    // round and rolled backwards.
    const double forward = std::atan2(wy[w], wx[w]);
    const bool backward =
        forward > u_max_[kDeltaF + w] + kSteerSlack || forward < u_min_[kDeltaF + w] - kSteerSlack;
    const double angle = backward ? std::atan2(-wy[w], -wx[w]) : forward;
    target[w] = std::clamp(angle, u_min_[kDeltaF + w], u_max_[kDeltaF + w]);
  }
  return std::make_pair(target[0], target[1]);
}

std::optional<std::pair<double, double>> TurnInPlace::DetectAlignment(
    const State& x, const Input& prev, std::span<const ReferencePoint> route_ahead) const {
  if (!x.allFinite() || !prev.allFinite()) return std::nullopt;
  if (!(std::abs(x[kVf]) < s_.rest_speed && std::abs(x[kVr]) < s_.rest_speed)) return std::nullopt;
  // Only where the reference itself rests (the start of a route, a stop at a corner into a
  // crab): a robot held up on the way (by another robot, a person, the APF) keeps its steering
  // for the MPC, which re-steers as it starts rolling again.
  if (route_ahead.empty() || std::abs(route_ahead.front().v_f) >= s_.rest_speed ||
      std::abs(route_ahead.front().v_r) >= s_.rest_speed) {
    return std::nullopt;
  }
  const auto target = FirstMotionSteering(prev, route_ahead);
  if (!target) return std::nullopt;
  if (std::abs(target->first - prev[kDeltaF]) <= s_.align_angle &&
      std::abs(target->second - prev[kDeltaR]) <= s_.align_angle) {
    return std::nullopt;
  }
  return target;
}

void TurnInPlace::StartAlignment(const std::pair<double, double>& steering) {
  phase_ = TurnPhase::kAlign;
  align_f_ = steering.first;
  align_r_ = steering.second;
  steps_ = 0;
  max_steps_ =
      static_cast<int>(std::ceil(2.0 * M_PI / std::min(du_max_[kDeltaF], du_max_[kDeltaR]))) +
      s_.extra_steps;
}

void TurnInPlace::Start(const State& x, double change) {
  phase_ = TurnPhase::kSteerIn;
  sign_ = change >= 0.0 ? 1.0 : -1.0;
  heading_ = x[kTheta];
  target_ = heading_ + change;
  steps_ = 0;
  // Nominal duration: steering in and out at the rate limit, the trapezoid (ramps of
  // turn_rate / alpha each), and the cruise between.
  const double alpha = accel_ / std::max(g_.l_f, g_.l_r);
  const double steer = 2.0 * (M_PI + 0.5 * M_PI) / std::min(du_max_[kDeltaF], du_max_[kDeltaR]);
  const double turn = std::abs(change) / s_.turn_rate + s_.turn_rate / alpha;
  max_steps_ = 2 * static_cast<int>(std::ceil(steer + turn / ts_)) + s_.extra_steps;
}

TurnStep TurnInPlace::Step(const State& x, const Input& previous_input,
                           std::span<const ReferencePoint> route_ahead) {
  TurnStep step;
  if (phase_ == TurnPhase::kIdle && hold_off_ > 0) {
    --hold_off_;  // after giving up: the MPC's for a while
    return step;
  }
  if (phase_ == TurnPhase::kIdle) {
    if (const std::optional<double> change = Detect(x, route_ahead)) {
      Start(x, *change);
    } else if (const auto steering = DetectAlignment(x, previous_input, route_ahead)) {
      StartAlignment(*steering);
    } else {
      return step;
    }
  }
  step.command = Command(x, previous_input, route_ahead);
  step.phase = phase_;
  step.active = phase_ != TurnPhase::kIdle;
  step.ended = !step.active;
  return step;
}

Input TurnInPlace::Command(const State& x, const Input& prev,
                           std::span<const ReferencePoint> route_ahead) {
  ++steps_;
  if (!x.allFinite() || !prev.allFinite() || steps_ > max_steps_) {
    phase_ = TurnPhase::kIdle;
    hold_off_ = s_.extra_steps;
    return prev;
  }
  heading_ += WrapAngle(x[kTheta] - heading_);
  // Eq. (23) and (24): within the rate limit of the previous input, then within the bounds.
  const auto limit = [&](int i, double desired) {
    return std::clamp(std::clamp(desired, prev[i] + du_min_[i], prev[i] + du_max_[i]), u_min_[i],
                      u_max_[i]);
  };
  // The accelerations that bring both wheels to rest within this step (Eq. 4-5), as far as the
  // limits allow.
  const auto brake = [&](Input* u) {
    for (int w = 0; w < 2; ++w) {
      (*u)[kAf + w] = limit(kAf + w, std::clamp(-x[kVf + w] / ts_, -accel_, accel_));
    }
  };
  // The turning configuration: the front wheel's velocity along +y_body and the rear's along
  // -y_body for a counter-clockwise turn, both rolling forward (Eq. 25 allows only a creep
  // backwards), so front at +angle and rear at -angle.
  const double front_turn = std::clamp(sign_ * s_.steering_angle, u_min_[kDeltaF], u_max_[kDeltaF]);
  const double rear_turn = std::clamp(-sign_ * s_.steering_angle, u_min_[kDeltaR], u_max_[kDeltaR]);
  const bool at_rest = std::abs(x[kVf]) < s_.stop_speed && std::abs(x[kVr]) < s_.stop_speed;
  const auto steered = [&](double front, double rear) {
    return std::abs(prev[kDeltaF] - front) <= s_.steering_tolerance &&
           std::abs(prev[kDeltaR] - rear) <= s_.steering_tolerance;
  };

  if (phase_ == TurnPhase::kSteerIn && steered(front_turn, rear_turn) && at_rest) {
    phase_ = TurnPhase::kTurn;
  }
  if (phase_ == TurnPhase::kTurn) {
    const double e = target_ - heading_;
    if (std::abs(e) <= s_.heading_tolerance && at_rest) {
      // Out to the steering the reference's next motion needs (straight when it is not known):
      // the MPC then starts rolling the way the reference goes.
      phase_ = TurnPhase::kSteerOut;
      out_f_ = out_r_ = 0.0;
      // From where the reference has made the turn (the robot's progress may lag a little).
      std::size_t from = 0;
      while (from + 1 < route_ahead.size() &&
             std::abs(WrapAngle(route_ahead[from].heading - target_)) >
                 2.0 * s_.heading_tolerance &&
             std::hypot(route_ahead[from].x - route_ahead[0].x,
                        route_ahead[from].y - route_ahead[0].y) <= s_.max_translation) {
        ++from;
      }
      if (const auto next = FirstMotionSteering(Input::Zero(), route_ahead.subspan(from))) {
        out_f_ = next->first;
        out_r_ = next->second;
      }
    }
  }
  if ((phase_ == TurnPhase::kSteerOut && steered(out_f_, out_r_)) ||
      (phase_ == TurnPhase::kAlign && steered(align_f_, align_r_))) {
    phase_ = TurnPhase::kIdle;
    return prev;
  }

  Input u = prev;
  if (phase_ != TurnPhase::kTurn) {
    // At rest: the wheels turn at the rate limit (steering at zero speed moves nothing, Eq. 1-3
    // are linear in the wheel speeds).
    brake(&u);
    const bool in = phase_ == TurnPhase::kSteerIn, align = phase_ == TurnPhase::kAlign;
    u[kDeltaF] = limit(kDeltaF, in ? front_turn : align ? align_f_ : out_f_);
    u[kDeltaR] = limit(kDeltaR, in ? rear_turn : align ? align_r_ : out_r_);
    return u;
  }

  // kTurn. The yaw rate now, Eq. (3) in its no-slip form w = (v_f sin d_f - v_r sin d_r) / L
  // (the rigid-body model; as printed, Eq. 3's V tan(d) is 0 * infinity at pi/2).
  const double L = g_.l_f + g_.l_r;
  const double w_now = (x[kVf] * std::sin(prev[kDeltaF]) - x[kVr] * std::sin(prev[kDeltaR])) / L;
  // The yaw rate at the end of this step: the trapezoid in feedback on the remaining angle, the
  // largest rate from which the rest can still be stopped at alpha (the travel of this step,
  // (w + w1) T/2, plus the stop from w1, w1^2 / (2 alpha), equal to what remains), at most
  // turn_rate, and within alpha T of the rate now.
  const double alpha = accel_ / std::max(g_.l_f, g_.l_r);
  const double T = ts_;
  const auto next = [&](double w, double e) {  // e >= 0
    const double disc = 0.25 * T * T + (2.0 / alpha) * (e - 0.5 * T * w);
    double w1 = disc >= 0.0 ? alpha * (-0.5 * T + std::sqrt(disc)) : w - alpha * T;
    w1 = std::min({w1, s_.turn_rate, w + alpha * T});
    return std::max({w1, w - alpha * T, 0.0});
  };
  // Remaining angle and rate in the turn's direction; past the target (an overshoot) the same
  // profile runs back.
  const double e = sign_ * (target_ - heading_);
  const double w = sign_ * w_now;
  const double w1 = sign_ * (e >= 0.0 ? next(w, e) : -next(-w, -e));
  // Each wheel's speed for that yaw rate about the C.G.: the front wheel moves at w l_f along
  // +y_body, the rear at w l_r along -y_body; v sin(delta) is that component (Eq. 3, no slip).
  const double v_f = std::clamp(w1 * g_.l_f / std::sin(prev[kDeltaF]), v_min_, v_max_);
  const double v_r = std::clamp(-w1 * g_.l_r / std::sin(prev[kDeltaR]), v_min_, v_max_);
  u[kAf] = limit(kAf, (v_f - x[kVf]) / T);
  u[kAr] = limit(kAr, (v_r - x[kVr]) / T);
  u[kDeltaF] = limit(kDeltaF, front_turn);
  u[kDeltaR] = limit(kDeltaR, rear_turn);
  return u;
}

std::vector<State> TurnInPlace::Predict(const State& x0, const Input& command, int steps) const {
  TurnInPlace copy = *this;
  std::vector<State> states;
  states.reserve(static_cast<std::size_t>(std::max(steps, 0)));
  State x = x0;
  Input u = command;
  for (int i = 0; i < steps; ++i) {
    if (i > 0 && copy.active()) u = copy.Command(x, u, {});
    if (i > 0 && !copy.active()) {  // ended: held at rest
      for (int w = 0; w < 2; ++w) u[kAf + w] = -x[kVf + w] / ts_;
    }
    x = IntegrateRk4(g_, x, u, ts_, 10);
    states.push_back(x);
  }
  return states;
}

}  // namespace wardfleet::controller
