#include "wardfleet/fleet/travel_times.hpp"

#include <cmath>
#include <cstdio>
#include <numbers>

#include "wardfleet/map/facility.hpp"

namespace wardfleet::fleet {

TravelTimes::TravelTimes(const map::WorldMap& world, planner::PlannerSettings planner,
                         planner::SpeedSettings speed)
    : world_(world), planner_settings_(std::move(planner)), speed_(speed) {
  planner_settings_.Validate();
}

TravelTimes::~TravelTimes() = default;

planner::RoutePlanner& TravelTimes::PlannerFor(RobotKind kind) {
  std::unique_ptr<planner::RoutePlanner>& p = planners_[kind];
  if (!p) {
    const planner::Footprint fp = RobotModel::Of(kind).footprint();
    p = std::make_unique<planner::RoutePlanner>(world_.grid(), fp, planner_settings_,
                                                planner::KeyPoses(world_.facility(), fp));
  }
  return *p;
}

std::optional<double> TravelTimes::Estimate(RobotKind kind, const controller::Pose2& from,
                                            const std::string& place) {
  const map::Place& to = map::RequirePlace(world_.facility(), place);
  // The place the robot stands at, if any: then the pair is cached.
  const map::Place* at = nullptr;
  for (const map::Place& p : world_.facility().places) {
    const double heading_error =
        std::abs(std::remainder(p.pose.heading - from.heading, 2.0 * std::numbers::pi));
    if (std::hypot(p.pose.x - from.x, p.pose.y - from.y) <= snap_radius && heading_error <= 0.5) {
      at = &p;
      break;
    }
  }
  if (at != nullptr && at->name == place) return 0.0;
  // Elsewhere (a robot between places): the pose rounded to a cell of snap_radius and an eighth of
  // a turn. Allocation re-solves every few seconds; planning each time from every idle robot's
  // exact pose would cost more than the whole cycle, and the estimate is within a few seconds.
  std::string from_key;
  if (at != nullptr) {
    from_key = at->name;
  } else {
    char buf[64];
    std::snprintf(buf, sizeof buf, "@%ld,%ld,%ld", std::lround(from.x / snap_radius),
                  std::lround(from.y / snap_radius),
                  std::lround(std::remainder(from.heading, 2.0 * std::numbers::pi) /
                              (std::numbers::pi / 4.0)) % 8);
    from_key = buf;
  }
  std::tuple<RobotKind, std::string, std::string> key{kind, from_key, place};
  if (auto it = cache_.find(key); it != cache_.end()) {
    ++hits_;
    return it->second;
  }
  // Unreachable for the kind: a bed's plan into room_11 of the generated ring floor 2 timed out
  // after 4.5 s from every start (its door, at x 11.233, is 1.6 m wide, but the grid's cells
  // narrow it: docs/floor-plans.md), and every re-solve with a bed between places planned it again
  // (the run took more than 15 minutes of wall time).
  int& failed = failed_starts_[{kind, place}];
  if (failed >= unreachable_after) {
    ++hits_;
    cache_[key] = std::nullopt;
    return std::nullopt;
  }
  ++plans_;
  const RobotModel model = RobotModel::Of(kind);
  const planner::Route route = PlannerFor(kind).Plan(at ? at->pose : from, to.pose);
  std::optional<double> seconds;
  if (route.ok()) {
    seconds = planner::TimeParameterise(route.poses, model.geometry, speed_,
                                        planner::FacilitySpeedLimit(world_.facility(), speed_))
                  .duration();
  }
  // (A start the footprint does not fit says nothing of the place.)
  if (!route.ok() && route.status != planner::RouteStatus::kInvalidStart) ++failed;
  cache_[key] = seconds;
  return seconds;
}

}  // namespace wardfleet::fleet
