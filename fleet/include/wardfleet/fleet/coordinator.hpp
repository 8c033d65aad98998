#pragma once
// The fleet coordinator: one APF-MPC (the paper's controller, controller::MpcController) per
// robot, each treating every other robot as a predicted moving obstacle along that robot's own
// latest MPC plan, people and objects from the tracker with CVTR, and walls and observed regions
// from the map (docs/fleet.md).
//
// Core module: deterministic, no threads, DDS or clocks of its own; time comes in as an argument.
// A cycle is split so that its per-robot solves are independent and may run in parallel:
//
//   coordinator.BeginCycle(t, observations, people);      // one thread
//   for k in [0, coordinator.num_solves()): SolveOne(k)    // any threads, each k once
//   const auto& commands = coordinator.EndCycle();         // one thread
//
// SolveOne(k) reads only what BeginCycle prepared and writes only robot k's own state.

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "wardfleet/controller/dock.hpp"
#include "wardfleet/controller/mpc.hpp"
#include "wardfleet/controller/obstacle.hpp"
#include "wardfleet/controller/path_tracker.hpp"
#include "wardfleet/controller/turn_in_place.hpp"
#include "wardfleet/fleet/robot.hpp"
#include "wardfleet/fleet/time.hpp"
#include "wardfleet/map/world_map.hpp"
#include "wardfleet/planner/planner.hpp"
#include "wardfleet/planner/trajectory.hpp"

