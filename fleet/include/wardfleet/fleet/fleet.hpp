#pragma once
// The fleet step (issue 16): one cycle of the whole fleet, the one core function that `serve`,
// `simulate` and the fleet scenarios all call (docs/fleet.md, "The fleet step").
//
//   in:  the time, every robot's report, what the ISNs see that is not a robot of the fleet
//        (people, objects, robots offline or not yet localised), staff actions
//   out: a command per robot, the actions' results, the lifecycle's events and alarms, the
//        standstills the deadlock measure counts
//
// Inside, in this order: the staff actions; the job lifecycle's cycle (fleet::JobManager: reports,
// arrivals, jobs moved on, allocation, charging, the progress watch); the coordinator's cycle (one
// APF-MPC per robot, fleet::Coordinator); the deadlock measure (fleet::StandstillWatch). Nobody
// else wires these parts: the server's cycle is snapshot, step, publish, and an in-process run is
// plant, step, plant.
//
// Core module: deterministic, no threads, DDS or clocks of its own. A step may be split so that the
// per-robot solves run in parallel (the server's worker pool):
//
//   fleet.Begin(input);                                   // one thread
//   for k in [0, fleet.num_solves()): fleet.SolveOne(k)    // any threads, each k once
//   const StepOutput& out = fleet.End();                  // one thread
//
// Step(input) is the three in one thread.
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <variant>
#include <vector>

#include "wardfleet/controller/obstacle.hpp"
#include "wardfleet/fleet/coordinator.hpp"
#include "wardfleet/fleet/job.hpp"
#include "wardfleet/fleet/job_manager.hpp"
#include "wardfleet/fleet/job_store.hpp"
#include "wardfleet/fleet/standstill_watch.hpp"
#include "wardfleet/fleet/time.hpp"
#include "wardfleet/fleet/travel_times.hpp"
#include "wardfleet/map/facility.hpp"
#include "wardfleet/map/world_map.hpp"

namespace wardfleet::fleet {

struct FleetSettings {
  CoordinatorSettings coordinator;
  JobManagerSettings jobs;
  /// s; the deadlock measure (StandstillWatch): a robot meant to drive that has not moved 0.3 m
  /// for this long counts once as a standstill. > 0.
  double deadlock_time = 60.0;
  /// The job lifecycle waits for a step with StepInput::recover before its first cycle: the
  /// server resumes the store's unfinished jobs only once their robots report again (or a timeout
  /// has passed). false: it runs from the first step (a simulation starts with an empty store).
  bool recover_first = false;
  /// Throws std::invalid_argument naming the field and value.
  void Validate() const;
};

/// One robot's report for a step.
struct RobotInput {
  std::string id;
  /// Where it is now (reported, or localised from detections and odometry) and how fast it goes
  /// (the larger wheel speed magnitude, m/s): what the lifecycle reads.
  controller::Pose2 pose;
  double speed = 0.0;
  double state_of_charge = 1.0;  ///< [0, 1]
  bool fault = false;            ///< the robot reports an error
  /// zeta at the moment the step's command takes effect (the server predicts it forward by the
  /// robot's measured delay; an in-process run has none) and the input in force until then (u(k-1)
  /// of Eq. 14): what its MPC starts from.
  controller::State state = controller::State::Zero();
  controller::Input previous_input = controller::Input::Zero();
};

// Staff actions and the requests of hospital systems, each checked and stored by the lifecycle
// (JobManager) as its methods of the same names document.
struct SubmitJob {
  JobRequest request;
};
struct CancelJob {
  std::string job_id;
  Actor actor;
};
struct ConfirmJob {
  std::string job_id;
  Actor actor;
};
struct PauseRobot {
  std::string robot_id;
};
struct ResumeRobot {
  std::string robot_id;
};
struct StopRobots {  ///< emergency stop of every robot (zone empty) or of a room or zone's
  std::string zone;
};
struct ReleaseRobots {};   ///< release the emergency stop
struct RemovedFromFloor {  ///< staff moved a robot that is offline or in error off the floor
  std::string robot_id;
  Actor actor;
};
/// A robot of the lifecycle sent to a place (JobManager::GoTo): `serve --goal`, the tour, staff.
struct GoToPlace {
  std::string robot_id;
  std::string place;
};
/// A robot the coordinator drives directly (Fleet::AddRobot) sent to a pose (Coordinator::SendTo):
/// a scenario's robots, which test the controller and the coordinator without the lifecycle.
struct GoTo {
  std::string robot_id;
  controller::Pose2 from;
  controller::Pose2 goal;
  RouteEnds ends;
};
using FleetAction = std::variant<SubmitJob, CancelJob, ConfirmJob, PauseRobot, ResumeRobot,
                                 StopRobots, ReleaseRobots, RemovedFromFloor, GoToPlace, GoTo>;

struct ActionResult {
  enum class Outcome {
    kDone,
    kRefused,      ///< bad input: an unknown job or robot, a request that fails its checks...
    kStoreFailed,  ///< the job store could not be written: nothing was acted on
  };
  Outcome outcome = Outcome::kDone;
  /// Why it was refused (names the offending thing); empty when done.
  std::string error;
  /// SubmitJob, CancelJob, ConfirmJob: the job after the action.
  std::optional<Job> job;
  /// SubmitJob: a new job (false: a repeat of a stored one).
  bool created = false;
  /// StopRobots, ReleaseRobots: the robots stopped or released.
  std::vector<std::string> robots;
  /// GoTo: the route planned.
  std::optional<planner::Route> route;
  bool ok() const { return outcome == Outcome::kDone; }
};

struct StepInput {
  Time now;
  std::vector<RobotInput> robots;
  /// Everything moving or standing that is not a robot of this step (people and objects as the
  /// tracker predicts them, robots offline or not yet localised as boxes), CVTR.
  std::vector<controller::Obstacle> seen;
  /// Applied first, in order (StepOutput::results has one result per action).
  std::vector<FleetAction> actions;
  /// With FleetSettings::recover_first: this step resumes the store's unfinished jobs
  /// (JobManager::Recover, after the lifecycle's first cycle has the robots' poses).
  bool recover = false;
};

struct StepOutput {
  Time now;
  /// A command for every robot of the fleet that reported, in the order of the reports.
  std::span<const RobotCommand> commands;
  std::vector<ActionResult> results;
  /// The lifecycle's events and alarms of this step (JobManager::TakeEvents).
  std::vector<FleetEvent> events;
  /// Standstills the deadlock measure counted in this step.
  std::vector<Standstill> standstills;
  /// Reports of robots the fleet does not know.
  std::vector<std::string> unknown;
  /// With recover_first, the step that recovered: the jobs it resumed.
  std::optional<int> recovered;
  /// The lifecycle's cycle failed (the store could not be written, or a job could not move on):
  /// what it said. Nothing unstored was acted on, and the commands were still made.
  std::optional<std::string> jobs_error;
};

class Fleet {
 public:
  /// The facility and world map are referenced and must outlive the fleet; the world map may
  /// change only between steps. `store`: the durable job store (referenced); nullptr: no jobs,
  /// only robots sent by GoToPlace and GoTo. Throws std::invalid_argument for invalid settings.
  Fleet(const map::Facility& facility, const map::WorldMap& world, JobStore* store,
        FleetSettings settings = {});
  ~Fleet();
  Fleet(const Fleet&) = delete;
  Fleet& operator=(const Fleet&) = delete;

