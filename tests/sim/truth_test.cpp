// The ground-truth log and its summary (sim/truth.hpp) on hand-made samples in the built-in
// ward's main corridor, whose walls face each other at y = 15.95 and y = 18.95 around x = 36.

#include "wardfleet/sim/truth.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <string>

namespace wardfleet::sim {
namespace {

TruthRobot Bed(const std::string& id, double x, double y, Mode mode = Mode::kDriving) {
  TruthRobot r;
  r.id = id;
  r.kind = RobotKind::kBed;
  r.length = 2.6;
  r.width = 1.0;
  r.pose = {x, y, 0.0};
  r.mode = mode;
  return r;
}

std::vector<TruthSample> Samples() {
  std::vector<TruthSample> s(5);
  for (int i = 0; i < 5; ++i) s[static_cast<std::size_t>(i)].t = 10.0 + 0.05 * i;
  // bed_a stands at x = 36; bed_b comes from 3.0 m (0.4 m apart) to 2.4 m (0.2 m overlap) and back.
  const double b_x[] = {39.0, 38.7, 38.4, 38.4, 39.0};
  const Mode a_mode[] = {Mode::kDriving, Mode::kWatchdogBraking, Mode::kWatchdogBraking,
                         Mode::kDriving, Mode::kWatchdogBraking};
  for (std::size_t i = 0; i < 5; ++i) {
    s[i].robots = {Bed("bed_a", 36.0, 17.45, a_mode[i]), Bed("bed_b", b_x[i], 17.45)};
    s[i].robots[0].longest_command_gap = 0.1 * static_cast<double>(i);
    s[i].people = {{36.0, 17.45 + 1.25}};  // 1.25 - 0.5 - 0.25 = 0.5 m from bed_a's side
  }
  s[4].robots[0].pose.y = 18.6;  // bed_a's side at 19.1: into the north wall (face 18.95)
  return s;
}

TEST(Truth, SummaryFindsTheCollisionsAndTheClearances) {
  const TruthSummary sum = SummariseTruth(Samples(), map::DefaultFacility());
  EXPECT_EQ(sum.samples, 5);
  EXPECT_NEAR(sum.duration, 0.2, 1e-12);
  ASSERT_EQ(sum.collisions.size(), 3u);
  // The overlap lasts two samples: one event, at its first.
  EXPECT_EQ(sum.collisions[0].kind, "robot_robot");
  EXPECT_DOUBLE_EQ(sum.collisions[0].t, 10.10);
  EXPECT_EQ(sum.collisions[0].a, "bed_a");
  EXPECT_EQ(sum.collisions[0].b, "bed_b");
  // At the last sample bed_a is in the wall and on the person (y 18.6 + 0.5 > 18.7 - 0.25).
  EXPECT_EQ(sum.collisions[1].kind, "robot_person");
  EXPECT_EQ(sum.collisions[2].kind, "robot_wall");
  EXPECT_DOUBLE_EQ(sum.collisions[2].t, 10.20);
  EXPECT_DOUBLE_EQ(sum.min_robot_robot_clearance, 0.0);
  EXPECT_DOUBLE_EQ(sum.min_robot_person_clearance, 0.0);
  EXPECT_DOUBLE_EQ(sum.min_wall_clearance, 0.0);
  ASSERT_EQ(sum.robots.size(), 2u);
  EXPECT_NEAR(sum.robots[1].distance_driven, 0.6 + 0.6, 1e-9);  // 0.3 + 0.3 in, 0.6 out
  EXPECT_NEAR(sum.robots[0].distance_driven, 18.6 - 17.45, 1e-9);
  // Braking from 10.05 to 10.15 (the first sample after it), then 10.20 alone.
  EXPECT_NEAR(sum.robots[0].longest_watchdog_braking, 0.10, 1e-9);
  EXPECT_NEAR(sum.robots[0].longest_command_gap, 0.4, 1e-12);
  EXPECT_EQ(sum.robots[0].final_mode, Mode::kWatchdogBraking);
  EXPECT_DOUBLE_EQ(sum.robots[1].final_pose.x, 39.0);
}

TEST(Truth, ClearancesWithoutContact) {
  std::vector<TruthSample> s = Samples();
  s.resize(1);  // 0.4 m between the beds, the person 0.5 m away, the walls 1.0 m
  const TruthSummary sum = SummariseTruth(s, map::DefaultFacility());
  EXPECT_TRUE(sum.collisions.empty());
  EXPECT_NEAR(sum.min_robot_robot_clearance, 0.4, 1e-9);
  EXPECT_NEAR(sum.min_robot_person_clearance, 0.5, 1e-9);
  EXPECT_NEAR(sum.min_wall_clearance, 1.0, 1e-6);
}

TEST(Truth, TheLogRoundTripsAndABadLineIsNamed) {
  const std::string path = testing::TempDir() + "truth_test.jsonl";
  {
    std::ofstream out(path);
    for (const TruthSample& s : Samples()) out << TruthLine(s) << '\n';
  }
  const TruthSummary from_file = SummariseTruth(path, map::DefaultFacility());
  const TruthSummary in_memory = SummariseTruth(Samples(), map::DefaultFacility());
  EXPECT_EQ(TruthSummaryJson(from_file), TruthSummaryJson(in_memory));
  {
    std::ofstream out(path, std::ios::app);
    out << R"({"t": 1.0, "robots": [{"id": "bed_a", "kind": "boat"}]})" << '\n';
  }
  try {
    ReadTruth(path);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("truth_test.jsonl:6"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("boat"), std::string::npos) << e.what();
  }
  std::remove(path.c_str());
}

}  // namespace
}  // namespace wardfleet::sim