namespace wardfleet::fleet {

using controller::Pose2;

/// The planner settings the fleet plans with: the planner's defaults but search_weight 1 (the
/// roadmap's best path). With the planner's 1.5 the weighted search kept a cart's heading near its
/// goal's all the way (it crabbed 27 m along the main corridor at 45 degrees, within the 1.5 bound
/// of the optimum), which the MPC tracks poorly (docs/fleet.md).
inline planner::PlannerSettings FleetPlannerSettings() {
  planner::PlannerSettings s;
  s.search_weight = 1.0;
  return s;
}

struct CoordinatorSettings {
  controller::MpcSettings mpc;  ///< every robot's controller (its geometry is the robot's own)
  /// The turn in place a robot at rest makes, instead of its MPC, when its route ahead begins
  /// with one (docs/controller.md, "Turning in place"): out of a room, an alcove, a bay.
  controller::TurnInPlaceSettings turn;
  /// false: no turn in place, the MPC alone (as in the paper).
  bool turn_in_place = true;
  /// The straight moves into and out of tight places (RouteEnds; docs/fleet.md, "Docking").
  controller::DockSettings dock;
  /// false: RouteEnds are ignored and routes go to the goal itself, the MPC driving all the way.
  bool docking = true;
  /// m; a docking move holds while another robot or a person comes within this of the footprint
  /// swept over the next dock_lookahead metres of the move.
  double dock_clearance = 0.15;
  double dock_lookahead = 0.8;
  /// Tight stretches of a route (docs/fleet.md, "Tight stretches"): where the route's footprint
  /// keeps less than tight_clearance (m) from the walls, within tight_lookahead (m) ahead of the
  /// robot, controller::PathTracker follows the route exactly instead of the MPC (which tracks to
  /// a few decimetres and stalls skewed in a door). false: the MPC everywhere, as in the paper.
  bool tight_tracking = true;
  double tight_clearance = 0.25;
  double tight_lookahead = 1.0;
  controller::TrackSettings track;
  /// Wall guard (docs/fleet.md, "Wall guard"): a command after which the robot, braking at once,
  /// would come closer than wall_guard_clearance (m) to a wall or another solid part of the map
  /// (or closer than it is now, when it is that close already) is replaced by braking now. Every
  /// command passes it: the MPC's, the turn's, the dock's, the tracker's.
  bool wall_guard = true;
  double wall_guard_clearance = 0.03;
  /// s; how long the guard rolls the robot forward with the command before it brakes: one
  /// period where every command arrives (the in-process simulation), the command's validity where
  /// the next ones may be lost (the server: a robot applies its last command that long, then its
  /// watchdog brakes). [mpc.sample_time, 2].
  double guard_hold = 0.1;
  /// m; the clearance each robot's MPC keeps from the other robots: the separation constraints
  /// keep robot_clearance - mpc.obstacle_margin more from them than from other obstacles
  /// (controller::Obstacle::extra_margin). >= mpc.obstacle_margin.
  double robot_clearance = 0.2;
  /// m; the guard (with wall_guard) also brakes a command whose braking envelope (the command
  /// for guard_hold, then braking) comes within robot_guard_clearance of another robot's (or
  /// closer than the two are now, when they are that close already): docs/fleet.md, "The robot
  /// guard". [0, robot_clearance].
  double robot_guard_clearance = 0.2;
  planner::PlannerSettings planner = FleetPlannerSettings();
  planner::SpeedSettings speed;
  /// m and rad; a robot has arrived when it is this close to its goal and slower than
  /// arrival_speed.
  double goal_position_tolerance = 0.3;
  double goal_heading_tolerance = 0.2;
  double arrival_speed = 0.05;  ///< m/s
  /// A robot at the end of its route, at rest for settle_time (s) within settle_radius (m) and
  /// settle_heading (rad) of its goal has arrived too (with its offset reported): the walls'
  /// fields can hold a robot a few decimetres off a goal that is off a corridor's centre line.
  double settle_radius = 1.0;
  double settle_heading = 0.35;
  double settle_time = 2.0;
  /// m; a robot farther than this from its route's progress point gets a new route.
  double replan_offset = 1.5;
  /// s; after a failed plan the robot holds still and tries again this much later.
  double replan_retry = 2.0;
  /// Routes planned again in one BeginCycle at most (strayed, blocked, retried): each is tens of
  /// milliseconds (a search that fails, more), which every robot's command waits for. The others
  /// keep their routes until a later cycle. >= 1.
  int max_replans_per_cycle = 1;
  /// Traffic rule "keep right" (docs/fleet.md): when another robot comes towards this one within
  /// keep_right_range (m), this robot's reference moves up to keep_right_offset (m) to its right,
  /// as far as the planner's margin to walls allows.
  double keep_right_offset = 0.45;
  double keep_right_range = 20.0;
  /// Traffic rule "right of way" (docs/fleet.md): two robots whose routes ahead (the next
  /// right_of_way_lookahead metres, after keep-right) would bring their footprints within
  /// right_of_way_margin of each other do not both go: the one already in the other's way, else
  /// the one nearer the conflict, else the bed, else the smaller id goes first; the other's
  /// reference stops yield_stop_margin before the conflict until it is clear.
  double right_of_way_lookahead = 8.0;  ///< m
  double right_of_way_margin = 0.2;     ///< m
  double yield_stop_margin = 0.3;       ///< m
  /// m; other robots, people and objects farther than this beyond what both can travel within the
  /// horizon (plus both circumradii) are not given to a robot's MPC: the cost per robot stays flat
  /// as the fleet grows.
  double interaction_margin = 1.5;
  /// m; walls and observed regions within this of a robot are its boundary terms.
  double geometry_radius = 6.0;
  /// Either end leading (docs/fleet.md, "Either end leading"): a robot whose model allows it
  /// (RobotModel::either_end_leads) is routed with its rear leading when that route is quicker by
  /// more than lead_switch_gain seconds (its route's reference, front first against rear first)
  /// and RouteEnds::lead allows. Its controller, planner and manoeuvres then see it as the robot
  /// turned round (controller::OtherEndLeading): a bed that drove head first into a dead end
  /// drives out foot first at full speed instead of creeping backwards at Eq. (25)'s eta_min.
  /// On by default since session 23 (docs/fleet.md, "Either end leading": the ward's 20 seeds and
  /// the generated floors gain with it); false: the front always leads (the paper's robot).
  bool either_end_leads = true;
  double lead_switch_gain = 5.0;  ///< s, >= 0

