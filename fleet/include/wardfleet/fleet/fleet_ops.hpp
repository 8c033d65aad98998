#pragma once
// What the traffic rules (traffic.hpp) and the deadlock resolution (deadlock.hpp) may read of the
// fleet and do to its robots: the robot lifecycle's facts and transitions, named. The job manager
// (JobManager) implements it and hands it to both parts; they change a robot's task only through
// these calls, so every transition stays the lifecycle's (docs/lifecycle.md, "States").
//
// Core module: deterministic, no clock (times are arguments).
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "wardfleet/controller/geometry.hpp"
#include "wardfleet/fleet/coordinator.hpp"
#include "wardfleet/fleet/event.hpp"
#include "wardfleet/fleet/managed_robot.hpp"
#include "wardfleet/fleet/task.hpp"
#include "wardfleet/fleet/time.hpp"
#include "wardfleet/map/clearance.hpp"
#include "wardfleet/map/facility.hpp"

namespace wardfleet::fleet {

class FleetOps {
 public:
  virtual ~FleetOps() = default;

  // What the parts read.
  virtual const map::Facility& facility() const = 0;
  /// The facility's walls and fixtures, exact: what a straight move or a wait pose keeps from.
  virtual const map::ExactClearance& solid() const = 0;
  /// Whether a route of the robot may end at `pose`: its footprint there keeps the planner's
  /// margin (planner::RoutePlanner::Valid).
  virtual bool CanStandAt(const std::string& id, const controller::Pose2& pose) const = 0;
  /// Every robot, in id order.
  virtual const std::map<std::string, ManagedRobot>& robots() const = 0;
  /// The coordinator's view of a robot (what it does: driving, turning, arrived).
  virtual std::optional<RobotView> View(const std::string& id) const = 0;
  /// The priority weight of an unfinished job (AllocationSettings::Weight, 0.5 more with a load
  /// aboard); std::nullopt for no job, an unknown one or a finished one.
  virtual std::optional<double> OpenJobWeight(const std::string& job_id) const = 0;
  /// Rank of the robot's request at `now` (lower goes first: its job's weight, then who asked
  /// first).
  virtual double Rank(const ManagedRobot& r, Time now) const = 0;
  /// The place the robot stands at (its centre within standing_at of the place's pose), if any.
  virtual const map::Place* StandingAt(const ManagedRobot& r) const = 0;
  /// The robot that takes `place` from r (going there, standing at it, or in its one-place room),
  /// or nullptr when it is free for r.
  virtual const ManagedRobot* PlaceTakenBy(const ManagedRobot& r,
                                           const std::string& place) const = 0;
  /// The pose the robot is sent to at `place` (the place's pose, or turned half round at a place
  /// that asks no heading of it).
  virtual controller::Pose2 GoalAt(const ManagedRobot& r, const std::string& place) const = 0;
  /// Whether another robot on the floor than `id` goes to `place` or stands within 1 m of it.
  virtual bool ClaimedByOthers(const std::string& id, const map::Place& place) const = 0;
  /// JobManager::HoldJobsUntilRecover is in force.
  virtual bool jobs_held() const = 0;

  // What the parts do: the lifecycle's transitions.
  /// A new leg to `place` (JobManager's SendRobot): Leg::kBackOff to a refuge keeps the errand it
  /// goes back to.
  virtual void Send(const std::string& id, Leg leg, const std::string& place, Time now) = 0;
  /// Done with what it did: home (or wherever its next errand is).
  virtual void Free(const std::string& id, Time now) = 0;
  /// Plans its leg again from where it is (a straight move: back to the leg it came from).
  virtual void Replan(const std::string& id, Time now) = 0;
  /// A straight move to `to` (a back-off by a StraightMove), waiting at its end for `for_id` to
  /// move 1 m from `for_pose` (nobody when empty), then back to its errand.
  virtual void MoveStraight(const std::string& id, const controller::Pose2& to,
                            const std::string& for_id, const controller::Pose2& for_pose,
                            Time now) = 0;
  /// An idle robot standing at its place steps aside by a straight move and goes back to it.
  virtual void StepAsideAndComeBack(const std::string& id, const controller::Pose2& to,
                                    const std::string& for_id, const controller::Pose2& for_pose,
                                    Time now) = 0;
  /// A jobless robot stuck at a parking or charging place stays there (task Standing at it).
  virtual void StayAt(const std::string& id, const std::string& place, Time now) = 0;
  /// Drives it to `goal` without a new leg (to a wait pose); `place` names the place the goal is
  /// (its approach is used), empty for none.
  virtual planner::Route Drive(const std::string& id, const controller::Pose2& goal,
                               const std::string& place) = 0;
  /// Drives it to `place` on the leg it has and leaves the traffic areas it stands in without
  /// asking (its way there passes none but those).
  virtual void DriveOut(const std::string& id, const std::string& place) = 0;
  /// Comes to a standstill where it is.
  virtual void Stop(const std::string& id) = 0;
  /// Takes `poses` as the route of its leg (JobManager's FollowRoute; empty: none yet).
  virtual void FollowRoute(const std::string& id, const std::vector<controller::Pose2>& poses,
                           Time now) = 0;
  /// It starts afresh where it stands: the progress watch counts from `now`.
  virtual void ProgressFrom(const std::string& id, Time now) = 0;
  /// Records an event.
  virtual void Event(Time now, const std::string& robot, const std::string& job,
                     EventWhat what) = 0;
};

}  // namespace wardfleet::fleet
