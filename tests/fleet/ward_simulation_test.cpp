// `wardfleet simulate` (runs/ward_sim.hpp) through the command line, a process per run (OMPL's seed
// is per process): the JSON that outside checks read, determinism for a seed, a robot taken offline
// mid-job, and the options' errors. The 30-job wards of the must-show are in
// ward_long_test.cpp (label long: left out of the sanitizer suite).

#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "simulate_cli.hpp"

namespace {

using wardfleet::testing::CliRun;
using wardfleet::testing::Simulate;
using wardfleet::testing::SimulateJson;

TEST(WardSimulation, TheSummaryHasWhatOutsideChecksReadAndLosesNothing) {
  const nlohmann::json s =
      SimulateJson("--robots 6 --jobs 5 --seed 1 --duration 600 --no-free-run");
  ASSERT_TRUE(s.is_object());
  for (const char* key :
       {"jobs_total", "jobs_completed", "jobs_failed", "jobs_unfinished", "jobs_lost", "deadlocks",
        "collisions", "completion_time_s", "utilisation", "sim_time_s", "wall_time_s"}) {
    EXPECT_TRUE(s.contains(key)) << key;
  }
  EXPECT_EQ(s["jobs_total"], 5);  // seed 1 requests its 5th job at 590 s
  EXPECT_EQ(s["jobs_lost"], 0);
  EXPECT_EQ(s["collisions"], 0) << s["collision_events"];
  EXPECT_EQ(s["jobs_completed"].get<int>() + s["jobs_failed"].get<int>() +
                s["jobs_cancelled"].get<int>() + s["jobs_unfinished"].get<int>(),
            5);
  EXPECT_GE(s["jobs_completed"].get<int>(), 1);
  EXPECT_LE(s["sim_time_s"].get<double>(), 600.05);
  ASSERT_EQ(s["utilisation"].size(), 6u);
  for (const auto& [id, u] : s["utilisation"].items()) {
    EXPECT_GE(u.get<double>(), 0.0) << id;
    EXPECT_LE(u.get<double>(), 1.0) << id;
  }
  EXPECT_TRUE(s["completion_time_s"].contains("mean"));
  EXPECT_TRUE(s["completion_time_s"].contains("p95"));
  EXPECT_EQ(s["allocation"], "assignment");
}

TEST(WardSimulation, ASeedGivesTheSameRunEveryTime) {
  nlohmann::json a = SimulateJson("--robots 3 --jobs 2 --seed 5 --duration 200 --jobs-detail");
  nlohmann::json b = SimulateJson("--robots 3 --jobs 2 --seed 5 --duration 200 --jobs-detail");
  ASSERT_TRUE(a.is_object() && b.is_object());
  a.erase("wall_time_s");
  b.erase("wall_time_s");
  EXPECT_EQ(a, b);
  nlohmann::json g =
      SimulateJson("--robots 3 --jobs 2 --seed 5 --duration 200 --greedy --no-free-run");
  EXPECT_EQ(g["allocation"], "greedy");
  EXPECT_TRUE(g["either_end_leads"].get<bool>());  // the default
  // The paper's robot, front first, on request: reported, and the run still loses nothing.
  nlohmann::json e =
      SimulateJson("--robots 3 --jobs 2 --seed 5 --duration 200 --front-leads --no-free-run");
  EXPECT_FALSE(e["either_end_leads"].get<bool>());
  EXPECT_EQ(e["jobs_lost"], 0);
  EXPECT_EQ(e["collisions"], 0);
}

// The first job of seed 1 goes to bed_3 at t = 5 s; bed_3 drops out at 30 s on its way to the
// pickup: the job goes back to the queue and another bed takes it (it is not lost, not failed).
TEST(WardSimulation, ARobotTakenOfflineMidJobHasItsJobReassignedAndItCompletes) {
  const nlohmann::json s = SimulateJson(
      "--robots 6 --jobs 1 --seed 1 --duration 900 --offline bed_3@30 --jobs-detail --no-free-run");
  ASSERT_TRUE(s.is_object());
  ASSERT_EQ(s["jobs"].size(), 1u);
  const auto& job = s["jobs"][0];
  EXPECT_NE(job["robot"], "bed_3");
  EXPECT_EQ(job["robot"].get<std::string>().rfind("bed_", 0), 0u) << job;
  EXPECT_EQ(job["state"], "completed") << job;
  EXPECT_EQ(s["jobs_lost"], 0);
  EXPECT_EQ(s["collisions"], 0) << s["collision_events"];
}

// Issue 15: progress goes to standard error (a line about every 5 s of wall time, so this short
// run may have none), never to standard output, and changes nothing in the run; --quiet has none.
TEST(WardSimulation, ProgressIsOnStandardErrorAndQuietHasNone) {
  const CliRun plain = Simulate("--robots 2 --jobs 1 --seed 3 --duration 60 --json --no-free-run");
  const CliRun quiet =
      Simulate("--robots 2 --jobs 1 --seed 3 --duration 60 --json --quiet --no-free-run");
  ASSERT_EQ(plain.status, 0) << plain.all();
  ASSERT_EQ(quiet.status, 0) << quiet.all();
  EXPECT_EQ(quiet.err, "");
  std::istringstream lines(plain.err);
  for (std::string line; std::getline(lines, line);) {
    EXPECT_EQ(line.rfind("simulate: t = ", 0), 0u) << line;  // progress lines and nothing else
  }
  nlohmann::json a = nlohmann::json::parse(plain.out, nullptr, false);
  nlohmann::json b = nlohmann::json::parse(quiet.out, nullptr, false);
  ASSERT_TRUE(a.is_object() && b.is_object()) << plain.all() << quiet.all();
  a.erase("wall_time_s");
  b.erase("wall_time_s");
  EXPECT_EQ(a, b);
}

TEST(WardSimulation, BadOptionsAreNamed) {
  CliRun r = Simulate("--offline nobody@10 --jobs 1 --duration 10");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("unknown offline robot 'nobody'"), std::string::npos) << r.all();
  r = Simulate("--offline bed_1@soon");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("--offline 'bed_1@soon'"), std::string::npos) << r.all();
  r = Simulate("--robots 7 --beds 4 --carts 4");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("--robots 7 is not --beds 4 + --carts 4"), std::string::npos) << r.all();
  r = Simulate("--robots 20 --jobs 1");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("fewer than the 20 robots"), std::string::npos) << r.all();
  r = Simulate("--facility /nonexistent/ward.yaml");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("/nonexistent/ward.yaml"), std::string::npos) << r.all();
}

