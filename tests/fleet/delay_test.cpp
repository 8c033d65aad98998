// The command delay from odometry echoes (fleet/src/delay.cpp).

#include "wardfleet/fleet/delay.hpp"

#include <gtest/gtest.h>

#include <random>

namespace wardfleet::fleet {
namespace {

TEST(Delay, RecoversASymmetricOneWayDelayWithUnsyncedClocks) {
  // Server publishes every 0.1 s; the command reaches the robot 40 ms later and is applied at
  // once; the robot's odometry (50 Hz, its clock 1234.5 s ahead) carries the echo; it reaches the
  // server 40 ms after it was sent.
  DelayEstimator est;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> phase(0.0, 0.02);
  const double robot_offset = 1234.5;
  for (std::uint64_t seq = 1; seq <= 30; ++seq) {
    const double t_pub = 0.1 * static_cast<double>(seq);
    est.Published(seq, t_pub);
    const double applied_robot = t_pub + 0.040 + robot_offset;
    const double sent_robot = applied_robot + phase(rng);  // the next 50 Hz odometry
    const double age = sent_robot - applied_robot;
    const double seen = sent_robot - robot_offset + 0.040;
    const auto sample = est.OnEcho(seq, age, seen);
    ASSERT_TRUE(sample.has_value());
    EXPECT_NEAR(*sample, 0.040, 1e-9);
    // Later odometry echoing the same seq gives nothing new.
    EXPECT_FALSE(est.OnEcho(seq, age + 0.02, seen + 0.02).has_value());
  }
  ASSERT_TRUE(est.delay().has_value());
  EXPECT_NEAR(*est.delay(), 0.040, 1e-9);
  EXPECT_EQ(est.samples(), 20u);  // the window
}

TEST(Delay, MedianIgnoresOutliers) {
  DelayEstimator est(20);
  for (std::uint64_t seq = 1; seq <= 20; ++seq) {
    est.Published(seq, seq * 0.1);
    // Four of twenty echoes are late by 0.6 s round trip (a retransmission).
    const double extra = seq % 5 == 0 ? 0.6 : 0.0;
    est.OnEcho(seq, 0.01, seq * 0.1 + 0.06 + 0.01 + extra);
  }
  EXPECT_NEAR(*est.delay(), 0.03, 1e-9);  // (0.06 + 0.01 - 0.01) / 2
}

TEST(Delay, UnknownOrForgottenOrOldSeqsGiveNoSample) {
  DelayEstimator est(20, 4);
  EXPECT_FALSE(est.delay().has_value());
  for (std::uint64_t seq = 1; seq <= 10; ++seq) est.Published(seq, seq * 0.1);
  EXPECT_FALSE(est.OnEcho(0, 0.0, 2.0).has_value());   // no command applied yet
  EXPECT_FALSE(est.OnEcho(3, 0.0, 2.0).has_value());   // forgotten (only 7..10 remembered)
  EXPECT_FALSE(est.OnEcho(99, 0.0, 2.0).has_value());  // never published
  EXPECT_FALSE(est.OnEcho(8, -0.1, 2.0).has_value());  // negative age
  EXPECT_TRUE(est.OnEcho(9, 0.0, 1.0).has_value());
  EXPECT_FALSE(est.OnEcho(8, 0.0, 1.1).has_value());  // older than an echo already seen
  EXPECT_EQ(est.total_samples(), 1);
  EXPECT_THROW(DelayEstimator(0), std::invalid_argument);
}

}  // namespace
}  // namespace wardfleet::fleet
