#pragma once
// Global routes in SE(2) over the facility with OMPL (LazyPRM on a roadmap built once per
// footprint and repaired when the map changes). See docs/planner.md.
//
// Deterministic: OMPL's global seed is set by the caller once per process (SeedOmpl), the planner
// is iteration-bounded (never wall-clock bounded) and LazyPRM starts no threads. OMPL's headers
// stay behind a pimpl.

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "wardfleet/controller/geometry.hpp"
#include "wardfleet/controller/robot_catalogue.hpp"
#include "wardfleet/map/facility.hpp"
#include "wardfleet/map/grid.hpp"

namespace wardfleet::planner {

using controller::Pose2;
using controller::Vec2;

/// The robot as the planner sees it: an oriented rectangle about the reference point.
struct Footprint {
  double length = 2.6;  ///< m, along the heading
  double width = 1.0;   ///< m
  /// Prefer travelling head first over sideways (beds: the patient's head leads). Carts may crab
  /// sideways at no extra cost. Backwards is expensive for both: the drive only creeps backwards.
  bool head_first = true;
  /// m, from the reference point forwards and backwards to the drive modules (l_f, l_r of the
  /// paper): the points that follow a turn through a door (KeyPoses).
  double l_f = 1.2;
  double l_r = 1.2;

  /// The catalogue's robot of `kind` (controller/robot_catalogue.hpp): its rectangle, its drive
  /// modules and whether it plans head first.
  static Footprint Of(controller::RobotKind kind);
  static Footprint Bed() { return Of(controller::RobotKind::kBed); }
  static Footprint Cart() { return Of(controller::RobotKind::kCart); }
};

struct PlannerSettings {
  /// m, the clearance the footprint keeps from everything occupied in the map, everywhere along
  /// the route (checked at `check_spacing`). The controller's wall_margin works inside it.
  double margin = 0.15;
  /// m, the greatest distance any point of the footprint moves between two checks along a motion.
  double check_spacing = 0.05;
  /// m, below this clearance (of the footprint's sides, approximately) a metre of route costs more.
  double preferred_clearance = 0.35;
  /// Extra cost per metre at zero clearance, relative to a metre in the open (0: length only).
  double clearance_weight = 0.3;
  /// Extra cost per metre travelled sideways (heading across the motion), relative to a metre head
  /// first, when Footprint::head_first; a metre backwards costs 5 more (docs/planner.md).
  double heading_weight = 1.0;
  /// Cost per radian of turning, in metres of route, per metre of the footprint's circumradius.
  double rotation_weight = 1.0;
  /// m, spacing of the roadmap's lattice of positions.
  double lattice_spacing = 0.5;
  /// Headings per lattice position (evenly spaced).
  int lattice_headings = 8;
  /// Neighbours each roadmap milestone is connected to, and the longest edge (m, SE(2) metric).
  int neighbours = 24;
  double max_edge = 2.0;
  /// The roadmap search is A* with its heuristic (the corridor distance to the goal) inflated by
  /// this factor: a path at most this much dearer than the roadmap's best, found with far fewer
  /// expansions; shortcutting then straightens it. 1: the roadmap's best path. [1, 5].
  double search_weight = 1.5;
  /// Iterations allowed per query before giving up with kTimeout: each roadmap search (one more
  /// after every invalid milestone or edge the lazy check finds) and each sample drawn to grow the
  /// roadmap when start and goal are not connected counts one. >= 1.
  int max_iterations = 3000;
  /// m; a start pose inside the margin (but touching nothing) is left by a straight motion to the
  /// nearest valid pose within this distance, which the route then starts with. 0: such a start
  /// is kInvalidStart. [0, 1].
  double start_recovery = 0.4;
  /// Passes of OMPL's shortcutting (after our own deterministic one) over the found path; 0: none.
  int simplify_passes = 3;

  /// Throws std::invalid_argument naming the field and its value.
  void Validate() const;
};

enum class RouteStatus { kOk, kInvalidStart, kInvalidGoal, kNoRoute, kTimeout };
/// "ok", "invalid_start", "invalid_goal", "no_route", "timeout".
const char* ToString(RouteStatus status);

struct Route {
  RouteStatus status = RouteStatus::kNoRoute;
  std::string reason;          ///< why, when not kOk
  std::vector<Pose2> poses;    ///< the route's waypoints; between them the motion is linear in
                               ///< (x, y) and the shortest rotation in heading (as validated)
  double length = 0.0;         ///< m, in the plane
  double min_clearance = 0.0;  ///< m, the least footprint clearance along the route, on the grid
  int iterations = 0;          ///< planner iterations used
  bool ok() const { return status == RouteStatus::kOk; }
};

/// Sets OMPL's process-global random seed. Call once, before the first planner is constructed
/// (OMPL seeds each generator from it when the generator is created).
void SeedOmpl(std::uint32_t seed);

/// Poses along a route, `spacing` apart at most in (x, y) and in heading times `turn_radius`
/// (the footprint's circumradius), interpolated exactly as the planner validated them.
std::vector<Pose2> Densify(const std::vector<Pose2>& poses, double spacing, double turn_radius);
/// Length in the plane of a pose sequence.
double PathLength(const std::vector<Pose2>& poses);

/// Poses the roadmap should hold for this facility and footprint: straight through each open door
/// (along its normal, both ways, every quarter metre from 2.5 m before to 2.5 m after it), turning
/// through it (the footprint's axis through a pivot on the door's centre line, at the door or a
/// quarter metre either side of it, tilted up to 45 degrees from the normal in 7.5 degree steps,
/// the footprint's centre every quarter metre along that axis up to 2 m from the pivot, as a bed
/// is steered from a corridor into a room and back), and at each place. Narrow passages are where
/// uniform sampling starves; these make them part of the roadmap.
std::vector<Pose2> KeyPoses(const map::Facility& facility, const Footprint& footprint);

class RoutePlanner {
 public:
  /// The grid is referenced, not copied: it must outlive the planner. The roadmap is built here
  /// (the expensive part, once); later changes of the grid are noticed through its revision().
  /// `key_poses` join the roadmap as milestones (KeyPoses(): through every door, at every place).
  RoutePlanner(const map::DistanceGrid& grid, Footprint footprint, PlannerSettings settings = {},
               const std::vector<Pose2>& key_poses = {});
  ~RoutePlanner();
  RoutePlanner(const RoutePlanner&) = delete;
  RoutePlanner& operator=(const RoutePlanner&) = delete;

  Route Plan(const Pose2& start, const Pose2& goal);

  /// Whether the footprint at `pose` keeps the margin.
  bool Valid(const Pose2& pose) const;
  /// The least footprint clearance along a route (densified at check_spacing).
  double RouteClearance(const std::vector<Pose2>& poses) const;

  const Footprint& footprint() const { return footprint_; }
  const PlannerSettings& settings() const { return settings_; }
  std::size_t RoadmapMilestones() const;

 private:
  class Impl;
  const map::DistanceGrid& grid_;
  Footprint footprint_;
  PlannerSettings settings_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace wardfleet::planner
