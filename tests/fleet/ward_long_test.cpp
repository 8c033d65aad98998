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

// A robot taken offline mid-job, standing dead in the others' way: bed_1 goes offline at 900 s
// while it docks out of parking_01, across the main corridor's parking junction, on its way to
// bay_10 (job sim-1-008). Its job goes to another bed; the fleet raises an alarm; staff move
// bed_1 off the floor 180 s later (--staff-response); every job completes. Before the alarm and
// the removal, 9 of the 30 jobs were done and the junction stood blocked for the rest of the run.
TEST(WardSimulation, ARobotDeadInTheWayIsRemovedByStaffAndEveryJobCompletesOnSeedOne) {
  const nlohmann::json s = SimulateJson(
      "--robots 6 --jobs 30 --seed 1 --duration 7200 --offline bed_1@900 --jobs-detail");
  ExpectEveryJobDoneWithoutStandstill(s);
  bool reassigned = false;
  for (const auto& job : s["jobs"]) {
    if (job["id"] == "sim-1-008") {
      reassigned = job["robot"] != "bed_1" && job["state"] == "completed";
    }
  }
  EXPECT_TRUE(reassigned) << s["jobs"];
  EXPECT_LT(s["distance_m"]["bed_1"].get<double>(), 2.0);  // it moved no more after 900 s
}

}  // namespace
