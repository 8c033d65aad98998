#pragma once
// Allocation of queued jobs to idle robots (issue 5): the capable robot for each job so that the
// priority-weighted completion time of all of them is least, never a job to a robot whose battery
// cannot finish it, never a capable robot left idle while a job it could do waits. docs/jobs.md,
// "Allocation", has the cost, the energy model and the tie-breaking.
//
// Solved as one rectangular assignment (map::SolveAssignment): a row per job, a column per robot
// and one "not now" column per job. AllocateGreedy is the baseline it is compared with: first come
// first served, each job to the nearest idle capable robot.
//
// Core module: pure functions; the time is an argument and travel times come from the caller (the
// planner) through a callback.

#include <functional>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "wardfleet/controller/geometry.hpp"
#include "wardfleet/fleet/job.hpp"
#include "wardfleet/fleet/robot.hpp"
#include "wardfleet/map/facility.hpp"

namespace wardfleet::fleet {

/// s for robot `robot_id` to drive from `from` to the place called `place`; std::nullopt when it
/// cannot get there. Called with the robot's pose (to the pickup) and with the pickup's pose (to
/// the drop-off). Must be finite and >= 0.
using TravelTimeFn = std::function<std::optional<double>(
    const std::string& robot_id, const controller::Pose2& from, const std::string& place)>;

/// What a job costs a robot's battery, as a fraction of a full charge (state of charge, 0 to 1).
/// Consumption = per_metre * distance + per_second * duration, where the distance is the travel
/// time times mean_speed and the duration is the travel time plus the dwell at the pickup and the
/// drop-off. A robot may take a job only when its charge after the job is at least `reserve`
/// (what it needs to reach a charger from anywhere on the floor).
struct EnergyModel {
  /// 1/m; 0.0004: 2.5 km on a full charge. [0, 1].
  double per_metre = 0.0004;
  /// 1/s; the drives' and electronics' standing load, 0.00002: 14 h standing. [0, 1].
  double per_second = 0.00002;
  /// [0, 1); 0.15.
  double reserve = 0.15;
  /// m/s; the mean speed of a planned route (its length over its duration), which turns a travel
  /// time into a distance. (0, 3]; 0.8.
  double mean_speed = 0.8;

  /// The fraction of a full charge used by `travel_time` s of driving and `dwell_time` s waiting.
  double Consumption(double travel_time, double dwell_time) const;
  /// Throws std::invalid_argument naming the field and value.
  void Validate() const;
};

struct AllocationSettings {
  /// The weight of a job's completion time by priority; > 0 each, routine <= urgent <= stat.
  double weight_routine = 1.0;
  double weight_urgent = 3.0;
  double weight_stat = 9.0;
  /// s; the expected wait at the pickup (aboard / loaded) and at the drop-off (handed over /
  /// unloaded), part of a job's completion time and its energy. >= 0.
  double pickup_dwell = 60.0;
  double dropoff_dwell = 60.0;
  /// s; a robot is not given a job whose earliest start is more than this after the robot could be
  /// at its pickup (it would stand waiting). >= 0.
  double max_early_wait = 120.0;
  EnergyModel energy;

  double Weight(Priority priority) const;
  /// Throws std::invalid_argument naming the field and value.
  void Validate() const;
};

/// A robot that may be given a job now.
struct IdleRobot {
  std::string id;
  RobotKind kind = RobotKind::kBed;
  controller::Pose2 pose;
  double state_of_charge = 1.0;  ///< [0, 1]
};

/// What one robot doing one job would take, from `now`.
struct JobEstimate {
  double to_pickup = 0.0;          ///< s, travel from the robot's pose to the pickup
  double wait_for_start = 0.0;     ///< s at the pickup before the job's earliest start
  double pickup_to_dropoff = 0.0;  ///< s, travel
  Time completion;                 ///< delivered and handed over
  double energy = 0.0;             ///< fraction of a full charge
};

/// Why a robot cannot take a job now (or why a job was left queued).
enum class Unfit {
  kNone,         ///< fit
  kWrongKind,    ///< beds carry patients, carts material
  kUnreachable,  ///< the travel time callback says it cannot get to the pickup or drop-off
  kBattery,      ///< its charge after the job would be below the reserve
  kNotYet,       ///< the job's earliest start is too far ahead (max_early_wait)
  kRobotsTaken,  ///< a fit robot exists, but every one took another job
};
/// "fit", "wrong_kind", "unreachable", "battery", "not_yet", "robots_taken".
const char* ToString(Unfit reason);

struct Fitness {
  Unfit unfit = Unfit::kNone;
  JobEstimate estimate;  ///< meaningful when unfit is kNone, kBattery or kNotYet
};
/// Whether `robot` can do `job` from `now`, checked in this order: its kind, both legs reachable,
/// its charge, the job's earliest start; and the estimate. Throws std::invalid_argument for an
/// unknown place (map::RequirePlace) or a travel time that is negative or not finite (naming the
/// robot and the place).
Fitness Assess(Time now, const Job& job, const IdleRobot& robot, const map::Facility& facility,
               const TravelTimeFn& travel, const AllocationSettings& settings = {});

struct Assignment {
  std::string job_id;
  std::string robot_id;
  JobEstimate estimate;
};

struct Deferral {
  std::string job_id;
  /// The nearest-to-fit reason over all robots (docs/jobs.md); kWrongKind also when no robot of
  /// the job's kind is idle.
  Unfit reason = Unfit::kRobotsTaken;
};

struct AllocationResult {
  std::vector<Assignment> assignments;  ///< in the jobs' canonical order (below)
  std::vector<Deferral> deferred;       ///< jobs left queued, in the same order
  /// sum over assignments of Weight(priority) * (completion - now): what the optimum minimises
  /// (with deferred_cost for each deferred job). s.
  double weighted_completion = 0.0;
  /// s; the completion time counted for a job left queued (twice the largest fit completion time
  /// from now, plus 1 s): larger than any fit pair's, so that leaving a fit robot idle never pays.
  double deferred_completion = 0.0;
  /// sum of Weight(priority) * deferred_completion over the deferred jobs whose reason is
  /// kRobotsTaken (the others could not be given to any robot).
  double deferred_cost = 0.0;
};

/// Allocates the queued `jobs` to the idle `robots` at time `now` with the least
/// weighted_completion + deferred_cost (the priority-weighted completion times), with every pair
/// fit (Assess). Jobs are considered in canonical order (priority stat first, then submission
/// time, then id) and robots in id order, whatever the order they are given in. Ties: among
/// allocations equal to 1 ms of weighted completion time, the one with the least sum over assigned
/// jobs of (the robot's rank in id order) x (number of jobs - the job's rank) is chosen, so that
/// earlier jobs get robots earlier in id order.
/// Throws std::invalid_argument for a job that is not queued, repeated job or robot ids, a state
/// of charge outside [0, 1], invalid settings, and what Assess throws.
AllocationResult Allocate(Time now, std::span<const Job> jobs, std::span<const IdleRobot> robots,
                          const map::Facility& facility, const TravelTimeFn& travel,
                          const AllocationSettings& settings = {});

/// The baseline: jobs in submission order (submission time, then id), each to the fit idle robot
/// that reaches its pickup soonest (ties: smaller id). The same checks and result fields.
AllocationResult AllocateGreedy(Time now, std::span<const Job> jobs,
                                std::span<const IdleRobot> robots, const map::Facility& facility,
                                const TravelTimeFn& travel,
                                const AllocationSettings& settings = {});

}  // namespace wardfleet::fleet
