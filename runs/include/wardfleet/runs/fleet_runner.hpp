#pragma once
// The deterministic in-process fleet simulation: the fleet coordinator (fleet/, the same core the
// server runs) drives every robot of a fleet scenario on its facility, each robot's plant the
// rigid-body model integrated with RK4 between the 10 Hz cycles, people and objects moving with
// CVTR and given to the coordinator as the tracker would give them. Collisions and clearances are
// measured exactly (polygon distances) every 10 ms of the plant.

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "wardfleet/controller/geometry.hpp"
#include "wardfleet/runs/runner.hpp"
#include "wardfleet/runs/scenario.hpp"

namespace wardfleet::runs {

struct FleetRobotSummary {
  std::string id;
  std::string kind;
  std::string route_status = "ok";  ///< of its first plan (planner::ToString)
  double route_length = 0.0;        ///< m, its first route
  bool reached = false;
  double time_to_goal = 0.0;          ///< s from departure; the run's end when not reached
  double distance = 0.0;              ///< m driven (C.G.)
  double min_clearance_robots = 0.0;  ///< m to any other robot (inf with no other robot)
  double min_clearance_people = 0.0;  ///< m to any person or object (inf with none)
  double min_clearance_walls = 0.0;   ///< m to the facility's solid pieces
  double max_speed = 0.0;             ///< m/s, the larger wheel speed
  int fallback_steps = 0;
  int replans = 0;
  int keep_right_steps = 0;  ///< cycles in which the keep-right rule moved its reference
};

struct FleetRunSummary {
  std::string scenario;
  /// Contact events: a pair (robot-robot, robot-person or robot-wall) that starts to overlap.
  int collisions = 0;
  std::vector<std::string> collision_events;  ///< "A and B at T s", the first few
  double min_clearance_robots = 0.0;
  double min_clearance_people = 0.0;
  double min_clearance_walls = 0.0;
  int goals_reached = 0;
  int goals_total = 0;
  double time = 0.0;  ///< s simulated
  int cycles = 0;
  TimingStats cycle_time_us;  ///< the coordinator's whole cycle (all robots), wall time
  std::vector<FleetRobotSummary> robots;
};

/// Every robot's pose and every obstacle's outline at one plant instant, for figures.
struct FleetFrame {
  double t = 0.0;
  std::vector<controller::State> robots;  ///< each robot's true state, in scenario order
  std::vector<controller::Input> inputs;  ///< the command each was given at t
  std::vector<std::string> activity;      ///< fleet::ToString(Activity) of each
  std::vector<std::string> status;        ///< controller::ToString(MpcStatus) of each
  std::vector<std::string> note;          ///< traffic rules: "keep_right", "yield:ID" or
  std::vector<controller::ConvexPolygon> obstacles;
};

struct FleetRunResult {
  Scenario scenario;
  FleetRunSummary summary;
  std::vector<FleetFrame> frames;  ///< every cycle
};

/// One row per robot per cycle: t,robot,x,y,heading_deg,v_f,v_r,a_f,a_r,delta_f_deg,delta_r_deg,
/// activity,status,rule.
void WriteFleetCsv(const FleetRunResult& run, const std::string& path);

/// Runs a fleet scenario (scenario.is_fleet()) until every robot has reached its goal or
/// end.max_time. Deterministic except for the timing figures, given OMPL's seed (planner::SeedOmpl
/// once per process). Throws std::invalid_argument when the scenario is not a fleet scenario.
FleetRunResult RunFleetScenario(const Scenario& scenario);

nlohmann::json FleetSummaryJson(const FleetRunSummary& summary);

}  // namespace wardfleet::runs
