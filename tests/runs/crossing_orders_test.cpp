// Four robots meeting at a four-way crossing in every order of arrival (issue 17, "Generated floor
// plans, as tests"). The floor is the generator's (`map generate --seed 1 --layout crossing
// --min-width 3 --max-width 3`): two 3 m corridors crossing at x 30.1, y 13.6. Two beds (west,
// east) and two carts (north, south) stand 8 m out on the four arms, each sent straight across
// to a place 9 m beyond, leaving 2 s apart in the order named. The robots are the lifecycle's
// (their goals are places): the traffic rules and the deadlock resolution drive them, as `serve`
// does. The crossing's square is marked a junction (`junction: true`, docs/facility-format.md), as
// a facility's planner would mark it: junctions derived from the geometry
// (SectionSettings::derive_junctions) give the same square but are off by default (on generated
// floors they cost jobs elsewhere: docs/floor-plans.md, "Four robots at a crossing").
// scripts/crossing-orders.py runs the same and prints each robot's time over its free run.
// About two minutes in Release: label `long`.

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>

#include "wardfleet/map/facility.hpp"
#include "wardfleet/map/floor_generator.hpp"
#include "wardfleet/runs/fleet_runner.hpp"
#include "wardfleet/runs/scenario.hpp"

namespace wardfleet::runs {
namespace {

constexpr double kCx = 30.1, kCy = 13.6;  // the crossing of corridor_ew_1 and corridor_ns_2
constexpr double kStart = 8.0, kGoal = 9.0;

struct Arm {
  char id;
  const char* kind;
  double x0, y0, x1, y1, heading_deg;
};
constexpr std::array<Arm, 4> kArms{{
    {'w', "bed", kCx - kStart, kCy, kCx + kGoal, kCy, 0.0},
    {'n', "cart", kCx, kCy + kStart, kCx, kCy - kGoal, -90.0},
    {'e', "bed", kCx + kStart, kCy, kCx - kGoal, kCy, 180.0},
    {'s', "cart", kCx, kCy - kStart, kCx, kCy + kGoal, 90.0},
}};

const Arm& ArmOf(char id) {
  return *std::find_if(kArms.begin(), kArms.end(), [&](const Arm& a) { return a.id == id; });
}

class CrossingOrders : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = std::filesystem::temp_directory_path() /
           ("wardfleet_crossing_orders_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir_);
    map::FloorPlanSettings settings;
    settings.seed = 1;
    settings.layout = map::FloorLayout::kCrossing;
    settings.min_corridor_width = 3.0;
    settings.max_corridor_width = 3.0;
    std::string yaml = map::GenerateFloorPlan(settings).yaml;
    // Each robot's goal, a place on the far arm.
    std::ostringstream goals;
    for (const Arm& a : kArms) {
      goals << "  - {name: goal_" << a.id << ", kind: parking, pose: {x: " << a.x1
            << ", y: " << a.y1 << ", heading_deg: " << a.heading_deg << "}}\n";
    }
    const std::size_t places = yaml.find("places:\n");
    ASSERT_NE(places, std::string::npos);
    yaml.insert(places + 8, goals.str());
    // The crossing of the two 3 m corridors, a junction.
    std::ostringstream junction;
    junction << "  - {name: crossing_junction, junction: true, polygon: [[" << kCx - 1.5 << ", "
             << kCy - 1.5 << "], [" << kCx + 1.5 << ", " << kCy - 1.5 << "], [" << kCx + 1.5 << ", "
             << kCy + 1.5 << "], [" << kCx - 1.5 << ", " << kCy + 1.5 << "]]}\n";
    const std::size_t zones = yaml.find("zones:\n");
    ASSERT_NE(zones, std::string::npos);
    yaml.insert(zones + 7, junction.str());
    std::ofstream(dir_ / "crossing_3m.yaml") << yaml;
    // The crossing is where the test puts it: inside both corridors.
    const map::Facility floor = map::LoadFacility((dir_ / "crossing_3m.yaml").string());
    int corridors = 0;
    for (const map::Area& zone : floor.zones) {
      const bool here = map::PolygonContains(zone.polygon, {kCx, kCy});
      corridors += here && !zone.junction ? 1 : 0;
    }
    ASSERT_EQ(corridors, 2) << "the generated floor has no crossing at " << kCx << ", " << kCy;
  }
  static void TearDownTestSuite() { std::filesystem::remove_all(dir_); }

  // Runs the robots named in `order`, leaving 2 s apart; each robot's summary by its id.
  static std::map<char, FleetRobotSummary> Run(const std::string& order, FleetRunSummary* sum) {
    std::ostringstream s;
    s << "name: order_" << order << "\nfacility: crossing_3m.yaml\nrobots:\n";
    for (std::size_t k = 0; k < order.size(); ++k) {
      const Arm& a = ArmOf(order[k]);
      s << "  - id: " << a.id << "\n    kind: " << a.kind << "\n    start: {x: " << a.x0
        << ", y: " << a.y0 << ", heading_deg: " << a.heading_deg << "}\n    goal: goal_" << a.id
        << "\n    depart: " << 2.0 * static_cast<double>(k) << "\n";
    }
    s << "end: {max_time: 240.0}\n";
    const std::filesystem::path path = dir_ / ("order_" + order + ".yaml");
    std::ofstream(path) << s.str();
    const FleetRunResult run = RunFleetScenario(LoadScenario(path.string()));
    *sum = run.summary;
    std::map<char, FleetRobotSummary> out;
    for (const FleetRobotSummary& r : run.summary.robots) out[r.id[0]] = r;
    return out;
  }

  static std::filesystem::path dir_;
};
std::filesystem::path CrossingOrders::dir_;

// None gridlocked: in each of the 24 orders every robot arrives within the 240 s, and nothing
// touches. (With the robots driven by the coordinator alone, keep right and the pairwise right of
// way, 10 of 24 orders gridlock; through the lifecycle without the junction, 2.)
TEST_F(CrossingOrders, EveryRobotCrossesInEveryOrderOfArrival) {
  std::map<char, double> alone;
  for (const Arm& a : kArms) {
    FleetRunSummary sum;
    const auto r = Run(std::string(1, a.id), &sum);
    ASSERT_TRUE(r.at(a.id).reached) << a.id << " alone";
    alone[a.id] = r.at(a.id).time_to_goal;
  }
  std::string order = "ensw";  // sorted: every permutation from here
  int orders = 0;
  do {
    FleetRunSummary sum;
    const auto robots = Run(order, &sum);
    ++orders;
    std::ostringstream ratios;
    for (const auto& [id, r] : robots) {
      ratios << id << " x" << r.time_to_goal / alone[id] << " ";
    }
    EXPECT_EQ(sum.goals_reached, 4) << order << ": " << ratios.str();
    EXPECT_EQ(sum.collisions, 0) << order;
    std::printf("%s %s\n", order.c_str(), ratios.str().c_str());
  } while (std::next_permutation(order.begin(), order.end()));
  EXPECT_EQ(orders, 24);
}

}  // namespace
}  // namespace wardfleet::runs
