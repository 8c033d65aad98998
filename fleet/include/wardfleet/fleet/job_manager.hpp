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
// Core module: deterministic, no threads and no clock of its own; time comes in as an argument.
// Call Update once per cycle, before Coordinator::BeginCycle.
#include <functional>
#include <map>
#include <optional>
#include <ranges>
#include <set>
#include <span>
#include <string>
#include <vector>

#include "wardfleet/fleet/allocation.hpp"
#include "wardfleet/fleet/coordinator.hpp"
#include "wardfleet/fleet/event.hpp"
#include "wardfleet/fleet/job.hpp"
#include "wardfleet/fleet/job_store.hpp"
#include "wardfleet/fleet/robot.hpp"
#include "wardfleet/fleet/sections.hpp"
#include "wardfleet/fleet/time.hpp"
#include "wardfleet/map/clearance.hpp"
#include "wardfleet/map/facility.hpp"

namespace wardfleet::fleet {

/// How the job manager tells that robots are stuck and resolves it (docs/lifecycle.md,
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

/// How a robot uses the narrow sections' reservations (sections.hpp has the reservations
/// themselves; docs/lifecycle.md, "Narrow sections"): when it asks for the next chain and where it
/// waits when it is refused. Lengths in m.
struct SectionUseSettings {
  /// Along its route: a robot asks for the next chain of narrow sections (SectionChain) when it is
  /// this close to the chain's entry (at once when it is inside one of them). It must leave room
  /// to stop at the wait pose, half the robot's length plus 0.6 m before the entry: AddRobot
  /// refuses a robot longer than 2 * (lookahead - 0.6 m - 1 m). > 0.
  double lookahead = 8.0;
  /// A robot waiting for a chain keeps its footprint this far from the chain's sections, and a
  /// corridor section counts mouth_depth longer at each end: a robot leaving it turns there. A cart
  /// waiting at the corner of the cross corridor's mouth (its centre 0.4 m outside) stood in the
  /// way of the cart it waited for, which had to turn out past it (30 jobs, seed 1). > 0 each.
  double wait_clearance = 0.1;
  double mouth_depth = 1.5;
  /// A wait pose keeps wait_sweep_clearance from the swept path of the routes of the robots it
  /// waits for and of those within wait_sweep_range that pass by (of either, the part within that
  /// range) and from the robots standing there, on its route or beside it by one of wait_offsets
  /// (to its left; each in [-10, 10] m, not empty). The two lengths > 0.
  double wait_sweep_clearance = 0.3;
  double wait_sweep_range = 15.0;
  std::vector<double> wait_offsets{0.0, -0.3, 0.3, -0.6, 0.6, -0.9, 0.9, -1.05, 1.05};
  /// A waiting robot in the way picks another wait pose only when it keeps this much farther from
  /// the others' way. > 0.
  double wait_repick_gain = 0.1;
  /// A robot stands in a door (SectionReservations::SetOccupied) when its footprint reaches this
  /// close to the door's wall line within the opening. > 0.
  double opening_depth = 0.3;
  /// Throws std::invalid_argument naming the field and value.
  void Validate() const;
};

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
  /// m and rad: a robot sent to a place this close to its pose (and heading) is there already
  /// (it arrives with no route). > 0 each.
  double already_there = 0.1;
  double already_there_turn = 0.1;
  /// m: a robot whose centre is this close to a place's pose stands at it. > 0.
  double standing_at = 1.0;
  /// The limits a bed drives with while a patient is aboard (to the drop-off, and back to the bay
  /// after a cancel): lower speed, acceleration and steering rate than empty
  /// (Coordinator::SetDriveLimits; defaults 0.6 m/s, 0.2 m/s^2, 0.35 rad/s). std::nullopt: none.
  std::optional<DriveLimits> comfort = DriveLimits{};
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

/// What a robot tells the fleet each cycle (the server: its odometry, localised; the
/// simulation: its true state).
struct RobotReport {
  std::string id;
  controller::Pose2 pose;
  double speed = 0.0;            ///< m/s, the larger wheel speed magnitude
  double state_of_charge = 1.0;  ///< [0, 1]
  bool fault = false;            ///< the robot reports an error
};

/// A robot as the job manager knows it.
struct ManagedRobot {
  std::string id;
  RobotKind kind = RobotKind::kBed;
  double length = 0.0;  ///< m
  double width = 0.0;   ///< m
  /// Its parking place; empty for a robot that takes no jobs (JobManager::AddGoToRobot), which
  /// has none and stays where it was last sent.
  std::string home;
  /// Its mode and its task (task.hpp): each one explicit state. Read them through mode(),
  /// leg(), destination(), pending(); they change only by JobManager's transitions.
  Mode state = mode::Idle{};
  Task task = task::Standing{};
  std::string job_id;  ///< the job it does (or whose load it returns); empty when none
  /// The place JobManager::GoTo sent it to, until it arrives there: kept while it is offline,
  /// in error or paused, and sent again when it is back.
  std::optional<std::string> go_to;
  controller::Pose2 pose;
  double state_of_charge = 1.0;
  /// It asked for the next chain of narrow sections on its route and has not been granted it: it
  /// waits before the chain's entry (or where it stands), holding no section.
  bool section_wait = false;
  /// When it began waiting for its chain or (pending) its place; none while not waiting.
  std::optional<Time> wait_since;
  /// The narrow sections it holds and has entered (released when it leaves them).
  std::set<std::string> sections_entered;
  /// The current leg's route as the section reservations follow it (docs/lifecycle.md, "Narrow
  /// sections"): its poses and the arc length at each (m), the narrow sections it passes grouped
  /// into chains, and where along it the robot is. Empty when it has no route.
  std::vector<controller::Pose2> route;
  std::vector<double> route_s;
  std::vector<SectionChain> chains;
  /// The chain it holds or waits for when chain_asked, else the next one it will ask for;
  /// chains.size() when none is left.
  std::size_t chain = 0;
  bool chain_asked = false;
  double chain_rank = 0.0;  ///< the rank chain `chain` was asked with
  /// Progress along `route`: the segment (poses i, i+1) the robot was last projected onto, the arc
  /// length there (m), and the pose it was projected from.
  std::size_t route_index = 0;
  double route_progress = 0.0;
  controller::Pose2 route_pose;
  /// The coordinator's routes_planned for this robot when the manager last took its route: a
  /// larger count is a route the coordinator planned on its own (the robot strayed, or a failed
  /// plan came through on a retry).
  int routes_seen = 0;
  /// The robot it last yielded to (made way or backed off for) and where it stood then.
  std::string yield_for;
  controller::Pose2 yield_pose;
  /// The robot it last let go first through a chain it held (stuck behind that robot, which
  /// waited for the chain); cleared with a new leg. That robot does not hand the chain back.
  std::string let_first;
  bool comfort = false;             ///< driving with the comfort limits (a patient aboard)
  std::optional<Time> last_report;  ///< none: it never reported
  /// Since when it has stood offline or in error in the others' way (anywhere but a parking place
  /// or a charger): staff were alarmed to move it off the floor. None: not so.
  std::optional<Time> stranded_since;
  /// Staff moved it off the floor while it was offline or in error (JobManager::Removed): it is
  /// no obstacle and stands nowhere until it reports again, online and without a fault.
  bool removed = false;
  /// Progress watch: where it was when it last moved stuck_distance, and when.
  controller::Pose2 progress_pose;
  Time progress_time;
  /// Where it was when it last moved stuck_distance, turns aside, and when: turning counts as
  /// progress for 2 stuck_time after that, no longer.
  controller::Pose2 moved_pose;
  Time moved_time;
  /// s spent working (for utilisation), and when the current working stretch began (none while it
  /// does not work).
  double working_time = 0.0;
  std::optional<Time> working_since;

