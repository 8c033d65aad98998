#pragma once
// A robot as the fleet's lifecycle knows it (JobManager), and the one view of "the robots on the
// floor". The traffic rules (traffic.hpp) and the deadlock resolution (deadlock.hpp) keep their
// own state of each robot behind their interfaces; this record is the lifecycle's: its mode and
// task, its job, where it is, and the route of its leg with its progress along it.
//
// Core module: deterministic, no clock.
#include <optional>
#include <ranges>
#include <string>
#include <vector>

#include "wardfleet/controller/geometry.hpp"
#include "wardfleet/fleet/robot.hpp"
#include "wardfleet/fleet/task.hpp"
#include "wardfleet/fleet/time.hpp"

namespace wardfleet::fleet {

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
  /// It drives the same either way round (l_f = l_r, as the catalogue's beds and carts): a
  /// parking place asks no heading of it (JobManager's GoalAt).
  bool symmetric = false;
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
  /// The current leg's route (docs/lifecycle.md, "Narrow sections"): its poses and the arc length
  /// at each (m). Empty when it has no route. The traffic rules and the deadlock resolution read
  /// it; only the lifecycle sets it (JobManager::FollowRoute, DropRoute).
  std::vector<controller::Pose2> route;
  std::vector<double> route_s;
  /// Progress along `route`: the segment (poses i, i+1) the robot was last projected onto, the arc
  /// length there (m), and the pose it was projected from.
  std::size_t route_index = 0;
  double route_progress = 0.0;
  controller::Pose2 route_pose;
  /// The coordinator's routes_planned for this robot when the manager last took its route: a
  /// larger count is a route the coordinator planned on its own (the robot strayed, or a failed
  /// plan came through on a retry).
  int routes_seen = 0;
  bool comfort = false;             ///< driving with the comfort limits (a patient aboard)
  std::optional<Time> last_report;  ///< none: it never reported
  /// Since when it has stood offline or in error in the others' way (anywhere but a parking place
  /// or a charger): staff were alarmed to move it off the floor. None: not so.
  std::optional<Time> stranded_since;
  /// Staff moved it off the floor while it was offline or in error (JobManager::Removed): it is
  /// no obstacle and stands nowhere until it reports again, online and without a fault.
  bool removed = false;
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

}  // namespace wardfleet::fleet
