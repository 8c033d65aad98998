#pragma once
// Deadlock resolution (issue 16: one interface, so that the floor-plan issue can replace what is
// behind it): how the fleet tells that robots are stuck or wait for each other, and what it does
// about it (docs/lifecycle.md, "Deadlocks").
//
// Today's resolution is PairwiseResolution (MakePairwiseResolution): a progress watch per robot,
// a wait-for edge from a stuck robot to the robot in its way, decided pair by pair (who backs
// off, who makes way by a straight move, who goes first), and cycles of robots waiting for
// sections or places broken by letting the one whose job weighs most go first.
//
// The fleet step calls ResolveWaits after the traffic's Grant and WatchProgress last
// (traffic.hpp has the order).
//
// Core module: deterministic, no clock (times are arguments).
#include <memory>
#include <string>
#include <vector>

#include "wardfleet/fleet/fleet_ops.hpp"
#include "wardfleet/fleet/managed_robot.hpp"
#include "wardfleet/fleet/task.hpp"
#include "wardfleet/fleet/time.hpp"
#include "wardfleet/fleet/traffic.hpp"

namespace wardfleet::fleet {

class DeadlockResolution {
 public:
  virtual ~DeadlockResolution() = default;

  // The lifecycle's calls.
  /// A robot joins the fleet (where it is until it reports: r.pose).
  virtual void Add(const ManagedRobot& r) = 0;
  /// r is sent on `leg` (before its task changes): its progress counts from here.
  virtual void NewLeg(const ManagedRobot& r, Leg leg, Time now) = 0;
  /// r starts afresh where it stands (granted and sent on, waiting at the end of a straight
  /// move): its progress counts from here.
  virtual void ProgressFrom(const ManagedRobot& r, Time now) = 0;
  /// Once per cycle, after the traffic's Grant: robots that wait for each other (a cycle of waits
  /// for areas or places) or for a robot standing idle in the way.
  virtual void ResolveWaits(Time now) = 0;
  /// Once per cycle, last: robots driving a leg that make no progress.
  virtual void WatchProgress(Time now) = 0;
  /// Deadlocks detected and resolved so far.
  virtual int resolved() const = 0;
};

/// How PairwiseResolution tells that robots are stuck and resolves it (docs/lifecycle.md,
/// "Deadlocks"): the progress watch, who a stuck robot waits for, and the straight moves that make
/// way (shunts and sidesteps) or get a robot out of a squeeze (back-outs). Every length is in m,
/// every time in s. The defaults are the values the 20-seed runs of docs/fleet.md were made with.
struct DeadlockSettings {
  /// A driving robot that has not moved `stuck_distance` for `stuck_time` is stuck: the
  /// wait-for graph decides which robot of a deadlock backs off. > 0 each.
  double stuck_time = 20.0;
  double stuck_distance = 0.3;
  /// rad; a robot whose heading changed this much since its last progress has made progress (for
  /// 2 stuck_time, no longer). > 0.
  double stuck_turn = 0.3;
  /// A robot within this of a stuck robot's route ahead is what it waits for. > 0.
  double wait_for_range = 4.0;
  /// Along a stuck robot's route, and from the footprint swept along it: a robot there is what it
  /// waits for (when none is within wait_for_range of its route ahead). > 0 each.
  double blocker_lookahead = 4.0;
  double blocker_clearance = 0.2;
  /// A robot that made way by a straight move waits this long at its end for the other to move
  /// on. > 0.
  double shunt_wait = 15.0;
  /// The lengths of the straight moves along the robot's axis that are tried (shortest first).
  /// Positive, ascending, not empty.
  std::vector<double> shunt_lengths{1.0, 1.5, 2.0, 2.5, 3.0};
  /// Sideways first, by one of these (the dock's sideways leg). Positive, ascending, not empty.
  std::vector<double> sidestep_lengths{0.3, 0.5, 0.7, 0.9, 1.2};
  /// A move that makes way keeps shunt_sweep_clearance from the other's next shunt_sweep of
  /// route. Above the coordinator's robot_clearance (0.2 m), which the other's MPC keeps from it:
  /// a cart that made way by 0.15 m in soiled utility stood where the cart coming in still could
  /// not pass (one-lane main corridor, seed 12). > 0 each.
  double shunt_sweep = 6.0;
  double shunt_sweep_clearance = 0.35;
  /// What a shunt keeps from the walls on the way, from the other robots at its end, and from its
  /// own swept path (above the coordinator's dock_clearance, 0.15 m). > 0 each.
  double shunt_wall_clearance = 0.1;
  double shunt_robot_clearance = 0.3;
  double shunt_path_clearance = 0.2;
  /// How much farther from the other robot a shunt must end. > 0.
  double shunt_gain = 0.8;
  /// A robot stuck with no robot near backs out of the squeeze when it stands closer than
  /// back_out_near_wall to a wall, by one of back_out_lengths (positive, ascending, not empty),
  /// ending back_out_gain farther from the walls. > 0 each.
  double back_out_near_wall = 0.15;
  std::vector<double> back_out_lengths{0.5, 0.8, 1.2};
  double back_out_gain = 0.05;
  /// Throws std::invalid_argument naming the field and value.
  void Validate() const;
};

/// The pair-by-pair resolution with its progress watch. `ops` and `traffic` are referenced and
/// must outlive it; `settings` are validated by the caller.
std::unique_ptr<DeadlockResolution> MakePairwiseResolution(FleetOps& ops, Traffic& traffic,
                                                           const DeadlockSettings& settings);

}  // namespace wardfleet::fleet
