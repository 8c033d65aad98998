#pragma once
// The robot lifecycle that carries out jobs (issue 5): it accepts requests into the store, gives
// queued jobs to robots (fleet::Allocate, re-solved whenever jobs or robots change), sends each
// robot through its job's legs with the coordinator (to the pickup, wait for "aboard"/"loaded",
// to the drop-off, wait for "handed over"/"unloaded", back to its home), sends robots low on
// battery to a charger, takes jobs back from robots that go offline or fail (or raises an alarm
// when a patient is aboard), pauses and resumes robots, stops the fleet or a zone, and detects
// robots that have stopped making progress (deadlock) and resolves it. docs/jobs.md, "The robot
// lifecycle".
//
// Every change of a job is applied to the store first (JobStore::Apply commits before it
// returns) and only then acted on, so that a server restarted at any moment resumes from the
// store (Recover) and nothing acknowledged is lost.
//
// The job manager is split by concern: this class is the lifecycle (robots, jobs and their legs,
// staff actions, allocation, charging, the cycle); the traffic rules (traffic.hpp: today the
// narrow sections' reservations) and the deadlock resolution (deadlock.hpp: today the pair-by-pair
// one) sit behind one interface each, and act on robots only through the lifecycle's transitions
// (FleetOps, which this class implements).
//
// Core module: deterministic, no threads and no clock of its own; time comes in as an argument.
// Call Update once per cycle, before Coordinator::BeginCycle.
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <ranges>
#include <set>
#include <span>
#include <string>
#include <vector>

#include "wardfleet/fleet/allocation.hpp"
#include "wardfleet/fleet/coordinator.hpp"
#include "wardfleet/fleet/deadlock.hpp"
#include "wardfleet/fleet/event.hpp"
#include "wardfleet/fleet/fleet_ops.hpp"
#include "wardfleet/fleet/job.hpp"
#include "wardfleet/fleet/job_store.hpp"
#include "wardfleet/fleet/managed_robot.hpp"
#include "wardfleet/fleet/robot.hpp"
#include "wardfleet/fleet/sections.hpp"
#include "wardfleet/fleet/time.hpp"
#include "wardfleet/fleet/traffic.hpp"
#include "wardfleet/map/clearance.hpp"
#include "wardfleet/map/facility.hpp"

namespace wardfleet::fleet {

struct JobManagerSettings {
  AllocationSettings allocation;
  /// The baseline (AllocateGreedy: first come first served, nearest idle robot) instead of the
  /// assignment (Allocate), for comparisons.
  bool greedy = false;
  /// s between allocation re-solves while jobs wait (they are also re-solved at once whenever a
  /// job is submitted or a robot becomes free). > 0.
  double allocation_period = 5.0;
  /// State of charge below which an idle robot goes to a charger, and at which it leaves it.
  /// 0 <= charge_threshold < charge_target <= 1.
  double charge_threshold = 0.3;
  double charge_target = 0.9;
  /// s without a report after which a robot is offline. > 0.
  double offline_timeout = 2.0;
  /// m: a robot whose centre is this close to a place's pose stands at it. > 0.
  double standing_at = 1.0;
  /// The limits a bed drives with while a patient is aboard (to the drop-off, and back to the bay
  /// after a cancel): lower speed, acceleration and steering rate than empty
  /// (Coordinator::SetDriveLimits; defaults 0.6 m/s, 0.2 m/s^2, 0.35 rad/s). std::nullopt: none.
  std::optional<DriveLimits> comfort = DriveLimits{};
  /// Which end of a bed leads while a patient is aboard (RouteEnds::lead): Lead::kFront head
  /// first, Lead::kRear feet first, Lead::kEither the quicker route's (docs/fleet.md, "Either end
  /// leading"). With CoordinatorSettings::either_end_leads off the front leads.
  Lead patient_lead = Lead::kEither;
  /// Narrow sections (sections.hpp): reserved for robots that can share them; false: robots are
  /// sent without reservations (the MPC and the traffic rules alone).
  bool reserve_sections = true;
  SectionSettings sections;
  SectionUseSettings section_use;
  DeadlockSettings deadlock;
  /// Throws std::invalid_argument naming the field and value (of this struct or of the nested
  /// ones).
  void Validate() const;
};

class JobManager : private FleetOps {
 public:
  /// facility, coordinator, store and travel are referenced and must outlive the manager.
  /// `store` nullptr: no jobs (Submit refuses every request); robots are only sent by GoTo.
  JobManager(const map::Facility& facility, Coordinator& coordinator, JobStore* store,
             TravelTimeFn travel, JobManagerSettings settings = {});