// What holds today (docs/lifecycle.md, "Limits"): on seed 1, 6 robots finish 6 jobs with no
// collision and no robot standing still for 60 s, leaving and entering the parking and charging
// alcoves by their approaches and taking the room doors with the tracker.
TEST(WardSimulation, SixRobotsFinishSixJobsWithoutCollisionOrDeadlockOnSeedOne) {
  const nlohmann::json s =
      SimulateJson("--robots 6 --jobs 6 --seed 1 --duration 1500 --jobs-detail");
  ASSERT_TRUE(s.is_object());
  EXPECT_EQ(s["jobs_completed"], 6);
  EXPECT_EQ(s["jobs_unfinished"], 0);
  EXPECT_EQ(s["collisions"], 0) << s["collision_events"];
  EXPECT_EQ(s["deadlocks"], 0);
  EXPECT_EQ(s["jobs_lost"], 0);
  // Issue 17's time split: each job's parts add up to its completion time; every job has a free
  // run (its legs alone) no shorter than its planned routes, and the run's ratio is over them.
  double driving = 0.0, alone = 0.0, queues = 0.0;
  for (const nlohmann::json& job : s["jobs"]) {
    const nlohmann::json& t = job["time_split_s"];
    const double parts = t["robot_wait"].get<double>() + t["driving"].get<double>() +
                         t["queues"].get<double>() + t["dwell"].get<double>();
    EXPECT_NEAR(parts, job["finished_s"].get<double>() - job["submitted_s"].get<double>(), 0.25)
        << job;
    ASSERT_TRUE(t["free_run"].is_number()) << job;
    EXPECT_GT(t["route"].get<double>(), 0.0) << job;
    EXPECT_GE(t["free_run"].get<double>(), t["route"].get<double>()) << job;
    driving += t["driving"].get<double>();
    alone += t["free_run"].get<double>();
    queues += t["queues"].get<double>();
    double by_zone = 0.0;
    for (const nlohmann::json& z : job["queue_s_by_zone"]) {
      EXPECT_FALSE(z["zone"].get<std::string>().empty()) << job;
      EXPECT_GT(z["s"].get<double>(), 0.0) << job;
      by_zone += z["s"].get<double>();
    }
    EXPECT_NEAR(by_zone, t["queues"].get<double>(), 0.25) << job;
  }
  ASSERT_TRUE(s["traffic_delay_ratio"].is_number()) << s;
  EXPECT_NEAR(s["traffic_delay_ratio"].get<double>(), driving / alone, 0.01);
  EXPECT_NEAR(s["travel_delay_ratio"].get<double>(), (driving + queues) / alone, 0.01);
  EXPECT_NEAR(s["time_split_s"]["free_run"].get<double>(), alone / 6.0, 0.1);
}

// Alone on the floor (one bed and a cart parked at its home, one job), the job's driving is its
// free run: the same legs, lifecycle and controller. Seed 3's first job, bay_12 to radiology,
// drives about 200 s on routes of about 130 s: the controller's tracking, not the traffic.
TEST(WardSimulation, AJobAloneOnTheFloorDrivesItsFreeRunAndNoFreeRunLeavesItOut) {
  const nlohmann::json s =
      SimulateJson("--robots 2 --jobs 1 --seed 3 --duration 600 --jobs-detail --quiet");
  ASSERT_TRUE(s.is_object());
  ASSERT_EQ(s["jobs_completed"], 1) << s;
  const nlohmann::json& t = s["jobs"][0]["time_split_s"];
  EXPECT_NEAR(t["free_run"].get<double>(), t["driving"].get<double>(),
              0.02 * t["driving"].get<double>())
      << t;
  EXPECT_EQ(t["queues"], 0.0) << t;
  EXPECT_LT(t["route"].get<double>(), t["free_run"].get<double>()) << t;
  EXPECT_NEAR(s["traffic_delay_ratio"].get<double>(), 1.0, 0.02) << s;
  const nlohmann::json n = SimulateJson(
      "--robots 2 --jobs 1 --seed 3 --duration 600 --jobs-detail --quiet --no-free-run");
  ASSERT_TRUE(n.is_object());
  EXPECT_TRUE(n["traffic_delay_ratio"].is_null()) << n;
  EXPECT_TRUE(n["time_split_s"]["free_run"].is_null()) << n;
  EXPECT_TRUE(n["jobs"][0]["time_split_s"]["route"].is_null()) << n;
  EXPECT_EQ(n["jobs"][0]["time_split_s"]["driving"], t["driving"]);  // the run itself is the same
}

}  // namespace