  RobotMode mode() const { return static_cast<RobotMode>(state.index()); }
  Leg leg() const { return LegOf(task); }
  /// The place it drives to, waits at or keeps; empty when none (a straight move).
  const std::string& destination() const { return PlaceOf(task); }
  /// Its destination is taken (another robot's destination, or a place another robot stands
  /// at): it holds still and is sent again as soon as it is free.
  bool pending() const { return WaitingFor(task); }
  /// Sent to the place it stands at: it arrives in the next Update, with no route.
  bool there_already() const {
    const auto* g = std::get_if<task::Going>(&task);
    return g != nullptr && g->there;
  }
  /// Its back-off, if it is backing off.
  const task::BackingOff* back_off() const { return std::get_if<task::BackingOff>(&task); }
  task::BackingOff* back_off() { return std::get_if<task::BackingOff>(&task); }
  /// Its back-off's straight move, if it is on one.
  const StraightMove* shunt() const {
    const task::BackingOff* b = back_off();
    return b != nullptr && b->move ? &*b->move : nullptr;
  }
  const mode::Paused* paused() const { return std::get_if<mode::Paused>(&state); }
  /// What a back-off that begins now goes back to: the errand of the back-off it is on already,
  /// else what it does now.
  Errand errand_after_back_off() const {
    const task::BackingOff* b = back_off();
    return b != nullptr ? b->then : Errand{leg(), destination(), pending()};
  }