  /// Adds a robot that takes jobs and parks at `home` (a place). Adds it to the coordinator too.
  /// Throws std::invalid_argument for a repeated id or an unknown place, and without a store.
  void AddRobot(const std::string& id, const RobotModel& model, const std::string& home);
  /// Adds a robot that takes no jobs: it has no home and goes only where GoTo sends it (`serve
  /// --goal`, the tour). Every other part of the lifecycle is the same as for a job robot: the
  /// narrow sections' reservations, the progress watch and deadlock resolution, pause, offline.
  /// Throws std::invalid_argument for a repeated id.
  void AddGoToRobot(const std::string& id, const RobotModel& model);

  /// Sends a robot to `place` (Leg::kGoTo): it drives there and stays (mode idle, leg none) until
  /// sent on. A robot offline, in error, paused or that has not reported yet keeps the order and
  /// goes when it is back, resumed, or first reports. Throws std::invalid_argument for an unknown
  /// robot or place, and for a robot doing a job (cancel the job first).
  void GoTo(const std::string& robot_id, const std::string& place, Time now);

  /// Until Recover, the robots that take jobs are held where they stand: not sent home, charged
  /// or given a job (the server waits for the robots of the store's unfinished jobs before it
  /// resumes them). Robots added by AddGoToRobot are not held.
  void HoldJobsUntilRecover() { jobs_held_ = true; }
  bool jobs_held() const override { return jobs_held_; }

  /// After a restart: every unfinished job of the store is taken up again at time `now`. A job
  /// with nothing aboard whose robot is not (yet) reporting goes back to the queue; a job whose
  /// robot is known continues with that robot from where it stands (to its pickup, or waiting
  /// there; to the drop-off, or waiting there). Ends HoldJobsUntilRecover: a held robot with no
  /// job that reported away from its home goes home. Returns the number of jobs resumed (0
  /// without a store).
  int Recover(Time now);

  /// Validates (ValidateRequest against the fleet's kinds), stores (JobStore::Submit: committed
  /// before it returns) and queues a request. Throws std::invalid_argument for a bad request (the
  /// message names what is wrong) and JobStoreError when the store cannot be written.
  JobStore::SubmitResult Submit(const JobRequest& request, Time now);

  /// Cancels a job (docs/jobs.md, "Cancel"). Throws std::invalid_argument for an unknown or
  /// finished job.
  Job Cancel(const std::string& job_id, const Actor& actor, Time now);

  /// Confirms the step the job waits on: aboard / loaded at the pickup, handed over / unloaded at
  /// the drop-off; for a cancelled job whose load went back, that it was taken off. Returns the
  /// job after the change. Throws std::invalid_argument naming the job and its state when it is
  /// not waiting for a confirmation.
  Job Confirm(const std::string& job_id, const Actor& actor, Time now);

  /// Pauses a robot where it is (it comes to a standstill) and resumes it. Throws
  /// std::invalid_argument for an unknown robot.
  void Pause(const std::string& robot_id, Time now);
  void Resume(const std::string& robot_id, Time now);
  /// Emergency stop of every robot (zone empty) or of those inside the room or zone `zone`;
  /// ReleaseEmergency resumes the robots it paused. Returns the robots stopped / released.
  std::vector<std::string> EmergencyStop(const std::string& zone, Time now);
  std::vector<std::string> ReleaseEmergency(Time now);
  /// Staff have moved a robot that is offline or in error off the floor (pushed the bed into an
  /// alcove, wheeled the cart out): from now on the others may drive where it stood
  /// (docs/lifecycle.md, "A robot dead in the way"). A repeat does nothing. Throws
  /// std::invalid_argument for an unknown robot, or one that is neither offline nor in error.
  void Removed(const std::string& robot_id, const Actor& actor, Time now);

  /// One cycle at time `now`, before the coordinator's: reads the reports (robots without one for
  /// offline_timeout go offline), notices arrivals, moves jobs on, allocates, charges, watches
  /// progress. An idle robot whose first report puts it away from its home is sent home. Reports
  /// of unknown robots are ignored (listed by unknown_reports()).
  void Update(Time now, std::span<const RobotReport> reports);