  /// A robot that takes jobs and parks at `home` (JobManager::AddRobot). Throws
  /// std::invalid_argument without a job lifecycle, for a repeated id or an unknown place.
  void AddJobRobot(const std::string& id, const RobotModel& model, const std::string& home);
  /// A robot of the lifecycle that takes no jobs and goes where GoToPlace sends it
  /// (JobManager::AddGoToRobot): `serve --goal` and the tour. Throws std::invalid_argument for a
  /// repeated id.
  void AddGoToRobot(const std::string& id, const RobotModel& model);
  /// A robot outside the lifecycle, driven directly by the coordinator with GoTo
  /// (Coordinator::AddRobot): a scenario's robots.
  void AddRobot(const std::string& id, const RobotModel& model);
  /// Removes a robot added by AddRobot; false when there is none with that id.
  bool RemoveRobot(const std::string& id);

  /// One action now (between steps: the serve process answers requests as they come). Throws
  /// nothing for bad input: the result says why it was refused.
  ActionResult Apply(const FleetAction& action, Time now);

  void Begin(const StepInput& input);
  std::size_t num_solves() const;
  /// Safe to call concurrently for distinct k.
  void SolveOne(std::size_t k);
  /// The step's output, valid until the next Begin.
  const StepOutput& End();
  /// Begin, every solve and End in one thread.
  const StepOutput& Step(const StepInput& input);

  const Coordinator& coordinator() const { return coordinator_; }
  /// The robot lifecycle (every robot but those of AddRobot).
  const JobManager& lifecycle() const { return *manager_; }
  /// The lifecycle when it takes jobs (there is a store); nullptr without one.
  const JobManager* jobs() const { return store_ != nullptr ? manager_.get() : nullptr; }
  /// Whether the jobs run (false until the recovering step with recover_first: the robots that
  /// take jobs are held until then, JobManager::HoldJobsUntilRecover).
  bool jobs_running() const { return jobs_running_; }
  const StandstillWatch& standstills() const { return standstills_; }
  const FleetSettings& settings() const { return s_; }
  /// Builds each robot kind's route planners (roadmaps: seconds) now, not in a step: the
  /// coordinator's from the facility's first place to its second, and the travel times'.
  void Warm();

 private:
  const map::Facility& facility_;
  const map::WorldMap& world_;
  JobStore* store_;
  FleetSettings s_;
  Coordinator coordinator_;
  TravelTimes travel_times_;
  std::map<std::string, RobotKind> job_robot_kinds_;
  std::unique_ptr<JobManager> manager_;
  StandstillWatch standstills_;
  bool jobs_running_ = false;
  // This step's.
  Time now_;
  std::vector<RobotReport> reports_;
  std::vector<RobotObservation> observations_;
  StepOutput out_;
};

}  // namespace wardfleet::fleet
