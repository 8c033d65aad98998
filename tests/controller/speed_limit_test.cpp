// The speed limit applied to a command (controller/src/speed_limit.cpp; docs/server.md, "ISN
// silence").

#include "wardfleet/controller/speed_limit.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace wardfleet::controller {
namespace {

TEST(SpeedLimit, BoundsTheWheelAccelerations) {
  controller::State x;
  x << 0, 0, 0, 1.0, 0.2;
  controller::Input u;
  u << 0.5, 0.5, 0.1, -0.1;
  // v_f = 1.0 over a 0.3 limit: braking, but at most 1.5 m/s^2; v_r = 0.2 may reach 0.3 in 0.1 s.
  const controller::Input out = LimitSpeed(u, x, 0.3, 0.1, 1.5);
  EXPECT_DOUBLE_EQ(out(0), -1.5);
  EXPECT_DOUBLE_EQ(out(1), 0.5);
  x(4) = 0.28;  // now 0.5 m/s^2 would overshoot: (0.3 - 0.28) / 0.1 = 0.2 m/s^2
  EXPECT_NEAR(LimitSpeed(u, x, 0.3, 0.1, 1.5)(1), 0.2, 1e-12);
  EXPECT_DOUBLE_EQ(out(2), 0.1);
  EXPECT_DOUBLE_EQ(out(3), -0.1);
  const controller::Input same = LimitSpeed(u, x, std::numeric_limits<double>::infinity(), 0.1, 1.5);
  EXPECT_EQ(same, u);
}

}  // namespace
}  // namespace wardfleet::controller
