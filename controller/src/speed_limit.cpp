#include "wardfleet/controller/speed_limit.hpp"

#include <algorithm>
#include <cmath>

namespace wardfleet::controller {

controller::Input LimitSpeed(const controller::Input& u, const controller::State& x, double v_limit,
                             double dt, double max_deceleration) {
  if (!std::isfinite(v_limit) || !(dt > 0)) return u;
  controller::Input out = u;
  const int wheels[2][2] = {{controller::kVf, controller::kAf}, {controller::kVr, controller::kAr}};
  for (const auto& [vi, ai] : wheels) {
    const double v = x(vi);
    // The acceleration that brings the wheel exactly to +-v_limit after dt, floored at braking.
    const double a_hi = std::max((v_limit - v) / dt, -max_deceleration);
    const double a_lo = std::min((-v_limit - v) / dt, max_deceleration);
    out(ai) = std::clamp(out(ai), a_lo, a_hi);
  }
  return out;
}

}  // namespace wardfleet::controller