  const std::map<std::string, ManagedRobot>& robots() const override { return robots_; }
  const ManagedRobot& Robot(const std::string& id) const;
  /// Every job this manager has seen, finished or not, as in the store.
  const std::map<std::string, Job>& jobs() const { return jobs_; }
  /// The job called `id`: this manager's, else the store's (finished before it started); an
  /// empty id or an unknown one: std::nullopt. Throws JobStoreError when the store cannot be read.
  std::optional<Job> FindJob(const std::string& id) const;
  const std::vector<std::string>& unknown_reports() const { return unknown_reports_; }
  /// Events since the last call.
  std::vector<FleetEvent> TakeEvents();
  /// Deadlocks detected (cycles of robots waiting for each other, or a stuck robot waiting for
  /// one that does not move) and resolved so far.
  int deadlocks_resolved() const { return deadlock_->resolved(); }
  const JobManagerSettings& settings() const { return s_; }
  /// The place the robot stands at (its centre within 1 m of the place's pose), if any.
  const map::Place* StandingAt(const ManagedRobot& r) const override;
  /// The traffic rules robots drive by (traffic.hpp), and their reservations.
  const Traffic& traffic() const { return *traffic_; }
  const SectionReservations& reservations() const { return traffic_->reservations(); }
  /// The robots on the floor (ManagedRobot::on_floor) but `id`, in id order: the one view every
  /// "who else is there" question of the lifecycle, the sections and the deadlock resolution asks.
  auto OthersOnFloor(const std::string& id) const { return OthersOnFloorOf(robots_, id); }

 private:
  Job& Apply(const std::string& job_id, JobState to, double now, const std::string& cause,
             const Actor& actor, const std::string& robot_id = {});
  /// The transition to a new leg: the robot's task becomes `leg` to `place` (Going; a back-off
  /// keeps the errand it goes back to, or takes the current one), and it is sent, or waits for
  /// the place when another robot takes it, or arrives next when it is there already. `place` by
  /// value: it may be the robot's own destination.
  void SendRobot(ManagedRobot& r, Leg leg, std::string place, double now);
  void Free(ManagedRobot& r, double now);
  void TakeBack(ManagedRobot& r, const std::string& why, double now);
  /// A robot just gone offline or into error: when it stands in the others' way (not at a parking
  /// place or a charger), an alarm asks staff to move it off the floor.
  void AlarmIfInTheWay(ManagedRobot& r, const std::string& what, double now);
  /// A robot that reports again (online, or its fault cleared): no longer in anyone's way
  /// (no stranded_since), on the floor again unless `on_floor` is false (it still reports a fault),
  /// idle and sent home.
  void BackInTheFleet(ManagedRobot& r, bool on_floor, double now);
  /// The transition to another mode (the mode's state without data; Pause fills its own).
  void SetMode(ManagedRobot& r, RobotMode mode, double now);
  void OnArrival(ManagedRobot& r, double now);
  void AllocateJobs(double now);
  void AddManaged(const std::string& id, const RobotModel& model, const std::string& home);
  /// The job store, or std::invalid_argument saying there is none.
  JobStore& Store() const;
  void Event(double now, const std::string& robot, const std::string& job, EventWhat what,
             bool alarm = false);
  std::optional<std::string> FreeCharger(const ManagedRobot& r) const;
  ManagedRobot& Find(const std::string& id);
  auto OthersOnFloor(const std::string& id) { return OthersOnFloorOf(robots_, id); }
  /// A job's priority weight (AllocationSettings::Weight), 0.5 more with a load aboard.
  double Weight(const Job& job) const;
  double Rank(const ManagedRobot& r, double now) const;
  /// The straight moves at the ends of a route to `place` (empty: to a pose that is no place) for
  /// the robot where it stands: out to the approach of the place it stands in (a robot between a
  /// place with an approach and that approach), in from the approach of `place` (map::Place).
  RouteEnds EndsFor(const ManagedRobot& r, const std::string& place) const;
  /// Whether place `p` asks no heading of the robot (a parking place, a robot that drives the same
  /// either way round).
  bool AnyHeading(const ManagedRobot& r, const map::Place& p) const;
  /// The pose the robot is sent to at `p`: its pose, turned half round where it asks no heading
  /// and the robot comes (or, near, faces) the other way.
  controller::Pose2 GoalAt(const ManagedRobot& r, const map::Place& p) const;
  /// coordinator_.SendTo with EndsFor.
  planner::Route Drive(ManagedRobot& r, const controller::Pose2& goal, const std::string& place);
  /// Takes `poses` (empty: none) as the robot's route for its leg: its progress from the start,
  /// and the traffic rules follow it (Traffic::Follow; none: it holds still, Traffic::Drop).
  void FollowRoute(ManagedRobot& r, const std::vector<controller::Pose2>& poses, double now);
  /// Forgets the robot's route, and the traffic rules drop it (Traffic::Drop); with
  /// `keep_inside`, a granted area it stands in is kept (it holds still there).
  void DropRoute(ManagedRobot& r, bool keep_inside = false);
  /// Plans the robot's leg again from where it is; a robot in a straight move (no place to go to)
  /// resumes the leg it made the move from.
  void Replan(ManagedRobot& r, double now);
  /// Whether the robot is in the room of `place` and that room holds no other place (a patient
  /// room with its one bay): a robot sent there would meet it in the room or its door.
  bool InRoomOf(const ManagedRobot& r, const std::string& place) const;
  /// Projects the robot's pose onto its route, forward from its last progress.
  void TrackProgress(ManagedRobot& r);
  /// The cycle's traffic and deadlock part (traffic.hpp has the order): where robots stand, each
  /// robot's route (one the coordinator planned on its own taken up) and progress, what it gives
  /// up and asks for, the grants, the waits broken, and the robots granted sent on.
  void WatchTraffic(double now);
  void SetComfort(ManagedRobot& r, bool on);
  /// The straight move of a back-off: a back_off leg to `to` (a dock move), waiting at its end
  /// for robot `for_id` to move 1 m from `for_pose` (none when empty), then resuming its leg.
  void MoveStraight(ManagedRobot& r, const controller::Pose2& to, const std::string& for_id,
                    const controller::Pose2& for_pose, double now);

