// Allocation of queued jobs to idle robots: the estimate's arithmetic, the optimum against brute
// force over every allocation of small random cases, capability, battery, reachability, priority,
// ties, and the greedy baseline.
//
// The facility here is a line of places (x = 0, 10, ..., y = 0) and travel is |dx| + |dy| at
// 1 m/s, so that every expected number can be worked out by hand.

#include "wardfleet/fleet/allocation.hpp"
#include "wardfleet/fleet/travel_times.hpp"
#include "wardfleet/map/world_map.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <random>
#include <set>
#include <string>
#include <vector>

namespace wardfleet::fleet {
namespace {

map::Facility Line() {
  map::Facility f;
  f.name = "line";
  for (int i = 0; i <= 10; ++i) {
    map::Place p;
    p.name = "p" + std::to_string(i);
    p.pose = controller::Pose2{10.0 * i, 0.0, 0.0};
    f.places.push_back(p);
  }
  return f;
}

// |dx| + |dy| seconds; robots in `blocked` cannot reach anything.
TravelTimeFn Manhattan(const map::Facility& f, std::set<std::string> blocked = {}) {
  return [&f, blocked](const std::string& robot, const controller::Pose2& from,
                       const std::string& place) -> std::optional<double> {
    if (blocked.count(robot)) return std::nullopt;
    const controller::Pose2& to = f.FindPlace(place)->pose;
    return std::abs(to.x - from.x) + std::abs(to.y - from.y);
  };
}

Job Queued(const std::string& id, JobKind kind, const std::string& pickup,
           const std::string& dropoff, Priority priority = Priority::kRoutine,
           double submitted_at = 0.0) {
  JobRequest r;
  r.id = id;
  r.kind = kind;
  r.priority = priority;
  r.requester = "nurse.kim";
  r.pickup = pickup;
  r.dropoff = dropoff;
  return NewJob(r, TimeAt(submitted_at));
}

IdleRobot Robot(const std::string& id, RobotKind kind, double x, double soc = 1.0) {
  return IdleRobot{id, kind, controller::Pose2{x, 0.0, 0.0}, soc};
}

constexpr auto kBed = RobotKind::kBed;
constexpr auto kCart = RobotKind::kCart;
constexpr auto kTransfer = JobKind::kPatientTransfer;
constexpr auto kMaterial = JobKind::kMaterial;

std::string RobotOf(const AllocationResult& r, const std::string& job) {
  for (const Assignment& a : r.assignments) {
    if (a.job_id == job) return a.robot_id;
  }
  return "";
}

Unfit DeferralOf(const AllocationResult& r, const std::string& job) {
  for (const Deferral& d : r.deferred) {
    if (d.job_id == job) return d.reason;
  }
  return Unfit::kNone;
}

class AllocationTest : public ::testing::Test {
 protected:
  map::Facility line_ = Line();
  TravelTimeFn travel_ = Manhattan(line_);
  AllocationSettings settings_;
};

TEST_F(AllocationTest, EstimateFollowsTheDocumentedModel) {
  const Job job = Queued("j", kTransfer, "p3", "p5");
  const Fitness f = Assess(TimeAt(100.0), job, Robot("b", kBed, 0.0), line_, travel_, settings_);
  ASSERT_EQ(f.unfit, Unfit::kNone);
  EXPECT_DOUBLE_EQ(f.estimate.to_pickup, 30.0);          // 0 -> 30 m at 1 m/s
  EXPECT_DOUBLE_EQ(f.estimate.pickup_to_dropoff, 20.0);  // 30 -> 50 m
  EXPECT_DOUBLE_EQ(f.estimate.wait_for_start, 0.0);
  EXPECT_DOUBLE_EQ(Seconds(f.estimate.completion),
                   100.0 + 30.0 + 60.0 + 20.0 + 60.0);  // with both dwells
  // 50 s driving at 0.8 m/s = 40 m at 0.0004 per m, and 170 s at 0.00002 per s.
  EXPECT_NEAR(f.estimate.energy, 40.0 * 0.0004 + 170.0 * 0.00002, 1e-12);

  Job later = job;
  later.request.earliest_start = TimeAt(200.0);  // the robot is there at 130 s: it waits 70 s
  const Fitness w = Assess(TimeAt(100.0), later, Robot("b", kBed, 0.0), line_, travel_, settings_);
  EXPECT_DOUBLE_EQ(w.estimate.wait_for_start, 70.0);
  EXPECT_DOUBLE_EQ(Seconds(w.estimate.completion), 200.0 + 60.0 + 20.0 + 60.0);
  EXPECT_EQ(w.unfit, Unfit::kNone);              // 70 s <= max_early_wait 120 s
  later.request.earliest_start = TimeAt(260.0);  // 130 s of waiting
  EXPECT_EQ(Assess(TimeAt(100.0), later, Robot("b", kBed, 0.0), line_, travel_, settings_).unfit,
            Unfit::kNotYet);
}

// Every allocation of n <= 4 jobs to m <= 4 robots (each job to one robot or none, each robot at
// most one job, only fit pairs), against Allocate's.
TEST_F(AllocationTest, MatchesBruteForceOnSmallCases) {
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> place(0, 10);
  std::uniform_int_distribution<int> count(1, 4);
  std::uniform_int_distribution<int> coin(0, 1);
  std::uniform_int_distribution<int> priority(0, 2);
  std::uniform_real_distribution<double> charge(0.14, 0.25);  // some cannot take long jobs
  int cases_with_choice = 0;
  for (int c = 0; c < 300; ++c) {
    std::vector<Job> jobs;
    const int n = count(rng);
    for (int i = 0; i < n; ++i) {
      const int a = place(rng);
      const int b = (a + 1 + place(rng) % 10) % 11;  // another place
      jobs.push_back(Queued("j" + std::to_string(i), coin(rng) ? kTransfer : kMaterial,
                            "p" + std::to_string(a), "p" + std::to_string(b),
                            static_cast<Priority>(priority(rng)), 0.1 * i));
    }
    std::vector<IdleRobot> robots;
    const int m = count(rng);
    for (int r = 0; r < m; ++r) {
      robots.push_back(Robot("r" + std::to_string(r), coin(rng) ? kBed : kCart,
                             10.0 * place(rng) + 3.0, charge(rng)));
    }
    const double now = 50.0;
    const AllocationResult got = Allocate(TimeAt(now), jobs, robots, line_, travel_, settings_);

    // The objective: weighted completion of the assigned, deferred_completion for the others.
    std::vector<std::vector<Fitness>> fit(n);
    for (int i = 0; i < n; ++i) {
      for (int r = 0; r < m; ++r) {
        fit[i].push_back(Assess(TimeAt(now), jobs[i], robots[r], line_, travel_, settings_));
      }
    }
    const auto weight = [&](int i) { return settings_.Weight(jobs[i].request.priority); };
    double best = std::numeric_limits<double>::infinity();
    int allocations = 0;
    std::vector<int> robot_of(n, -1);
    std::vector<bool> used(m, false);
    std::function<void(int, double)> search = [&](int i, double cost) {
      if (i == n) {
        best = std::min(best, cost);
        ++allocations;
        return;
      }
      search(i + 1, cost + weight(i) * got.deferred_completion);
      for (int r = 0; r < m; ++r) {
        if (used[r] || fit[i][r].unfit != Unfit::kNone) continue;
        used[r] = true;
        search(i + 1, cost + weight(i) * (Seconds(fit[i][r].estimate.completion) - now));
        used[r] = false;
      }
    };
    search(0, 0.0);
    cases_with_choice += allocations > 2;

    double got_cost = got.weighted_completion;
    std::set<std::string> robots_used;
    for (const Assignment& a : got.assignments) {
      EXPECT_TRUE(robots_used.insert(a.robot_id).second) << "case " << c << ": robot used twice";
    }
    for (const Deferral& d : got.deferred) {
      const auto it =
          std::find_if(jobs.begin(), jobs.end(), [&](const Job& j) { return j.id() == d.job_id; });
      got_cost += settings_.Weight(it->request.priority) * got.deferred_completion;
    }
    EXPECT_EQ(got.assignments.size() + got.deferred.size(), jobs.size());
    // Costs are compared at 1 ms of weighted time per job (allocation.hpp).
    EXPECT_NEAR(got_cost, best, 1e-3 * n) << "case " << c;
  }
  EXPECT_GT(cases_with_choice, 150);  // the cases are not mostly trivial
}

TEST_F(AllocationTest, BedsNeverGetMaterialAndCartsNeverGetTransfers) {
  // The cart is right at the transfer's pickup, the bed right at the material's.
  const std::vector<Job> jobs = {Queued("transfer", kTransfer, "p2", "p4"),
                                 Queued("material", kMaterial, "p8", "p6")};
  const std::vector<IdleRobot> robots = {Robot("cart", kCart, 20.0), Robot("bed", kBed, 80.0)};
  for (const auto& result :
       {Allocate(TimeAt(0.0), jobs, robots, line_, travel_, settings_),
        AllocateGreedy(TimeAt(0.0), jobs, robots, line_, travel_, settings_)}) {
    EXPECT_EQ(RobotOf(result, "transfer"), "bed");
    EXPECT_EQ(RobotOf(result, "material"), "cart");
  }
  // With beds only, material waits, and says why.
  const std::vector<IdleRobot> beds = {Robot("bed", kBed, 80.0)};
  const AllocationResult r = Allocate(TimeAt(0.0), jobs, beds, line_, travel_, settings_);
  EXPECT_EQ(RobotOf(r, "transfer"), "bed");
  EXPECT_EQ(DeferralOf(r, "material"), Unfit::kWrongKind);
}

TEST_F(AllocationTest, ARobotIsNeverGivenAJobItsBatteryCannotFinish) {
  // j: 0 -> 100 m -> 0 m: 200 s driving (160 m) and 120 s dwell:
  // 160 * 0.0004 + 320 * 0.00002 = 0.0704 of a charge, so it needs 0.2204 with the 0.15 reserve.
  const std::vector<Job> jobs = {Queued("j", kTransfer, "p10", "p0")};
  const std::vector<IdleRobot> low = {Robot("near", kBed, 0.0, 0.22)};
  const AllocationResult refused = Allocate(TimeAt(0.0), jobs, low, line_, travel_, settings_);
  EXPECT_TRUE(refused.assignments.empty());
  EXPECT_EQ(DeferralOf(refused, "j"), Unfit::kBattery);
  EXPECT_TRUE(
      AllocateGreedy(TimeAt(0.0), jobs, low, line_, travel_, settings_).assignments.empty());

  const std::vector<IdleRobot> enough = {Robot("near", kBed, 0.0, 0.2205)};
  EXPECT_EQ(RobotOf(Allocate(TimeAt(0.0), jobs, enough, line_, travel_, settings_), "j"), "near");

  // A farther robot with charge gets it instead of the nearer one without.
  const std::vector<IdleRobot> two = {Robot("low", kBed, 100.0, 0.16), Robot("full", kBed, 0.0)};
  EXPECT_EQ(RobotOf(Allocate(TimeAt(0.0), jobs, two, line_, travel_, settings_), "j"), "full");
  EXPECT_EQ(RobotOf(AllocateGreedy(TimeAt(0.0), jobs, two, line_, travel_, settings_), "j"),
            "full");
}

TEST_F(AllocationTest, UnreachableRobotsAreSkippedAndJobsTooEarlyWait) {
  const TravelTimeFn blocked = Manhattan(line_, {"stuck"});
  const std::vector<Job> jobs = {Queued("j", kMaterial, "p1", "p2")};
  const std::vector<IdleRobot> robots = {Robot("stuck", kCart, 10.0), Robot("free", kCart, 90.0)};
  EXPECT_EQ(RobotOf(Allocate(TimeAt(0.0), jobs, robots, line_, blocked, settings_), "j"), "free");
  const std::vector<IdleRobot> only_stuck = {Robot("stuck", kCart, 10.0)};
  EXPECT_EQ(DeferralOf(Allocate(TimeAt(0.0), jobs, only_stuck, line_, blocked, settings_), "j"),
            Unfit::kUnreachable);

  std::vector<Job> early = jobs;
  early[0].request.earliest_start = TimeAt(1000.0);  // the cart would stand 990 s at p1
  EXPECT_EQ(DeferralOf(Allocate(TimeAt(0.0), early, robots, line_, travel_, settings_), "j"),
            Unfit::kNotYet);
}

TEST_F(AllocationTest, StatComesFirstWhereFirstComeFirstServedWouldNot) {
  // One bed at 0. The routine job came first and is nearer; the stat one is 50 m away.
  const std::vector<Job> jobs = {Queued("routine", kTransfer, "p1", "p2", Priority::kRoutine, 0.0),
                                 Queued("stat", kTransfer, "p5", "p6", Priority::kStat, 1.0)};
  const std::vector<IdleRobot> robots = {Robot("bed", kBed, 0.0)};
  const AllocationResult best = Allocate(TimeAt(10.0), jobs, robots, line_, travel_, settings_);
  EXPECT_EQ(RobotOf(best, "stat"), "bed");
  EXPECT_EQ(DeferralOf(best, "routine"), Unfit::kRobotsTaken);
  // stat: 50 + 60 + 10 + 60 = 180 s, weighted 9.
  EXPECT_DOUBLE_EQ(best.weighted_completion, 9.0 * 180.0);
  EXPECT_EQ(
      RobotOf(AllocateGreedy(TimeAt(10.0), jobs, robots, line_, travel_, settings_), "routine"),
      "bed");
}

TEST_F(AllocationTest, EveryIdleCapableRobotIsUsedAndBeatsTheGreedyBaseline) {
  // Beds at 5 m and 60 m. The first job is picked up at 10 m, the second at 0 m; both go to 20 m.
  const std::vector<IdleRobot> apart = {Robot("b0", kBed, 5.0), Robot("b60", kBed, 60.0)};
  // Approaches: b0 -> 10: 5, b60 -> 10: 50, b0 -> 0: 5, b60 -> 0: 60. Greedy: first to b0,
  // second to b60: 5 + 60 = 65 s of approach; optimal: first to b60, second to b0: 50 + 5 = 55 s.
  const std::vector<Job> myopic = {
      Queued("first", kTransfer, "p1", "p2", Priority::kRoutine, 0.0),
      Queued("second", kTransfer, "p0", "p2", Priority::kRoutine, 1.0)};
  const AllocationResult g2 = AllocateGreedy(TimeAt(0.0), myopic, apart, line_, travel_, settings_);
  const AllocationResult b2 = Allocate(TimeAt(0.0), myopic, apart, line_, travel_, settings_);
  EXPECT_EQ(RobotOf(g2, "first"), "b0");
  EXPECT_EQ(RobotOf(b2, "first"), "b60");
  EXPECT_EQ(RobotOf(b2, "second"), "b0");
  // Both legs to p2 (20 m) plus 120 s of dwell: greedy (5 + 10 + 120) + (60 + 20 + 120) = 335;
  // optimal (50 + 10 + 120) + (5 + 20 + 120) = 325.
  EXPECT_DOUBLE_EQ(g2.weighted_completion, 335.0);
  EXPECT_DOUBLE_EQ(b2.weighted_completion, 325.0);

  // Three idle carts, three jobs: none left idle while a job waits.
  const std::vector<Job> three = {Queued("a", kMaterial, "p5", "p6"),
                                  Queued("b", kMaterial, "p5", "p7"),
                                  Queued("c", kMaterial, "p5", "p8")};
  const std::vector<IdleRobot> carts = {Robot("c1", kCart, 50.0), Robot("c2", kCart, 0.0),
                                        Robot("c3", kCart, 100.0)};
  EXPECT_EQ(Allocate(TimeAt(0.0), three, carts, line_, travel_, settings_).assignments.size(), 3u);
}

TEST_F(AllocationTest, TiesAreBrokenTheSameWayWhateverTheInputOrder) {
  // Two identical beds at the same spot and two identical jobs submitted at the same time:
  // by id, j1 goes to bed_a and j2 to bed_b.
  std::vector<Job> jobs = {Queued("j2", kTransfer, "p3", "p4"),
                           Queued("j1", kTransfer, "p3", "p4")};
  std::vector<IdleRobot> robots = {Robot("bed_b", kBed, 0.0), Robot("bed_a", kBed, 0.0)};
  for (int order = 0; order < 4; ++order) {
    if (order == 1 || order == 3) std::swap(jobs[0], jobs[1]);
    if (order == 2) std::swap(robots[0], robots[1]);
    const AllocationResult r = Allocate(TimeAt(0.0), jobs, robots, line_, travel_, settings_);
    ASSERT_EQ(r.assignments.size(), 2u);
    EXPECT_EQ(r.assignments[0].job_id, "j1");  // canonical order
    EXPECT_EQ(RobotOf(r, "j1"), "bed_a") << "order " << order;
    EXPECT_EQ(RobotOf(r, "j2"), "bed_b") << "order " << order;
    const AllocationResult g = AllocateGreedy(TimeAt(0.0), jobs, robots, line_, travel_, settings_);
    EXPECT_EQ(RobotOf(g, "j1"), "bed_a") << "order " << order;
  }
  // Three beds, three jobs, all alike: the same rule, earlier jobs to earlier ids.
  const std::vector<Job> three = {Queued("x", kTransfer, "p3", "p4"),
                                  Queued("y", kTransfer, "p3", "p4"),
                                  Queued("z", kTransfer, "p3", "p4")};
  const std::vector<IdleRobot> beds = {Robot("b3", kBed, 0.0), Robot("b1", kBed, 0.0),
                                       Robot("b2", kBed, 0.0)};
  const AllocationResult r = Allocate(TimeAt(0.0), three, beds, line_, travel_, settings_);
  EXPECT_EQ(RobotOf(r, "x"), "b1");
  EXPECT_EQ(RobotOf(r, "y"), "b2");
  EXPECT_EQ(RobotOf(r, "z"), "b3");
}

TEST_F(AllocationTest, NoJobsOrNoRobotsIsNotAnError) {
  const std::vector<Job> jobs = {Queued("j", kTransfer, "p1", "p2", Priority::kStat)};
  const std::vector<IdleRobot> robots = {Robot("b", kBed, 0.0)};
  const AllocationResult no_jobs = Allocate(TimeAt(0.0), {}, robots, line_, travel_, settings_);
  EXPECT_TRUE(no_jobs.assignments.empty() && no_jobs.deferred.empty());
  const AllocationResult no_robots = Allocate(TimeAt(0.0), jobs, {}, line_, travel_, settings_);
  EXPECT_TRUE(no_robots.assignments.empty());
  ASSERT_EQ(no_robots.deferred.size(), 1u);
  EXPECT_EQ(no_robots.deferred[0].reason, Unfit::kWrongKind);  // no robot of its kind is idle
  EXPECT_DOUBLE_EQ(no_robots.deferred_cost, 0.0);              // nobody could have done it
}

TEST_F(AllocationTest, BadInputIsNamed) {
  const auto expect = [](auto&& f, const std::string& part) {
    try {
      f();
      ADD_FAILURE() << "expected an error containing '" << part << "'";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << e.what();
    }
  };
  std::vector<Job> jobs = {Queued("j", kTransfer, "p1", "p2")};
  const std::vector<IdleRobot> robots = {Robot("b", kBed, 0.0)};
  const std::vector<IdleRobot> twice = {Robot("b", kBed, 0.0), Robot("b", kBed, 5.0)};
  expect([&] { Allocate(TimeAt(0.0), jobs, twice, line_, travel_); }, "robot 'b' is given twice");
  const std::vector<IdleRobot> overcharged = {Robot("b", kBed, 0.0, 1.5)};
  expect([&] { Allocate(TimeAt(0.0), jobs, overcharged, line_, travel_); },
         "robot 'b': state of charge");
  const TravelTimeFn negative = [](const std::string&, const controller::Pose2&,
                                   const std::string&) -> std::optional<double> { return -3.0; };
  expect([&] { Allocate(TimeAt(0.0), jobs, robots, line_, negative); }, "travel time -3");
  std::vector<Job> unknown = {Queued("j", kTransfer, "p1", "p99")};
  expect([&] { Allocate(TimeAt(0.0), unknown, robots, line_, travel_); }, "unknown place 'p99'");
  ApplyTransition(jobs[0], JobState::kAssigned, TimeAt(1.0), "allocated", {ActorKind::kSystem, "a"},
                  "b");
  expect([&] { AllocateGreedy(TimeAt(0.0), jobs, robots, line_, travel_); },
         "job 'j' is assigned, not queued");
  AllocationSettings s;
  s.weight_stat = 2.0;  // below urgent's 3
  expect([&] { s.Validate(); }, "AllocationSettings.weight_stat = 2");
  s = {};
  s.energy.reserve = 1.0;
  expect([&] { s.Validate(); }, "EnergyModel.reserve = 1");
}

// The travel times come from the planner. A place it finds no route to from two different starts
// is unreachable for the kind: asked again from a third, it does not plan (a failed plan runs the
// whole iteration budget: 4.5 s for a bed into a room of the generated ring floor 2, asked again
// at every re-solve from wherever an idle bed stood; the run took more than 15 minutes of wall
// time). A reachable place still plans, and the other kind is asked for its own.
TEST(TravelTimesTest, APlaceTwoStartsFoundNoRouteToIsNotPlannedForAgain) {
  map::Facility f = map::DefaultFacility();
  for (map::Door& d : f.doors) {
    if (d.name == "room_08_door") d.open = false;  // room_08 sealed
  }
  const map::WorldMap world(f);
  TravelTimes travel(world);
  auto at = [&](const std::string& place) { return map::RequirePlace(f, place).pose; };
  EXPECT_FALSE(travel.Estimate(RobotKind::kBed, at("parking_01"), "bay_08").has_value());
  EXPECT_FALSE(travel.Estimate(RobotKind::kBed, at("lift_a"), "bay_08").has_value());
  EXPECT_EQ(travel.plans(), 2);
  EXPECT_FALSE(travel.Estimate(RobotKind::kBed, at("bay_09"), "bay_08").has_value());
  EXPECT_EQ(travel.plans(), 2);
  EXPECT_EQ(travel.hits(), 1);
  EXPECT_TRUE(travel.Estimate(RobotKind::kBed, at("bay_09"), "bay_10").has_value());
  EXPECT_EQ(travel.plans(), 3);
  EXPECT_FALSE(travel.Estimate(RobotKind::kCart, at("bay_09"), "bay_08").has_value());
  EXPECT_EQ(travel.plans(), 4);
}

}  // namespace
}  // namespace wardfleet::fleet
