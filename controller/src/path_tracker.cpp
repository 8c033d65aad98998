#include "wardfleet/controller/path_tracker.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "wardfleet/controller/checks.hpp"
#include "wardfleet/controller/model.hpp"

namespace wardfleet::controller {

namespace {

// rad; a wheel velocity this far beyond the steering bounds is steered to the bound (rolling
// forward) rather than flipped round to roll backwards.
constexpr double kBoundSlack = 0.2;
// m/s; a wheel slower than this keeps its steering.
constexpr double kStill = 1e-4;

}  // namespace

void TrackSettings::Validate() const {
  constexpr const char* kOwner = "TrackSettings";
  RequireIn(kOwner, "speed", speed, 0.0, 1.0, true);
  RequireIn(kOwner, "acceleration", acceleration, 0.0, 10.0, true);
  RequireIn(kOwner, "lookahead", lookahead, 0.0, 2.0, true);
  RequireIn(kOwner, "gain", gain, 0.0, 10.0, true);
  RequireIn(kOwner, "steer_slowdown", steer_slowdown, 0.0, M_PI, true);
}

PathTracker::PathTracker(VehicleGeometry geometry, const MpcSettings& mpc, TrackSettings settings)
    : g_(geometry), s_(settings), lim_(mpc, settings.acceleration) {
  g_.Validate();
  mpc.Validate();
  s_.Validate();
  arm_ = std::max(g_.l_f, g_.l_r);
}

std::size_t PathTracker::Nearest(const State& x, std::span<const ReferencePoint> path,
                                 std::size_t from, std::size_t window) const {
  std::size_t best = std::min(from, path.empty() ? 0 : path.size() - 1);
  double best_d = std::numeric_limits<double>::infinity();
  const std::size_t end = std::min(path.size(), from + window);
  for (std::size_t i = from; i < end; ++i) {
    const double d = std::hypot(path[i].x - x[kX], path[i].y - x[kY]) +
                     arm_ * std::abs(WrapAngle(path[i].heading - x[kTheta]));
    if (d < best_d) {
      best_d = d;
      best = i;
    }
  }
  return best;
}

Input PathTracker::Command(const State& x, const Input& previous_input,
                           std::span<const ReferencePoint> path, bool hold) const {
  if (path.empty() || !x.allFinite()) return lim_.Brake(x, previous_input);
  return CommandFrom(x, previous_input, path, Nearest(x, path), hold);
}

Input PathTracker::CommandFrom(const State& x, const Input& previous_input,
                               std::span<const ReferencePoint> path, std::size_t nearest,
                               bool hold) const {
  if (hold) return lim_.Brake(x, previous_input);
  // The carrot.
  std::size_t j = nearest;
  for (double along = 0.0; j + 1 < path.size() && along < s_.lookahead; ++j) {
    along += std::hypot(path[j + 1].x - path[j].x, path[j + 1].y - path[j].y) +
             arm_ * std::abs(WrapAngle(path[j + 1].heading - path[j].heading));
  }
  const ReferencePoint& c = path[j];
  const double th = x[kTheta], cs = std::cos(th), sn = std::sin(th);
  const double ex = c.x - x[kX], ey = c.y - x[kY];
  const double vx = s_.gain * (cs * ex + sn * ey);  // body frame
  const double vy = s_.gain * (-sn * ex + cs * ey);
  const double w = s_.gain * WrapAngle(c.heading - th);
  // Each wheel's velocity in the body frame: front v + w x (l_f, 0), rear v + w x (-l_r, 0).
  const double wheel[2][2] = {{vx, vy + w * g_.l_f}, {vx, vy - w * g_.l_r}};
  double angle[2], dir[2], norm[2];
  for (int k = 0; k < 2; ++k) {
    const int d = kDeltaF + k;
    norm[k] = std::hypot(wheel[k][0], wheel[k][1]);
    const double prev = previous_input[d];
    if (norm[k] < kStill) {
      angle[k] = prev;
      dir[k] = 1.0;
      continue;
    }
    const double a0 = std::atan2(wheel[k][1], wheel[k][0]);
    // Rolling forward at a0 (steered to the bound when just beyond it), or backwards at a0 -+ pi.
    const double fwd = std::clamp(a0, lim_.u_min[d], lim_.u_max[d]);
    const bool fwd_ok = a0 >= lim_.u_min[d] - kBoundSlack && a0 <= lim_.u_max[d] + kBoundSlack;
    const double back = a0 > 0.0 ? a0 - M_PI : a0 + M_PI;
    const bool back_ok = back >= lim_.u_min[d] && back <= lim_.u_max[d];
    if (fwd_ok && (!back_ok || std::abs(fwd - prev) <= std::abs(back - prev))) {
      angle[k] = fwd;
      dir[k] = 1.0;
    } else {
      angle[k] = back;
      dir[k] = -1.0;
    }
  }
  // One scale for both wheels keeps the motion rigid: the faster wheel at `speed` at most (and
  // the wheel speed bound), a wheel rolling backwards at Eq. (25)'s creep at most.
  double scale = 1.0;
  for (int k = 0; k < 2; ++k) {
    const double cap =
        dir[k] > 0.0 ? std::min(s_.speed, lim_.v_max) : std::min(s_.speed, -lim_.v_min);
    if (norm[k] * scale > cap) scale = norm[k] > 0.0 ? cap / norm[k] : scale;
  }
  Input u = previous_input;
  double behind = 0.0;  // rad, the larger steering error left after this step
  for (int k = 0; k < 2; ++k) {
    const int d = kDeltaF + k;
    const double prev = previous_input[d];
    const double change = std::clamp(angle[k] - prev, lim_.du_min[d], lim_.du_max[d]);
    u[d] = std::clamp(prev + change, lim_.u_min[d], lim_.u_max[d]);
    behind = std::max(behind, std::abs(angle[k] - u[d]));
  }
  const double turning = std::clamp(1.0 - behind / s_.steer_slowdown, 0.0, 1.0);
  for (int k = 0; k < 2; ++k) {
    const double want = std::clamp(dir[k] * norm[k] * scale * turning, lim_.v_min, lim_.v_max);
    u[kAf + k] = std::clamp((want - x[kVf + k]) / lim_.ts, -lim_.accel, lim_.accel);
  }
  return u;
}

std::vector<State> PathTracker::Predict(const State& x0, const Input& command,
                                        std::span<const ReferencePoint> path, int steps,
                                        bool hold) const {
  std::vector<State> states;
  states.reserve(static_cast<std::size_t>(std::max(steps, 0)));
  State x = x0;
  Input u = command;
  std::size_t near = path.empty() ? 0 : Nearest(x, path);
  for (int i = 0; i < steps; ++i) {
    if (i > 0) {
      if (path.empty()) {
        u = lim_.Brake(x, u);
      } else {
        near = Nearest(x, path, near, 60);
        u = CommandFrom(x, u, path, near, hold);
      }
    }
    x = IntegrateRk4(g_, x, u, lim_.ts, 10);
    states.push_back(x);
  }
  return states;
}

}  // namespace wardfleet::controller
