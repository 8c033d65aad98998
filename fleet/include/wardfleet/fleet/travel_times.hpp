#pragma once
// Travel times for allocation (issue 5): how long a robot of a kind takes from a pose to a place,
// from the planner's route and its time parameterisation (the same reference the coordinator would
// give the robot), cached by place so that re-solving the allocation every few seconds costs
// almost nothing after the first queries.
//
// Core module: deterministic for a given sequence of queries (OMPL's generator is process-global,
// planner::SeedOmpl), no threads, no clock.
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <tuple>
#include <utility>

#include "wardfleet/controller/geometry.hpp"
#include "wardfleet/fleet/robot.hpp"
#include "wardfleet/map/world_map.hpp"
#include "wardfleet/planner/planner.hpp"
#include "wardfleet/planner/trajectory.hpp"

namespace wardfleet::fleet {

class TravelTimes {
 public:
  /// The world map is referenced: it must outlive this. One planner per robot kind is built on
  /// first use (its roadmap is the expensive part).
  TravelTimes(const map::WorldMap& world, planner::PlannerSettings planner = {},
              planner::SpeedSettings speed = {});
  ~TravelTimes();
  TravelTimes(const TravelTimes&) = delete;
  TravelTimes& operator=(const TravelTimes&) = delete;

  /// s for a robot of `kind` from `from` to the place `place` (map::RequirePlace: an unknown place
  /// throws std::invalid_argument naming it); std::nullopt when the planner finds no route. A
  /// `from` within `snap_radius` of a place (position, and 0.5 rad of heading) is taken as that
  /// place, and the answer is cached for the pair of places; other poses are cached by their
  /// position rounded to snap_radius and heading rounded to 45 degrees (the first query of a cell
  /// plans from its exact pose). A place that the planner found no route to from
  /// `unreachable_after` different starts is unreachable for the kind: std::nullopt without
  /// planning again (a failed plan runs the planner's whole iteration budget, seconds for a bed).
  std::optional<double> Estimate(RobotKind kind, const controller::Pose2& from,
                                 const std::string& place);

  /// Queries answered from the cache, and queries that planned.
  int hits() const { return hits_; }
  int plans() const { return plans_; }

  /// m; 0.6.
  double snap_radius = 0.6;
  /// Starts that found no route to a place before it counts as unreachable for the kind; 2.
  int unreachable_after = 2;

 private:
  planner::RoutePlanner& PlannerFor(RobotKind kind);

  const map::WorldMap& world_;
  planner::PlannerSettings planner_settings_;
  planner::SpeedSettings speed_;
  std::map<RobotKind, std::unique_ptr<planner::RoutePlanner>> planners_;
  std::map<std::tuple<RobotKind, std::string, std::string>, std::optional<double>> cache_;
  /// Per kind and place, how many starts (each a cache key of its own) found no route to it.
  std::map<std::pair<RobotKind, std::string>, int> failed_starts_;
  int hits_ = 0;
  int plans_ = 0;
};

}  // namespace wardfleet::fleet