  /// It takes jobs (it has a home); a robot added by AddGoToRobot does not.
  bool takes_jobs() const { return !home.empty(); }
  /// On the floor: every robot but one staff have removed (JobManager::Removed) stands or drives
  /// where its pose says, and the others keep clear of it (JobManager::OthersOnFloor).
  bool on_floor() const { return !removed; }
  /// Offline or in error: it does not drive, has no job and asks for no section.
  bool out_of_service() const {
    return std::holds_alternative<mode::Offline>(state) ||
           std::holds_alternative<mode::Error>(state);
  }
  /// It takes no place from the others (StandingAt, PlaceTakenBy): removed from the floor, or
  /// offline with no leg (its pose is its last report).
  bool takes_no_place() const {
    return removed || (std::holds_alternative<mode::Offline>(state) &&
                       std::holds_alternative<task::Standing>(task));
  }
};

/// JobManager::OthersOnFloor's view, over a robots map as const or not.
template <typename Robots>
auto OthersOnFloorOf(Robots& robots, const std::string& id) {
  return robots | std::views::values |
         std::views::filter([&id](const ManagedRobot& o) { return o.id != id && o.on_floor(); });
}

class JobManager {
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
  bool jobs_held() const { return jobs_held_; }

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

  const std::map<std::string, ManagedRobot>& robots() const { return robots_; }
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
  int deadlocks_resolved() const { return deadlocks_resolved_; }
  const JobManagerSettings& settings() const { return s_; }
  /// The place the robot stands at (its centre within 1 m of the place's pose), if any.
  const map::Place* StandingAt(const ManagedRobot& r) const;
  const SectionReservations& reservations() const { return reservations_; }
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
  void WatchProgress(double now);
  void Event(double now, const std::string& robot, const std::string& job, EventWhat what,
             bool alarm = false);
  std::optional<std::string> FreeCharger(const ManagedRobot& r) const;
  ManagedRobot& Find(const std::string& id);
  auto OthersOnFloor(const std::string& id) { return OthersOnFloorOf(robots_, id); }
  /// Whether another robot on the floor than `id` goes to `place` or stands within 1 m of it
  /// (a charger or a refuge is free otherwise).
  bool ClaimedByOthers(const std::string& id, const map::Place& place) const;
  /// A job's priority weight (AllocationSettings::Weight), 0.5 more with a load aboard.
  double Weight(const Job& job) const;
  double Rank(const ManagedRobot& r, double now) const;
  /// The straight moves at the ends of a route to `place` (empty: to a pose that is no place) for
  /// the robot where it stands: out to the approach of the place it stands in (a robot between a
  /// place with an approach and that approach), in from the approach of `place` (map::Place).
  RouteEnds EndsFor(const ManagedRobot& r, const std::string& place) const;
  /// coordinator_.SendTo with EndsFor.
  planner::Route Drive(ManagedRobot& r, const controller::Pose2& goal, const std::string& place);
  /// Takes `poses` (empty: none) as the robot's route for its leg: progress, passages and chains
  /// from the start, and the chain it holds kept when the new route's first chain is due and asks
  /// for nothing more (else released). Then asks for the first chain when it is due.
  void FollowRoute(ManagedRobot& r, const std::vector<controller::Pose2>& poses, double now);
  /// Forgets the robot's route and gives up every section it holds or waits for; with
  /// `keep_inside`, a granted section it stands in is kept (it holds still there).
  void DropRoute(ManagedRobot& r, bool keep_inside = false);
  /// Projects the robot's pose onto its route, forward from its last progress.
  /// Where a robot refused `chain` waits: on or beside its route before stop_s (m along it),
  /// outside every section and `keep_out`, and off the way of the robots it waits for; std::nullopt
  /// when there is no such place ahead of it (it waits where it stands).
  /// `sweep_clearance` (when given) is set to how far the place keeps from the others' way (m, at
  /// most section_use.wait_sweep_clearance: clear).
  std::optional<controller::Pose2> WaitPose(const ManagedRobot& r, const SectionChain& chain,
                                            const std::vector<controller::ConvexPolygon>& keep_out,
                                            double stop_s, double* sweep_clearance = nullptr) const;
  /// What a robot waiting for `chain` keeps off (WaitPose): the others' next metres and the
  /// robots standing near it, as footprints.
  std::vector<controller::ConvexPolygon> WaitSweep(const ManagedRobot& r,
                                                   const SectionChain& chain) const;
  /// A wait pose for its next chain that keeps section_use.wait_repick_gain farther from WaitSweep
  /// than where it stands (clearances capped as WaitPose's) and is worth the move; nullopt: it
  /// waits where it is.
  std::optional<controller::Pose2> BetterWaitPose(const ManagedRobot& r) const;
  /// WaitPose for the chain the robot asks for next (its keep-out areas and stop point).
  std::optional<controller::Pose2> ChainWaitPose(const ManagedRobot& r,
                                                 double* sweep_clearance = nullptr) const;
  /// Plans the robot's leg again from where it is; a robot in a straight move (no place to go to)
  /// resumes the leg it made the move from.
  void Replan(ManagedRobot& r, double now);
  /// The robot that takes `place` from r (going there, standing at it, or in its one-place
  /// room), or nullptr when it is free for r.
  const ManagedRobot* PlaceTakenBy(const ManagedRobot& r, const std::string& place) const;
  /// Whether `waiter` waits for a chain of sections that `holder` holds or is in the way of.
  bool WaitsFor(const ManagedRobot& waiter, const std::string& holder) const;
  /// Whether the robot is in the room of `place` and that room holds no other place (a patient
  /// room with its one bay): a robot sent there would meet it in the room or its door.
  bool InRoomOf(const ManagedRobot& r, const std::string& place) const;
  /// Robots that wait for chains of sections in a cycle (each kept out by the next, holding or
  /// standing in what it needs) for stuck_time: the one whose job weighs most goes first.
  void BreakWaitCycles(double now);
  /// A robot that has waited stuck_time for a chain that a robot standing idle keeps it out of
  /// (standing in it: a go-to robot at its place there): ParkOutOfTheWay.
  void ParkIdleKeepers(double now);
  /// A robot standing idle (leg none) in the way of `for_id` moves off. A go-to robot makes way by
  /// a straight move and goes back to its place, else parks at the nearest free parking or
  /// charging place that lies in no narrow section and whose way in passes no section `for_id`
  /// holds but those it stands in (it leaves those without asking). A job robot goes home (unless
  /// it stands at a parking or charging place, or at home). Returns whether it was sent.
  bool ParkOutOfTheWay(ManagedRobot& keeper, const std::string& for_id, double now);
  /// The first other robot within wait_for_range in the way of the next metres of its route.
  ManagedRobot* FirstOnRoute(const ManagedRobot& r);
  /// Whether the robot's footprint at `at` keeps `clearance` m from every other robot.
  bool ClearOfRobots(const ManagedRobot& r, const controller::Pose2& at, double clearance) const;
  void TrackProgress(ManagedRobot& r);
  /// Releases the sections of its chain it has left for good; once all are, the chain is done.
  void ReleaseLeft(ManagedRobot& r);
  /// Asks for the next chain when the robot is within section_use.lookahead of its entry (or inside
  /// one of its sections) and holds nothing; not granted, it is sent to its wait pose.
  void AskForChain(ManagedRobot& r, double now, std::optional<double> rank = std::nullopt);
  bool ChainDue(const ManagedRobot& r, std::size_t chain) const;
  bool InsideChain(const ManagedRobot& r, std::size_t chain) const;
  void WatchSections(double now);
  void SetComfort(ManagedRobot& r, bool on);
  /// A straight move for `r` that makes way for `other` (docs/lifecycle.md, "Deadlocks"), or none.
  std::optional<controller::Pose2> ShuntFor(const ManagedRobot& r, const ManagedRobot& other) const;
  /// Sends `r` on a shunt to `to` (Leg::kBackOff), making way for `other`.
  void Shunt(ManagedRobot& r, const ManagedRobot& other, const controller::Pose2& to, double now);
  /// A robot stuck near a wall with no robot near: a straight move (away from the way it was
  /// going first) that ends clearly farther from the walls and clear of every robot; std::nullopt
  /// when it is not near a wall or none fits.
  std::optional<controller::Pose2> BackOut(const ManagedRobot& r) const;
  /// Makes that move (as a shunt with nobody to wait for), then resumes its leg.
  void Unstick(ManagedRobot& r, const controller::Pose2& to, double now);
  /// The straight move both make: a back_off leg to `to` (a dock move), waiting at its end for
  /// robot `for_id` to move 1 m from `for_pose` (none when empty), then resuming its leg.
  void MoveStraight(ManagedRobot& r, const controller::Pose2& to, const std::string& for_id,
                    const controller::Pose2& for_pose, double now);

  const map::Facility& facility_;
  map::ExactClearance solid_;  ///< the facility's walls and fixtures, for shunts
  Coordinator& coordinator_;
  JobStore* store_;  ///< nullptr: no jobs
  TravelTimeFn travel_;
  JobManagerSettings s_;
  std::map<std::string, ManagedRobot> robots_;
  std::map<std::string, Job> jobs_;
  std::set<std::string> open_;  ///< ids of unfinished jobs
  SectionReservations reservations_;
  std::vector<controller::ConvexPolygon> section_shapes_;  ///< reservations_.sections(), as shapes
  std::vector<std::string> unknown_reports_;
  std::vector<FleetEvent> events_;
  double first_update_ = -1.0;
  bool allocation_due_ = true;
  bool jobs_held_ = false;  ///< HoldJobsUntilRecover, until Recover
  double last_allocation_ = -1e300;
  int deadlocks_resolved_ = 0;
};

}  // namespace wardfleet::fleet
