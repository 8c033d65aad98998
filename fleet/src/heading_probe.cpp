#include "wardfleet/fleet/heading_probe.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "wardfleet/controller/checks.hpp"

namespace wardfleet::fleet {

using controller::Require;
namespace {

// The acceleration that takes wheel speed v towards `target` within one period, at most `a_max`.
double Towards(double v, double target, double period, double a_max) {
  return std::clamp((target - v) / period, -a_max, a_max);
}

}  // namespace

void HeadingProbeSettings::Validate() const {
  constexpr const char* kOwner = "HeadingProbeSettings";
  Require(distance > 0 && distance <= 0.5, kOwner, "distance", distance, "expected (0, 0.5] m");
  Require(speed > 0 && speed <= 0.3, kOwner, "speed", speed, "expected (0, 0.3] m/s");
  Require(acceleration > 0 && acceleration <= 1.0, kOwner, "acceleration", acceleration,
          "expected (0, 1] m/s^2");
  Require(wall_clearance >= 0 && std::isfinite(wall_clearance), kOwner, "wall_clearance",
          wall_clearance, "expected >= 0 m");
  Require(others_clearance >= 0 && std::isfinite(others_clearance), kOwner, "others_clearance",
          others_clearance, "expected >= 0 m");
  Require(max_wait > 0 && std::isfinite(max_wait), kOwner, "max_wait", max_wait, "expected > 0 s");
}

controller::ConvexPolygon ProbeSweep(const controller::Pose2& pose, double length, double width,
                                     double distance) {
  return controller::ConvexPolygon::Rectangle(pose, length + 2.0 * distance, width);
}

HeadingProbe::HeadingProbe(double t_start, HeadingProbeSettings settings)
    : s_(settings), waiting_since_(t_start) {
  s_.Validate();
}

controller::Input HeadingProbe::Command(double t, double period, const map::WheelState& wheels,
                                        bool clear) {
  controller::Input u = controller::Input::Zero();  // wheels straight
  double target = 0.0;                              // m/s, both wheels
  // What it moved in the last period (braking while it waits, too).
  travelled_ += period * 0.5 * (std::abs(wheels.v_f) + std::abs(wheels.v_r));
  if (phase_ == Phase::kMoving) {
    if (!clear) {
      // Someone came into the sweep: brake and wait again.
      phase_ = Phase::kWaiting;
      waiting_since_ = t;
    } else {
      const double remaining = s_.distance - travelled_;
      if (remaining > 0) {
        // Cruise, then brake to arrive at rest: v^2 = 2 a (distance left).
        target = std::min(s_.speed, std::sqrt(2.0 * s_.acceleration * remaining));
      } else if (std::abs(wheels.v_f) < 0.01 && std::abs(wheels.v_r) < 0.01) {
        phase_ = Phase::kDone;
      }
    }
  } else if (phase_ == Phase::kWaiting) {
    if (clear) {
      phase_ = Phase::kMoving;
      target = std::min(s_.speed,
                        std::sqrt(2.0 * s_.acceleration * std::max(0.0, s_.distance - travelled_)));
    } else if (t - waiting_since_ >= s_.max_wait) {
      phase_ = Phase::kGaveUp;
    }
  }
  u(controller::kAf) = Towards(wheels.v_f, target, period, s_.acceleration);
  u(controller::kAr) = Towards(wheels.v_r, target, period, s_.acceleration);
  return u;
}

const char* ToString(HeadingProbe::Phase phase) {
  switch (phase) {
    case HeadingProbe::Phase::kWaiting:
      return "waiting";
    case HeadingProbe::Phase::kMoving:
      return "moving";
    case HeadingProbe::Phase::kDone:
      return "done";
    case HeadingProbe::Phase::kGaveUp:
      return "gave_up";
  }
  return "?";
}

}  // namespace wardfleet::fleet
