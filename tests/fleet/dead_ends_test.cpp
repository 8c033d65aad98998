// A bed leaves every dead end of every generated floor (issue 17, "Manoeuvres the robots really
// have"): at the end of each corridor that ends at a wall, facing that wall (it drove in head
// first), sent to the middle of the farthest corridor, driven alone by the coordinator with the
// robot's own motion (RK4). With its front made to lead, a bed in a dead end too narrow to turn in
// creeps backwards at Eq. (25)'s eta_min; with either end leading it drives out foot first.

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>
#include <vector>

#include "wardfleet/controller/model.hpp"
#include "wardfleet/fleet/coordinator.hpp"
#include "wardfleet/map/facility.hpp"
#include "wardfleet/map/floor_generator.hpp"
#include "wardfleet/map/world_map.hpp"
#include "wardfleet/planner/planner.hpp"

namespace wardfleet::fleet {
namespace {

const map::Area* ZoneOf(const map::Facility& f, const std::string& name) {
  for (const map::Area& q : f.zones) {
    if (q.name == name) return &q;
  }
  return nullptr;
}

// A zone's bounding box: x0, y0, x1, y1.
std::array<double, 4> BoundsOf(const map::Area& zone) {
  double x0 = std::numeric_limits<double>::infinity(), y0 = x0, x1 = -x0, y1 = -x0;
  for (const controller::Vec2& p : zone.polygon) {
    x0 = std::min(x0, p.x());
    y0 = std::min(y0, p.y());
    x1 = std::max(x1, p.x());
    y1 = std::max(y1, p.y());
  }
  return {x0, y0, x1, y1};
}

// The middle of a corridor's zone, facing along it.
Pose2 MiddleOf(const map::Area& zone) {
  const auto [x0, y0, x1, y1] = BoundsOf(zone);
  return {0.5 * (x0 + x1), 0.5 * (y0 + y1), x1 - x0 >= y1 - y0 ? 0.0 : M_PI / 2};
}

struct DeadEnd {
  std::string name;  // "corridor_ns_2 (south end)"
  const map::Area* zone = nullptr;
  Pose2 pose;  // the bed at its end, facing the end wall
};

// The bed's pose at each dead end the generator reports: on the corridor's axis, its front 0.3 m
// from the end of the corridor's zone, facing it.
std::vector<DeadEnd> DeadEndsOf(const map::FloorPlan& plan, const map::Facility& f) {
  const RobotModel bed = RobotModel::Bed();
  const double back = 0.5 * bed.geometry.length + 0.3;
  std::vector<DeadEnd> out;
  for (const std::string& d : plan.dead_ends) {
    const std::string zone = d.substr(0, d.find(' '));
    const map::Area* z = ZoneOf(f, zone);
    if (z == nullptr) {
      ADD_FAILURE() << plan.name << ": no zone " << zone;
      continue;
    }
    const auto [x0, y0, x1, y1] = BoundsOf(*z);
    const double cx = 0.5 * (x0 + x1), cy = 0.5 * (y0 + y1);
    Pose2 at;
    if (d.find("south") != std::string::npos)
      at = {cx, y0 + back, -M_PI / 2};
    else if (d.find("north") != std::string::npos)
      at = {cx, y1 - back, M_PI / 2};
    else if (d.find("west") != std::string::npos)
      at = {x0 + back, cy, M_PI};
    else if (d.find("east") != std::string::npos)
      at = {x1 - back, cy, 0.0};
    else
      ADD_FAILURE() << plan.name << ": which end is '" << d << "'?";
    out.push_back({plan.name + " " + d, z, at});
  }
  return out;
}

struct OutRun {
  bool planned = false, arrived = false, rear_led = false;
  // It arrived, or its centre came kOut m from where it stood (the bed, reversing at
  // eta_min, stood after 4.2 m; the generated dead ends are 6 m deep and more).
  bool left = false;
  double time = 0.0, distance = 0.0;
};

constexpr double kOut = 10.0;  // m

OutRun DriveOut(const map::WorldMap& world, const Pose2& from, const Pose2& to, Lead lead) {
  CoordinatorSettings settings;
  settings.either_end_leads = true;
  Coordinator c(world, settings);
  c.AddRobot("bed", RobotModel::Bed());
  RouteEnds ends;
  ends.lead = lead;
  OutRun run;
  run.planned = c.SendTo("bed", from, to, ends).ok();
  run.rear_led = c.Robot("bed")->rear_leads;
  RobotObservation obs{"bed", controller::State::Zero(), controller::Input::Zero()};
  obs.state << from.x, from.y, from.heading, 0.0, 0.0;
  const RobotModel model = RobotModel::Bed();
  for (int cycle = 0; run.planned && cycle < 3000; ++cycle) {
    c.BeginCycle(TimeAt(0.1 * cycle), std::span(&obs, 1), {});
    for (std::size_t k = 0; k < c.num_solves(); ++k) c.SolveOne(k);
    const RobotCommand cmd = c.EndCycle().at(0);
    obs.previous_input = cmd.input;
    const controller::State next =
        controller::IntegrateRk4(model.geometry, obs.state, cmd.input, 0.1, 10);
    run.distance += std::hypot(next[0] - obs.state[0], next[1] - obs.state[1]);
    obs.state = next;
    run.left = run.left || std::hypot(next[0] - from.x, next[1] - from.y) >= kOut;
    run.time = 0.1 * (cycle + 1);
    if (c.Robot("bed")->activity == Activity::kArrived) {
      run.arrived = run.left = true;
      break;
    }
  }
  return run;
}

// Every layout on floor seeds 1 to 3: every dead end, to the middle of the farthest corridor.
TEST(GeneratedFloors, ABedLeavesEveryDeadEndOfEveryFloor) {
  planner::SeedOmpl(1);
  int dead_ends = 0, out_of = 0, arrived = 0;
  for (const map::FloorLayout layout : {map::FloorLayout::kRing, map::FloorLayout::kCrossing,
                                        map::FloorLayout::kSpine, map::FloorLayout::kGrid}) {
    for (std::uint32_t seed = 1; seed <= 3; ++seed) {
      map::FloorPlanSettings settings;
      settings.layout = layout;
      settings.seed = seed;
      const map::FloorPlan plan = map::GenerateFloorPlan(settings);
      const map::Facility f = map::ParseFacility(plan.yaml, plan.name + ".yaml");
      const map::WorldMap world(f);
      for (const DeadEnd& d : DeadEndsOf(plan, f)) {
        Pose2 far;
        std::string far_name;
        double farthest = 0.0;
        for (const auto& [name, width] : plan.corridors) {
          const Pose2 m = MiddleOf(*ZoneOf(f, name));
          const double r = std::hypot(m.x - d.pose.x, m.y - d.pose.y);
          if (r > farthest) {
            farthest = r;
            far = m;
            far_name = name;
          }
        }
        ASSERT_FALSE(far_name.empty()) << plan.name;
        const OutRun run = DriveOut(world, d.pose, far, Lead::kEither);
        ++dead_ends;
        out_of += run.left;
        arrived += run.arrived;
        std::printf("%s to %s: planned %d, left %d, arrived %d in %.1f s (%.1f m), rear led %d\n",
                    d.name.c_str(), far_name.c_str(), run.planned, run.left, run.arrived, run.time,
                    run.distance, run.rear_led);
        EXPECT_TRUE(run.planned) << d.name << " to " << far_name;
        EXPECT_TRUE(run.left) << d.name << " to " << far_name << ": " << run.distance << " m in "
                              << run.time << " s";
      }
    }
  }
  // Arriving at the far corridor's middle is more than leaving: on spine and grid floors 9 of 41
  // did not within 300 s (docs/fleet.md, "Either end leading").
  std::printf("%d of %d dead ends left, %d arrived\n", out_of, dead_ends, arrived);
  EXPECT_GT(dead_ends, 10);
}

}  // namespace
}  // namespace wardfleet::fleet
