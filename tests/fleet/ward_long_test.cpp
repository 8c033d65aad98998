// The must-show as tests: 6 robots and 30 jobs in the built-in ward (`wardfleet simulate`,
// a process per run). Each run drives 6 robots for up to 2 simulated hours: about a minute in the Release build
// and more than the 15 min test timeout under AddressSanitizer, so these tests carry the ctest
// label `long` and `make test-asan` leaves them out (`-LE "e2e|long"`); the shorter wards of
// ward_simulation_test.cpp run there. docs/lifecycle.md ("Limits") gives the figures of 20 seeds.

#include <nlohmann/json.hpp>
#include <string>

#include "simulate_cli.hpp"

namespace {

using wardfleet::testing::SimulateJson;

// The must-show: every job completes, nothing collides, nothing is lost, and no robot meant to
// drive stands still for 60 s of simulated time (`deadlocks` 0). 20 seeds hold it
// (docs/lifecycle.md, "Limits"); three run here.
nlohmann::json Ward(const char* seed) {
  return SimulateJson(std::string("--robots 6 --jobs 30 --seed ") + seed + " --duration 7200");
}

void ExpectEveryJobDoneWithoutStandstill(const nlohmann::json& s) {
  ASSERT_TRUE(s.is_object());
  EXPECT_EQ(s["jobs_total"], 30);
  EXPECT_EQ(s["jobs_completed"], 30);
  EXPECT_EQ(s["jobs_failed"], 0);
  EXPECT_EQ(s["jobs_unfinished"], 0);
  EXPECT_EQ(s["collisions"], 0) << s["collision_events"];
  EXPECT_EQ(s["jobs_lost"], 0);
  EXPECT_EQ(s["deadlocks"], 0);
}

TEST(WardSimulation, SixRobotsThirtyJobsAllDoneNoRobotStandsStillOnSeedOne) {
  ExpectEveryJobDoneWithoutStandstill(Ward("1"));
}
TEST(WardSimulation, SixRobotsThirtyJobsAllDoneNoRobotStandsStillOnSeedTwo) {
  ExpectEveryJobDoneWithoutStandstill(Ward("2"));
}
TEST(WardSimulation, SixRobotsThirtyJobsAllDoneNoRobotStandsStillOnSeedFive) {
  ExpectEveryJobDoneWithoutStandstill(Ward("5"));
}

}  // namespace