  // FleetOps: what the traffic rules and the deadlock resolution read and do.
  const map::Facility& facility() const override { return facility_; }
  const map::ExactClearance& solid() const override { return solid_; }
  bool CanStandAt(const std::string& id, const controller::Pose2& pose) const override {
    return coordinator_.CanStandAt(id, pose);
  }
  std::optional<RobotView> View(const std::string& id) const override;
  controller::Pose2 GoalAt(const ManagedRobot& r, const std::string& place) const override;
  std::optional<double> OpenJobWeight(const std::string& job_id) const override;
  double Rank(const ManagedRobot& r, Time now) const override { return Rank(r, Seconds(now)); }
  const ManagedRobot* PlaceTakenBy(const ManagedRobot& r, const std::string& place) const override;
  bool ClaimedByOthers(const std::string& id, const map::Place& place) const override;
  void Send(const std::string& id, Leg leg, const std::string& place, Time now) override;
  void Free(const std::string& id, Time now) override;
  void Replan(const std::string& id, Time now) override;
  void MoveStraight(const std::string& id, const controller::Pose2& to, const std::string& for_id,
                    const controller::Pose2& for_pose, Time now) override;
  void StepAsideAndComeBack(const std::string& id, const controller::Pose2& to,
                            const std::string& for_id, const controller::Pose2& for_pose,
                            Time now) override;
  void StayAt(const std::string& id, const std::string& place, Time now) override;
  planner::Route Drive(const std::string& id, const controller::Pose2& goal,
                       const std::string& place) override;
  void DriveOut(const std::string& id, const std::string& place) override;
  void Stop(const std::string& id) override;
  void FollowRoute(const std::string& id, const std::vector<controller::Pose2>& poses,
                   Time now) override;
  void ProgressFrom(const std::string& id, Time now) override;
  void Event(Time now, const std::string& robot, const std::string& job, EventWhat what) override;

  const map::Facility& facility_;
  map::ExactClearance solid_;  ///< the facility's walls and fixtures, for straight moves and waits
  Coordinator& coordinator_;
  JobStore* store_;  ///< nullptr: no jobs
  TravelTimeFn travel_;
  JobManagerSettings s_;
  std::map<std::string, ManagedRobot> robots_;
  std::map<std::string, Job> jobs_;
  std::set<std::string> open_;  ///< ids of unfinished jobs
  std::unique_ptr<Traffic> traffic_;
  std::unique_ptr<DeadlockResolution> deadlock_;
  std::vector<std::string> unknown_reports_;
  std::vector<FleetEvent> events_;
  double first_update_ = -1.0;
  bool allocation_due_ = true;
  bool jobs_held_ = false;  ///< HoldJobsUntilRecover, until Recover
  double last_allocation_ = -1e300;
};

}  // namespace wardfleet::fleet