  /// Throws std::invalid_argument naming the field and value.
  void Validate() const;
};

/// Limits one robot drives with, below the fleet's (a bed with a patient aboard drives with comfort
/// limits: docs/lifecycle.md). Each bounds the robot's reference (planner::SpeedSettings) and its
/// MPC's inputs (u_max/u_min of Eq. 24 for the wheel accelerations, du_max/du_min of Eq. 23 for the
/// steering angles, eta_max of Eq. 25 for the wheel speeds).
struct DriveLimits {
  double speed = 0.6;           ///< m/s: the reference's cruise speed and the wheel speeds; > 0
  double acceleration = 0.2;    ///< m/s^2: along the reference and the wheel accelerations; > 0
  double steering_rate = 0.35;  ///< rad/s: the steering angles' rate and the turn rate; > 0
  /// Throws std::invalid_argument naming the field and value.
  void Validate() const;
};

/// Straight moves at either end of a route (docs/fleet.md, "Docking"). A robot standing in a tight
/// place (a parking or charging alcove) leaves it by a straight move to the place's approach pose
/// (sideways first) before its route begins there; a robot sent into one follows its route to the
/// approach pose and moves straight in from there (ahead first, after turning to the goal's
/// heading where it stands). Neither move is the MPC's: controller::Dock commands them.
/// Which end of a robot may lead on a route (CoordinatorSettings::either_end_leads). The front is
/// the end at +x of the body frame: a bed's head end (its routes are planned head first).
enum class Lead {
  kEither,  ///< the quicker route's
  kFront,   ///< head first (a patient aboard travelling head first)
  kRear,    ///< foot first, where the robot allows it (else the front leads)
};
const char* ToString(Lead lead);

struct RouteEnds {
  std::optional<Pose2> leave_via;  ///< the route starts here, after a straight move from `from`
  std::optional<Pose2> enter_via;  ///< the route ends here, then a straight move to the goal
  Lead lead = Lead::kEither;       ///< which end may lead, from `from` to the goal
};

/// What the coordinator is told about a robot at the start of a cycle.
struct RobotObservation {
  std::string id;
  /// zeta at the moment the cycle's command will take effect (the server predicts it forward by
  /// the robot's measured delay; the in-process simulation has none).
  controller::State state = controller::State::Zero();
  /// The input in force until then (u(k-1) of Eq. 14).
  controller::Input previous_input = controller::Input::Zero();
};

enum class Activity {
  kIdle,     ///< no route: held at a standstill
  kDriving,  ///< following its route
  kArrived,  ///< reached its goal: held at a standstill
  kNoRoute,  ///< its goal cannot be reached now: held still, planned again every replan_retry
  /// following its route, in a turn in place: the command is controller::TurnInPlace's, not the
  /// MPC's (a robot's own state stays kDriving; commands and views report kTurning)
  kTurning,
  /// moving straight into a tight place from its approach pose, or out of it to the approach
  /// pose, with controller::Dock (docs/fleet.md, "Docking")
  kDocking,
};
const char* ToString(Activity activity);

/// The part of the coordinator that made a robot's command of a cycle (docs/fleet.md, "Command
/// sources"). Each is one command source with one interface; the policy asks them in this order
/// and the first that takes the robot makes its command.
enum class CommandSource {
  kDock,         ///< the straight moves out of and into a place's approach (controller::Dock)
  kHold,         ///< not driving (idle, arrived, no route, stopped to yield): brakes, steering held
  kTurnInPlace,  ///< a turn in place on the route, or holding still until it may make it
  kTracker,      ///< a tight stretch: the route exactly (controller::PathTracker)
  kMpc,          ///< the APF-augmented linear MPC, the paper's controller
};
/// "dock", "hold", "turn_in_place", "tracker", "mpc".
const char* ToString(CommandSource source);

struct RobotCommand {
  std::string id;
  controller::Input input = controller::Input::Zero();  ///< u(k): a_f, a_r, delta_f, delta_r
  controller::MpcStatus status = controller::MpcStatus::kOptimal;
  Activity activity = Activity::kIdle;
  /// zeta(k+1..k+N_p) as the MPC predicts them (the plan other robots avoid, and what a command
  /// carries as its horizon).
  std::vector<controller::State> predicted;
  int neighbours = 0;  ///< other robots given to its MPC this cycle
  int obstacles = 0;   ///< obstacles in all (robots, people, observed regions)
  bool keeping_right = false;
  std::string yielding_to;  ///< the robot it gives way to this cycle, empty when none
  bool guarded = false;     ///< the wall guard replaced the command by braking
  CommandSource source = CommandSource::kHold;  ///< which part made it (before the wall guard)
};

/// What the coordinator knows about one robot, for status displays and summaries.
struct RobotView {
  std::string id;
  RobotModel model;
  Activity activity = Activity::kIdle;
  std::optional<Pose2> goal;
  double route_length = 0.0;    ///< m, of the current route (0: none)
  double route_progress = 0.0;  ///< [0, 1] along it
  int routes_planned = 0;
  int replans = 0;
  controller::MpcStatus last_status = controller::MpcStatus::kOptimal;
  int fallbacks = 0;            ///< cycles whose MPC fell back
  int guard_stops = 0;          ///< cycles whose command the wall guard replaced by braking
  double arrival_offset = 0.0;  ///< m, from the goal when it last arrived
  /// The part that made its last command (RobotCommand::source); kHold before its first.
  CommandSource source = CommandSource::kHold;
  /// Its rear leads on the current leg (CoordinatorSettings::either_end_leads).
  bool rear_leads = false;
};

class Coordinator {
 public:
  /// The world map is referenced: it must outlive the coordinator and change only between
  /// cycles. Throws std::invalid_argument for invalid settings.
  Coordinator(const map::WorldMap& world, CoordinatorSettings settings = {});
  ~Coordinator();
  Coordinator(const Coordinator&) = delete;
  Coordinator& operator=(const Coordinator&) = delete;

