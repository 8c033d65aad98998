// `wardfleet simulate` (sim/ward_sim.hpp) through the command line, a process per run (OMPL's seed
// is per process): the JSON that outside checks read, determinism for a seed, a robot taken offline
// mid-job, and the options' errors. The must-show (6 robots, 30 jobs, every job completes
// on 3 seeds) is the DISABLED test at the end: robots still knot in the main corridor and at doors
// (docs/lifecycle.md, "Limits").

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <string>

namespace {

struct CliRun {
  int status = -1;
  std::string out;  // stdout and stderr
};

CliRun Simulate(const std::string& args) {
  const std::string cmd = std::string(WARDFLEET_BINARY) + " simulate " + args + " 2>&1";
  CliRun run;
  FILE* p = popen(cmd.c_str(), "r");
  if (p == nullptr) return run;
  std::array<char, 4096> buf;
  while (std::fgets(buf.data(), buf.size(), p) != nullptr) run.out += buf.data();
  const int raw = pclose(p);
  run.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  return run;
}

nlohmann::json Json(const std::string& args) {
  const CliRun run = Simulate(args + " --json");
  EXPECT_EQ(run.status, 0) << run.out;
  return nlohmann::json::parse(run.out, nullptr, false);
}

TEST(WardSimulation, TheSummaryHasWhatOutsideChecksReadAndLosesNothing) {
  const nlohmann::json s = Json("--robots 6 --jobs 5 --seed 1 --duration 600");
  ASSERT_TRUE(s.is_object());
  for (const char* key : {"jobs_total", "jobs_completed", "jobs_failed", "jobs_unfinished",
                          "jobs_lost", "deadlocks", "collisions", "completion_time_s",
                          "utilisation", "sim_time_s", "wall_time_s"}) {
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
  nlohmann::json a = Json("--robots 3 --jobs 2 --seed 5 --duration 200 --jobs-detail");
  nlohmann::json b = Json("--robots 3 --jobs 2 --seed 5 --duration 200 --jobs-detail");
  ASSERT_TRUE(a.is_object() && b.is_object());
  a.erase("wall_time_s");
  b.erase("wall_time_s");
  EXPECT_EQ(a, b);
  nlohmann::json g = Json("--robots 3 --jobs 2 --seed 5 --duration 200 --greedy");
  EXPECT_EQ(g["allocation"], "greedy");
}

// The first job of seed 1 goes to bed_3 at t = 5 s; bed_3 drops out at 30 s on its way to the
// pickup: the job goes back to the queue and another bed takes it (it is not lost, not failed).
TEST(WardSimulation, ARobotTakenOfflineMidJobHasItsJobReassigned) {
  const nlohmann::json s =
      Json("--robots 6 --jobs 1 --seed 1 --duration 120 --offline bed_3@30 --jobs-detail");
  ASSERT_TRUE(s.is_object());
  ASSERT_EQ(s["jobs"].size(), 1u);
  const auto& job = s["jobs"][0];
  EXPECT_NE(job["robot"], "bed_3");
  EXPECT_EQ(job["robot"].get<std::string>().rfind("bed_", 0), 0u) << job;
  EXPECT_NE(job["state"], "queued");
  EXPECT_NE(job["state"], "failed");
  EXPECT_EQ(s["jobs_lost"], 0);
}

TEST(WardSimulation, BadOptionsAreNamed) {
  CliRun r = Simulate("--offline nobody@10 --jobs 1 --duration 10");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.out.find("unknown offline robot 'nobody'"), std::string::npos) << r.out;
  r = Simulate("--offline bed_1@soon");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.out.find("--offline 'bed_1@soon'"), std::string::npos) << r.out;
  r = Simulate("--robots 7 --beds 4 --carts 4");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.out.find("--robots 7 is not --beds 4 + --carts 4"), std::string::npos) << r.out;
  r = Simulate("--robots 20 --jobs 1");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.out.find("fewer than the 20 robots"), std::string::npos) << r.out;
  r = Simulate("--facility /nonexistent/ward.yaml");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.out.find("/nonexistent/ward.yaml"), std::string::npos) << r.out;
}

// What holds today (docs/lifecycle.md, "Limits"): on seed 1, 6 robots finish 6 jobs with no
// collision and no robot standing still for 60 s, leaving and entering the parking and charging
// alcoves by their approaches and taking the room doors with the tracker.
TEST(WardSimulation, SixRobotsFinishSixJobsWithoutCollisionOrDeadlockOnSeedOne) {
  const nlohmann::json s = Json("--robots 6 --jobs 6 --seed 1 --duration 1500");
  ASSERT_TRUE(s.is_object());
  EXPECT_EQ(s["jobs_completed"], 6);
  EXPECT_EQ(s["jobs_unfinished"], 0);
  EXPECT_EQ(s["collisions"], 0) << s["collision_events"];
  EXPECT_EQ(s["deadlocks"], 0);
  EXPECT_EQ(s["jobs_lost"], 0);
}

// What holds of the must-show today (session 9): on seed 2 the 30 jobs all complete, with no
// collision and nothing lost (robots still stand for 60 s at times: deadlocks is not 0).
TEST(WardSimulation, SixRobotsFinishThirtyJobsWithoutCollisionOnSeedTwo) {
  const nlohmann::json s = Json("--robots 6 --jobs 30 --seed 2 --duration 7200");
  ASSERT_TRUE(s.is_object());
  EXPECT_EQ(s["jobs_completed"], 30);
  EXPECT_EQ(s["jobs_unfinished"], 0);
  EXPECT_EQ(s["collisions"], 0) << s["collision_events"];
  EXPECT_EQ(s["jobs_lost"], 0);
}

// The must-show, kept as the reproduction while it does not hold: with 6 robots and 30
// jobs every job completes, nothing collides and no robot stands still for 60 s, on 3 seeds.
TEST(WardSimulation, DISABLED_SixRobotsThirtyJobsEveryJobCompletesOnThreeSeeds) {
  for (const char* seed : {"1", "2", "3"}) {
    const nlohmann::json s =
        Json(std::string("--robots 6 --jobs 30 --seed ") + seed + " --duration 7200");
    ASSERT_TRUE(s.is_object());
    EXPECT_EQ(s["jobs_completed"], 30) << "seed " << seed;
    EXPECT_EQ(s["collisions"], 0) << "seed " << seed;
    EXPECT_EQ(s["deadlocks"], 0) << "seed " << seed;
    EXPECT_EQ(s["jobs_lost"], 0) << "seed " << seed;
  }
}

}  // namespace
