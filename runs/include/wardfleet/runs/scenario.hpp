#pragma once
// A closed-loop scenario for one robot: walls, a reference route, the start state, obstacles that
// may move, appear and disappear, the end condition and controller overrides. The file format is
// docs/scenario-format.md; LoadScenario reads it.

#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "wardfleet/controller/geometry.hpp"
#include "wardfleet/controller/obstacle.hpp"
#include "wardfleet/controller/settings.hpp"
#include "wardfleet/controller/types.hpp"

namespace wardfleet::runs {

using controller::Vec2;

/// The reference route: a polyline, optionally with circular fillets at its corners, travelled at
/// a constant wheel speed with a heading mode.
struct ReferenceSpec {
  std::vector<Vec2> polyline;  ///< m, world frame; at least 2 distinct points
  double fillet_radius = 0.0;  ///< m; 0 = sharp corners. Each corner's fillet must fit its legs.
  double speed = 5.0 / 3.6;    ///< m/s, both wheels' reference speed (v_f = v_r)
  enum class HeadingMode { kTangent, kFixed } heading_mode = HeadingMode::kTangent;
  double fixed_heading = 0.0;  ///< rad, used with HeadingMode::kFixed
};

/// An obstacle of the scenario: its state at `appear_time` and its lifetime.
struct ObstacleSpec {
  std::string name;
  /// Shape, pose, world-frame velocity and turn rate at appear_time (CVTR motion from then on:
  /// the velocity vector rotates at the turn rate; the heading rotates at the same rate).
  controller::Obstacle obstacle;
  double appear_time = 0.0;                                         ///< s
  double disappear_time = std::numeric_limits<double>::infinity();  ///< s
};

struct EndCondition {
  /// s; the run stops here whatever happened (it "did not reach the end").
  double max_time = 60.0;
  /// The run ends (reached) when the robot's progress along the reference reaches the end of the
  /// reference (the C.G. passes the line through the last point, normal to the last leg).
  bool reach_reference_end = true;
};

struct PlantSpec {
  int substeps = 100;  ///< RK4 sub-steps per controller period (100 at T_s = 0.1 s: 1 ms)
};

/// A robot of a fleet scenario: where it starts and where the coordinator sends it.
struct FleetRobotSpec {
  std::string id;
  std::string kind = "bed";  ///< "bed" or "cart" (fleet::RobotModel)
  controller::Pose2 start;
  controller::Pose2 goal;
  std::string start_place, goal_place;  ///< the places' names when the file gave places
  double depart_time = 0.0;             ///< s; when it is sent (it waits at rest until then)
};

struct Scenario {
  std::string name;
  std::string description;
  std::string source_path;               ///< the file it was read from ("" for built-in)
  std::vector<std::vector<Vec2>> walls;  ///< polylines, m
  ReferenceSpec reference;
  controller::State start_state = controller::State::Zero();
  controller::Input start_input = controller::Input::Zero();  ///< a_f, a_r = 0; steering angles
  std::vector<ObstacleSpec> obstacles;
  EndCondition end;
  PlantSpec plant;
  controller::VehicleGeometry robot;
  controller::MpcSettings controller;  ///< Table I defaults with the file's overrides and variant

  // --- Fleet scenarios (docs/scenario-format.md, "Fleet scenarios") ---------------------------
  /// Non-empty: a fleet scenario on a facility, each robot with its own route planned by the
  /// fleet coordinator; walls, reference, start and robot are then not used, and the obstacles are
  /// people and objects (given to the coordinator as the tracker would).
  std::vector<FleetRobotSpec> robots;
  /// The facility file (resolved against the scenario's folder); empty: the built-in ward.
  std::string facility_path;
  bool is_fleet() const { return !robots.empty(); }

  /// The wall polylines as segments.
  std::vector<controller::Segment> WallSegments() const;
};

/// Reads a scenario file. Throws std::invalid_argument with "FILE:LINE: what is wrong" for a
/// malformed file (YAML syntax, unknown or missing keys, wrong types, values out of range,
/// a degenerate reference, controller settings that fail MpcSettings::Validate).
Scenario LoadScenario(const std::string& path);
/// The same from text; `name_for_errors` stands in for the file name in messages.
Scenario ParseScenario(const std::string& yaml_text, const std::string& name_for_errors);

}  // namespace wardfleet::runs
