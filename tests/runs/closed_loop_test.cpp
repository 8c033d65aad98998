// The "must show" for the paper's scenarios, as tests: the proposed MPC passes A, B and C
// without collision, within every limit and the speed-difference bounds, and reaches the end.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "wardfleet/runs/runner.hpp"
#include "wardfleet/runs/scenario.hpp"

#ifndef WARDFLEET_SOURCE_DIR
#define WARDFLEET_SOURCE_DIR "."
#endif

namespace wardfleet::runs {
namespace {

Scenario Load(const std::string& file, controller::Variant variant) {
  Scenario s = LoadScenario(std::string(WARDFLEET_SOURCE_DIR) + "/scenarios/" + file);
  s.controller.variant = variant;
  return s;
}

void ExpectPasses(const RunSummary& s) {
  EXPECT_FALSE(s.collision) << "collision at " << s.collision_time.value_or(-1) << " s";
  EXPECT_TRUE(s.limits_held) << (s.limit_violations.empty() ? "" : s.limit_violations[0]);
  EXPECT_TRUE(s.reached_end) << "stopped at t = " << s.time_to_end;
  EXPECT_LE(s.max_linearised_speed_difference, 0.1 + 1e-6);
  EXPECT_LE(s.max_speed_difference, 0.12);
  EXPECT_EQ(s.fallback_steps, 0);
  EXPECT_GT(s.min_clearance_obstacles, 0.1);
  EXPECT_GT(s.min_clearance_walls, 0.05);
}

TEST(PaperScenarios, AStraightCorridorProposedPasses) {
  const RunResult run =
      RunScenario(Load("paper_a_straight_corridor.yaml", controller::Variant::kProposed));
  ExpectPasses(run.summary);
  // It passes below O1 (y < 0 at x = 12) and above O2 (y > 0 at x = 24).
  for (const StepLog& s : run.steps) {
    if (std::abs(s.state[0] - 12.0) < 0.1) {
      EXPECT_LT(s.state[1], 0.0);
    }
    if (std::abs(s.state[0] - 24.0) < 0.1) {
      EXPECT_GT(s.state[1], 0.0);
    }
  }
}

TEST(PaperScenarios, BTurningCorridorProposedPasses) {
  const RunResult run =
      RunScenario(Load("paper_b_turning_corridor.yaml", controller::Variant::kProposed));
  ExpectPasses(run.summary);
}

TEST(PaperScenarios, CComparisonProposedPasses) {
  const RunResult run =
      RunScenario(Load("paper_c_comparison.yaml", controller::Variant::kProposed));
  ExpectPasses(run.summary);
}

TEST(PaperScenarios, CPlainIsMoreAggressiveThanProposed) {
  // The paper's qualitative result (Fig. 8): without prediction and the speed-difference
  // constraint the wheel speed difference grows. Collisions and stalls are reported, not asserted.
  const RunResult plain = RunScenario(Load("paper_c_comparison.yaml", controller::Variant::kPlain));
  const RunResult proposed =
      RunScenario(Load("paper_c_comparison.yaml", controller::Variant::kProposed));
  EXPECT_GT(plain.summary.max_speed_difference, 2.0 * proposed.summary.max_speed_difference);
  EXPECT_TRUE(plain.summary.limits_held);
  auto max_heading = [](const RunResult& r) {
    double m = 0.0;
    for (const StepLog& s : r.steps) m = std::max(m, std::abs(s.state[2]));
    return m;
  };
  EXPECT_GT(max_heading(plain), 2.0 * max_heading(proposed));
}

TEST(PaperScenarios, ThePaperVariantRunsToItsEndConditionWithoutGarbage) {
  for (const char* f : {"paper_a_straight_corridor.yaml", "paper_b_turning_corridor.yaml",
                        "paper_c_comparison.yaml"}) {
    const RunResult run = RunScenario(Load(f, controller::Variant::kPaper));
    EXPECT_TRUE(run.summary.limits_held) << f;
    for (const StepLog& s : run.steps) {
      ASSERT_TRUE(s.state.allFinite()) << f << " t=" << s.t;
      ASSERT_TRUE(s.input.allFinite()) << f << " t=" << s.t;
    }
  }
}

// The remedy is not tuned to the three scenarios: with every static obstacle moved by -1, 0, +1 m
// along x and -0.2, 0, +0.2 m along y (27 runs), the proposed MPC never collides, holds every
// limit and the speed-difference bounds, and reaches the end in all but a few runs (a gap of
// 0.35 m either side of the bed can leave it crawling: counted, not hidden).
TEST(PaperScenarios, PerturbedObstaclesNeverCollide) {
  int runs = 0, reached = 0;
  for (const char* f : {"paper_a_straight_corridor.yaml", "paper_b_turning_corridor.yaml",
                        "paper_c_comparison.yaml"}) {
    for (double dx : {-1.0, 0.0, 1.0}) {
      for (double dy : {-0.2, 0.0, 0.2}) {
        Scenario sc = Load(f, controller::Variant::kProposed);
        for (ObstacleSpec& o : sc.obstacles) {
          if (o.obstacle.velocity.norm() > 0.0) continue;
          o.obstacle.pose.x += dx;
          o.obstacle.pose.y += dy;
        }
        const RunSummary s = RunScenario(sc).summary;
        const std::string where =
            std::string(f) + " dx=" + std::to_string(dx) + " dy=" + std::to_string(dy);
        EXPECT_FALSE(s.collision) << where << " at " << s.collision_time.value_or(-1);
        EXPECT_TRUE(s.limits_held) << where;
        EXPECT_LE(s.max_speed_difference, 0.12) << where;
        EXPECT_LE(s.max_linearised_speed_difference, 0.1 + 1e-6) << where;
        ++runs;
        reached += s.reached_end ? 1 : 0;
      }
    }
  }
  EXPECT_GE(reached, runs - 2) << reached << " of " << runs << " reached the end";
}

TEST(PaperScenarios, RunsAreDeterministic) {
  const Scenario sc = Load("paper_c_comparison.yaml", controller::Variant::kProposed);
  const RunResult a = RunScenario(sc), b = RunScenario(sc);
  ASSERT_EQ(a.steps.size(), b.steps.size());
  for (std::size_t i = 0; i < a.steps.size(); ++i) {
    ASSERT_EQ(a.steps[i].state, b.steps[i].state) << "step " << i;
  }
}

}  // namespace
}  // namespace wardfleet::runs
