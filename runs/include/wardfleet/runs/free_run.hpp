#pragma once
// Free-run times (issue 17, "Measure where the time goes"): the legs of a run's jobs driven again
// by the same robot model, lifecycle and controller alone on the floor, in-process. A job's driving
// time in the fleet, set against its free run, is what the other robots cost it
// (traffic_delay_ratio); the free run set against its planned routes' durations is the
// controller's tracking (docs/sim.md, "Where the time goes").
#include <map>
#include <span>
#include <string>

#include "wardfleet/controller/geometry.hpp"
#include "wardfleet/fleet/fleet.hpp"
#include "wardfleet/fleet/job.hpp"
#include "wardfleet/map/facility.hpp"
#include "wardfleet/map/world_map.hpp"

namespace wardfleet::runs {

/// A job to drive again alone.
struct FreeRunJob {
  fleet::JobRequest request;                       ///< as the job was requested
  fleet::RobotKind kind = fleet::RobotKind::kBed;  ///< of the robot that did it
  controller::Pose2 set_off;                       ///< where that robot set off for the pickup
};

struct FreeRunTime {
  double driving = 0.0;  ///< s in to_pickup and to_dropoff, alone
  double route = 0.0;    ///< s, the durations of the two legs' routes as first planned
};

/// Each job's two legs alone: a fleet of one robot of the job's kind, standing at set_off at a
/// standstill until it sets off, whose staff confirm each step at once. The fleet settings are
/// the run's (the same lifecycle, drive limits, docking and controller), the plant the same RK4
/// model. One fleet per robot kind serves all its jobs in turn (the planner's roadmap is built
/// once). Deterministic for its input. A job whose legs do not end within `cap` s alone has no
/// entry.
std::map<std::string, FreeRunTime> FreeRuns(const map::Facility& facility,
                                            const map::WorldMap& world,
                                            const fleet::FleetSettings& settings,
                                            std::span<const FreeRunJob> jobs, double cap = 1200.0);

}  // namespace wardfleet::runs