  /// Adds a robot (idle until SendTo). Throws std::invalid_argument for an empty or repeated id.
  void AddRobot(const std::string& id, const RobotModel& model);
  /// Removes a robot; false when there is none with that id.
  bool RemoveRobot(const std::string& id);
  bool HasRobot(const std::string& id) const;
  std::size_t num_robots() const;

  /// Plans a route from `from` (the robot's pose now) to `goal` and makes it the robot's
  /// reference. The route's status says whether it worked; when it did not, the robot holds still
  /// and the coordinator plans again every replan_retry seconds. Throws std::invalid_argument
  /// for an unknown robot. With `ends` (and settings.docking) the route runs from ends.leave_via
  /// to ends.enter_via and the straight moves at either end are the robot's too; when both are
  /// the same pose (the robot stands between a place and its approach and is sent to that place)
  /// no route is planned: it moves straight to the goal. The robot has arrived only when at the
  /// goal itself.
  planner::Route SendTo(const std::string& id, const Pose2& from, const Pose2& goal,
                        const RouteEnds& ends = {});
  /// Whether a route of the robot may end at `pose` (its planner's RoutePlanner::Valid: the
  /// footprint keeps the margin to the walls). Throws std::invalid_argument for an unknown robot.
  bool CanStandAt(const std::string& id, const Pose2& pose) const;
  /// Drops the robot's route: it comes to a standstill and stays idle.
  void Stop(const std::string& id);
  /// Sets (or with std::nullopt clears) the robot's own drive limits. They apply to routes planned
  /// from then on (call it before SendTo) and to its MPC at once. Throws std::invalid_argument for
  /// an unknown robot or invalid limits.
  void SetDriveLimits(const std::string& id, const std::optional<DriveLimits>& limits);

  /// Starts a cycle at time `now`: the robots' observations (robots without one this cycle get no
  /// command; ids the coordinator does not know are listed in unknown_ids()) and the people and
  /// objects the tracker sees (CVTR). Replans robots that strayed or whose route became blocked.
  void BeginCycle(Time now, std::span<const RobotObservation> observations,
                  std::span<const controller::Obstacle> people);
  /// The independent solves of this cycle, one per observed robot.
  std::size_t num_solves() const;
  /// Solves solve k's MPC. Safe to call concurrently for distinct k.
  void SolveOne(std::size_t k);
  /// Ends the cycle: every observed robot's command, in the order of the observations.
  const std::vector<RobotCommand>& EndCycle();

  const std::vector<std::string>& unknown_ids() const;
  std::vector<RobotView> Robots() const;
  std::optional<RobotView> Robot(const std::string& id) const;
  /// The robot's current reference trajectory (empty when it has no route).
  const planner::Trajectory* Reference(const std::string& id) const;

  const CoordinatorSettings& settings() const;

 private:
  class Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace wardfleet::fleet
