#pragma once
// The simulator's ground truth (`wardfleet sim --truth FILE`, docs/sim.md gives the format) and
// what a run did, computed from it: collisions, clearances, distances, watchdog braking and
// command gaps. Deterministic; used by `wardfleet demo` and the end-to-end tests.

#include <limits>
#include <nlohmann/json.hpp>
#include <span>
#include <string>
#include <vector>

#include "wardfleet/controller/geometry.hpp"
#include "wardfleet/map/facility.hpp"
#include "wardfleet/sim/robot_sim.hpp"

namespace wardfleet::sim {

/// One robot in one truth sample.
struct TruthRobot {
  std::string id;
  RobotKind kind = RobotKind::kBed;
  double length = 0.0;                  ///< m, footprint
  double width = 0.0;                   ///< m
  controller::Pose2 pose;               ///< true pose of the footprint's centre (the C.G.)
  double v_f = 0.0, v_r = 0.0;          ///< m/s, true wheel speeds
  double delta_f = 0.0, delta_r = 0.0;  ///< rad
  Mode mode = Mode::kIdle;
  /// s, the firmware's longest gap between valid commands so far (Firmware::LongestCommandGap).
  double longest_command_gap = 0.0;
};

/// One line of the truth log: everything at time t (s since the simulator started).
struct TruthSample {
  double t = 0.0;
  std::vector<TruthRobot> robots;
  std::vector<controller::Vec2> people;  ///< centres of 0.5 x 0.5 m squares
};

/// The sample as one line of JSON (no newline).
std::string TruthLine(const TruthSample& sample);
/// Parses one line; throws std::invalid_argument naming `where` and what is wrong.
TruthSample ParseTruthLine(const std::string& line, const std::string& where);
/// Reads a truth log; throws std::invalid_argument "PATH:LINE: ..." for a malformed line,
/// std::runtime_error when the file cannot be read.
std::vector<TruthSample> ReadTruth(const std::string& path);

struct CollisionEvent {
  double t = 0.0;    ///< s, the first sample of the contact
  std::string kind;  ///< "robot_robot", "robot_person" or "robot_wall"
  std::string a;     ///< the robot
  std::string b;     ///< the other robot, "person N" (0-based index) or the wall piece's index
};

struct RobotTruthSummary {
  std::string id;
  double distance_driven = 0.0;           ///< m, along the sampled true path
  double longest_watchdog_braking = 0.0;  ///< s, the longest run of samples in watchdog_braking
  double longest_command_gap = 0.0;       ///< s, as the firmware recorded it, at the end
  controller::Pose2 final_pose;
  Mode final_mode = Mode::kIdle;
};

struct TruthSummary {
  double duration = 0.0;  ///< s, first to last sample
  int samples = 0;
  /// Contacts as they begin (a contact that lasts several samples is one event; a new one after
  /// it ended is another): footprint overlaps between robots, with people, with the facility's
  /// solid pieces (SolidPieces()).
  std::vector<CollisionEvent> collisions;
  static constexpr double kNone = std::numeric_limits<double>::infinity();
  double min_robot_robot_clearance = kNone;   ///< m; inf with fewer than two robots
  double min_robot_person_clearance = kNone;  ///< m; inf without people
  double min_wall_clearance = kNone;          ///< m
  std::vector<RobotTruthSummary> robots;      ///< in the order of the first sample
};

/// Summarises samples (in time order) against the facility's walls and fixtures.
TruthSummary SummariseTruth(std::span<const TruthSample> samples, const map::Facility& facility);
/// The same from a truth log (ReadTruth's exceptions).
TruthSummary SummariseTruth(const std::string& path, const map::Facility& facility);
/// The summary as a JSON object (infinite clearances as null).
nlohmann::json TruthSummaryJson(const TruthSummary& summary);

}  // namespace wardfleet::sim
