#pragma once
// The wheel limits the manoeuvres beside the MPC (controller::Dock, controller::PathTracker) command
// within: Eq. (24)'s bounds, Eq. (23)'s rate limits, Eq. (25)'s wheel speeds, and a wheel
// acceleration capped so that a profile may go from speeding up to slowing down in one step.

#include <algorithm>

#include "wardfleet/controller/settings.hpp"
#include "wardfleet/controller/types.hpp"

namespace wardfleet::controller {

struct WheelLimits {
  Input u_min, u_max, du_min, du_max;
  double ts = 0.1;               ///< s, T_s
  double v_min = 0.0, v_max = 0.0;  ///< m/s, Eq. (25)
  double accel = 0.0;            ///< m/s^2, the wheel acceleration to use

  /// From `mpc`; `wheel_acceleration` capped by u_min/u_max and half of du_min/du_max.
  WheelLimits(const MpcSettings& mpc, double wheel_acceleration)
      : u_min(mpc.u_min), u_max(mpc.u_max), du_min(mpc.du_min), du_max(mpc.du_max),
        ts(mpc.sample_time), v_min(mpc.wheel_speed_min), v_max(mpc.wheel_speed_max),
        accel(wheel_acceleration) {
    for (int w = 0; w < 2; ++w) {
      accel = std::min({accel, u_max[kAf + w], -u_min[kAf + w], 0.5 * du_max[kAf + w],
                        -0.5 * du_min[kAf + w]});
    }
  }

  /// Both wheels towards rest within `accel`, steering held.
  Input Brake(const State& x, const Input& previous_input) const {
    Input u = previous_input;
    for (int w = 0; w < 2; ++w) u[kAf + w] = std::clamp(-x[kVf + w] / ts, -accel, accel);
    return u;
  }
};

}  // namespace wardfleet::controller
