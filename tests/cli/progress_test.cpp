// The progress lines of `wardfleet simulate` (server/progress.hpp): when one is due, and what it
// says. Times are made up: the throttle has no clock of its own.

#include "wardfleet/cli/progress.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <stdexcept>

namespace wardfleet::cli {
namespace {

using Clock = ProgressThrottle::Clock;
using std::chrono::milliseconds;
using std::chrono::seconds;

TEST(ProgressThrottle, ALineEveryFiveSecondsFromTheStartAndFromTheLastLine) {
  const Clock::time_point t0{};
  ProgressThrottle throttle(t0, seconds(5));
  EXPECT_FALSE(throttle.Due(t0));
  EXPECT_FALSE(throttle.Due(t0 + milliseconds(4999)));
  EXPECT_TRUE(throttle.Due(t0 + seconds(5)));
  EXPECT_FALSE(throttle.Due(t0 + seconds(6)));  // the next one 5 s after this one
  EXPECT_FALSE(throttle.Due(t0 + milliseconds(9999)));
  EXPECT_TRUE(throttle.Due(t0 + seconds(10)));
  // After a slow stretch (one simulated second took 30 s): one line, not a burst of six.
  EXPECT_TRUE(throttle.Due(t0 + seconds(40)));
  EXPECT_FALSE(throttle.Due(t0 + seconds(41)));
  EXPECT_TRUE(throttle.Due(t0 + seconds(45)));
}

TEST(ProgressThrottle, APeriodThatIsNotPositiveIsRefused) {
  EXPECT_THROW(ProgressThrottle(Clock::time_point{}, seconds(0)), std::invalid_argument);
  EXPECT_THROW(ProgressThrottle(Clock::time_point{}, seconds(-1)), std::invalid_argument);
}

TEST(SimulateProgressLine, SaysTheSimulatedTimeOfTheCapAndTheJobsCompletedOfThoseRequested) {
  const runs::WardSimProgress p{.t = 1200.0,
                                .duration = 7200.0,
                                .jobs_requested = 30,
                                .jobs_submitted = 20,
                                .jobs_completed = 12};
  EXPECT_EQ(SimulateProgressLine(p), "simulate: t = 1200 / 7200 s, 12 of 30 jobs completed");
}

}  // namespace
}  // namespace wardfleet::cli
