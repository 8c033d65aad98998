#include "wardfleet/controller/dock.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "wardfleet/controller/checks.hpp"
#include "wardfleet/controller/model.hpp"

namespace wardfleet::controller {

namespace {

// The share of the acceleration the speed profile plans its stop with, so that the discrete
// steps (the speed is reached one step late) still stop within the tolerance.
constexpr double kStopShare = 0.8;

}  // namespace

const char* ToString(DockPhase phase) {
  switch (phase) {
    case DockPhase::kIdle:
      return "idle";
    case DockPhase::kTurn:
      return "turn";
    case DockPhase::kSteer:
      return "steer";
    case DockPhase::kMove:
      return "move";
  }
  return "unknown";
}

void DockSettings::Validate() const {
  constexpr const char* kOwner = "DockSettings";
  RequireIn(kOwner, "speed", speed, 0.0, 1.0, true);
  RequireIn(kOwner, "acceleration", acceleration, 0.0, 10.0, true);
  RequireIn(kOwner, "position_tolerance", position_tolerance, 0.0, 0.5, true);
  RequireIn(kOwner, "turn_threshold", turn_threshold, 0.005, M_PI, false);
  RequireIn(kOwner, "heading_gain", heading_gain, 0.0, 10.0, false);
  RequireIn(kOwner, "stop_speed", stop_speed, 0.0, 0.1, true);
  RequireIn(kOwner, "steering_tolerance", steering_tolerance, 0.0, 0.1, true);
  RequireIn(kOwner, "max_rounds", max_rounds, 1.0, 10.0, false);
  RequireIn(kOwner, "extra_steps", extra_steps, 0.0, 10000.0, false);
  turn.Validate();
}

Dock::Dock(VehicleGeometry geometry, const MpcSettings& mpc, DockSettings settings)
    : g_(geometry),
      s_(settings),
      turn_(geometry, mpc, settings.turn),
      lim_(mpc, settings.acceleration) {
  s_.Validate();
  // A sideways leg steers both wheels to +-pi/2: the bounds must allow it.
  for (int k = kDeltaF; k <= kDeltaR; ++k) {
    if (std::min(lim_.u_max[k], -lim_.u_min[k]) < M_PI / 2.0 - 1e-9) {
      std::ostringstream os;
      os << "Dock: the steering bounds of MpcSettings (u_min[" << k << "] = " << lim_.u_min[k]
         << ", u_max[" << k << "] = " << lim_.u_max[k] << ") must allow +-pi/2 to move sideways";
      throw std::invalid_argument(os.str());
    }
  }
}

Eigen::Vector3d Dock::Error(const State& x) const {
  const double dx = target_.x - x[kX], dy = target_.y - x[kY];
  const double c = std::cos(target_.heading), s = std::sin(target_.heading);
  return Eigen::Vector3d(c * dx + s * dy, -s * dx + c * dy, WrapAngle(target_.heading - x[kTheta]));
}

void Dock::Start(const State& x, const Pose2& target, DockOrder order, bool may_turn) {
  target_ = target;
  order_ = order;
  may_turn_ = may_turn;
  round_ = 0;
  steps_ = 0;
  finished_ = false;
  reached_ = false;
  turn_.Reset();
  // Nominal duration: both legs at speed with their ramps, the turn, and four steering phases
  // of up to pi at the rate limit.
  const Eigen::Vector3d e = Error(x);
  const double steer_rate = std::min(lim_.du_max[kDeltaF], -lim_.du_min[kDeltaF]) / lim_.ts;
  const double nominal = (std::abs(e.x()) + std::abs(e.y())) / s_.speed +
                         4.0 * s_.speed / lim_.accel + std::abs(e.z()) / s_.turn.turn_rate +
                         4.0 * M_PI / steer_rate + 2.0;
  max_steps_ = static_cast<int>(std::ceil(2.0 * nominal / lim_.ts)) + s_.extra_steps;
  BeginRound(x);
}

void Dock::BeginRound(const State& x) {
  const Eigen::Vector3d e = Error(x);
  if (may_turn_ && std::abs(e.z()) > s_.turn_threshold) {
    turn_.Reset();
    turn_.Start(x, e.z());
    phase_ = DockPhase::kTurn;
    return;
  }
  BeginLeg(x, 0);
}

void Dock::BeginLeg(const State& x, int leg) {
  const Eigen::Vector3d e = Error(x);
  for (leg_ = leg; leg_ < 2; ++leg_) {
    axis_ = order_ == DockOrder::kAheadFirst ? leg_ : 1 - leg_;
    const double d = e[axis_];
    if (std::abs(d) <= s_.position_tolerance) continue;
    // Ahead: wheels straight, rolling forward along +x (a move backwards creeps at Eq. 25's
    // wheel_speed_min). Sideways: both wheels at sign * pi/2, rolling forward in the direction of
    // the move.
    sign_ = axis_ == 0 || d > 0.0 ? 1.0 : -1.0;
    steer_f_ = steer_r_ = axis_ == 0 ? 0.0 : sign_ * M_PI / 2.0;
    phase_ = DockPhase::kSteer;
    return;
  }
  // Both legs done: within the tolerances, or another round.
  const bool in_place =
      std::abs(e.x()) <= s_.position_tolerance && std::abs(e.y()) <= s_.position_tolerance;
  if (in_place && std::abs(e.z()) <= s_.turn_threshold) {
    finished_ = true;
    reached_ = true;
    return;
  }
  // A round that can change nothing (the heading off where no turn is allowed, the position
  // within tolerance) ends the manoeuvre.
  if (++round_ < s_.max_rounds && !(in_place && !may_turn_)) {
    BeginRound(x);
    return;
  }
  finished_ = true;
  reached_ = false;
}

Input Dock::Command(const State& x, const Input& previous_input, bool hold) {
  if (finished_) return lim_.Brake(x, previous_input);
  switch (phase_) {
    case DockPhase::kIdle:
      return lim_.Brake(x, previous_input);
    case DockPhase::kTurn: {
      const TurnStep t = turn_.Step(x, previous_input, {});
      if (t.active) return t.command;
      BeginLeg(x, 0);
      return Command(x, previous_input, hold);
    }
    case DockPhase::kSteer: {
      Input u = lim_.Brake(x, previous_input);
      if (hold || std::abs(x[kVf]) >= s_.stop_speed || std::abs(x[kVr]) >= s_.stop_speed) {
        return u;  // steering held until at rest
      }
      const double targets[2] = {steer_f_, steer_r_};
      bool steered = true;
      for (int w = 0; w < 2; ++w) {
        const int k = kDeltaF + w;
        const double change =
            std::clamp(targets[w] - previous_input[k], lim_.du_min[k], lim_.du_max[k]);
        u[k] = std::clamp(previous_input[k] + change, lim_.u_min[k], lim_.u_max[k]);
        steered = steered && std::abs(targets[w] - u[k]) <= s_.steering_tolerance;
      }
      if (steered) phase_ = DockPhase::kMove;
      return u;
    }
    case DockPhase::kMove: {
      if (hold) return lim_.Brake(x, previous_input);
      const Eigen::Vector3d e = Error(x);
      const double d = e[axis_];
      const bool at_rest = std::abs(x[kVf]) < s_.stop_speed && std::abs(x[kVr]) < s_.stop_speed;
      if (std::abs(d) <= s_.position_tolerance && at_rest) {
        BeginLeg(x, leg_ + 1);
        return lim_.Brake(x, previous_input);
      }
      // The speed along the axis from which the rest can still be stopped, forward-rolling up to
      // `speed`, backwards (an overshoot) only at the creep Eq. (25) allows.
      const double dir = d > 0.0 ? 1.0 : -1.0;
      const double top =
          dir == sign_ ? std::min(s_.speed, lim_.v_max) : std::min(s_.speed, -lim_.v_min);
      double v = 0.0;
      if (std::abs(d) > s_.position_tolerance) {
        const double room = std::max(std::abs(d) - 0.5 * s_.position_tolerance, 0.0);
        v = dir * std::min(top, std::sqrt(2.0 * kStopShare * lim_.accel * room));
      }
      double want_f = sign_ * v, want_r = sign_ * v;  // wheel speeds along their rolling directions
      if (axis_ == 1) {
        // Heading trim: front wheel lateral speed v + w l_f, rear v - w l_r (body y), each rolling
        // along sign_ * y. Halved until both stay within Eq. (25).
        double w = std::clamp(s_.heading_gain * e.z(), -s_.turn.turn_rate, s_.turn.turn_rate);
        for (int i = 0; i < 12; ++i) {
          want_f = sign_ * (v + w * g_.l_f);
          want_r = sign_ * (v - w * g_.l_r);
          if (want_f >= lim_.v_min && want_f <= lim_.v_max && want_r >= lim_.v_min &&
              want_r <= lim_.v_max)
            break;
          w *= 0.5;
          if (i == 11) want_f = want_r = sign_ * v;
        }
      }
      Input u = previous_input;
      u[kDeltaF] = steer_f_;
      u[kDeltaR] = steer_r_;
      const double wants[2] = {want_f, want_r};
      for (int w = 0; w < 2; ++w) {
        const double want = std::clamp(wants[w], lim_.v_min, lim_.v_max);
        u[kAf + w] = std::clamp((want - x[kVf + w]) / lim_.ts, -lim_.accel, lim_.accel);
      }
      return u;
    }
  }
  return lim_.Brake(x, previous_input);
}

DockStep Dock::Step(const State& x, const Input& previous_input, bool hold) {
  DockStep out;
  if (phase_ == DockPhase::kIdle && !finished_) return out;
  if (!x.allFinite()) {
    finished_ = true;
    reached_ = false;
  }
  if (!hold && ++steps_ > max_steps_) {
    finished_ = true;
    reached_ = false;
  }
  Input u = finished_ ? previous_input : Command(x, previous_input, hold);
  out.phase = phase_;
  if (finished_) {
    out.ended = true;
    out.reached = reached_;
    out.command = x.allFinite() ? lim_.Brake(x, previous_input) : previous_input;
    if (!x.allFinite()) out.command[kAf] = out.command[kAr] = 0.0;
    phase_ = DockPhase::kIdle;
    finished_ = false;
    return out;
  }
  out.active = true;
  out.command = u;
  return out;
}

std::vector<State> Dock::Predict(const State& x0, const Input& command, int steps,
                                 bool hold) const {
  Dock copy = *this;
  std::vector<State> states;
  states.reserve(static_cast<std::size_t>(std::max(steps, 0)));
  State x = x0;
  Input u = command;
  for (int i = 0; i < steps; ++i) {
    if (i > 0) {
      if (copy.active()) {
        u = copy.Step(x, u, hold).command;
      } else {
        u = lim_.Brake(x, u);
      }
    }
    x = IntegrateRk4(g_, x, u, lim_.ts, 10);
    states.push_back(x);
  }
  return states;
}

}  // namespace wardfleet::controller
