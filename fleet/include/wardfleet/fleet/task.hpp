#pragma once
// A robot's state as the lifecycle tracks it (JobManager, docs/lifecycle.md "States"), in two
// explicit parts, each a std::variant of state structs that hold only what that state needs:
// - its mode (Mode): what the fleet sees it doing (idle, working, charging) or why it does
//   nothing (paused, in error, offline); a pause holds what it resumes;
// - its task (Task): where it stands, goes or waits, on which leg; a back-off holds the move or
//   the refuge and the errand it goes back to.
// The transitions are JobManager's, named after what happens (SendRobot, OnArrival, Pause,
// Resume, TakeBack, BackOffTo, MoveStraight, ...), each with its test in
// tests/fleet/job_manager_test.cpp.

#include <optional>
#include <string>
#include <variant>

#include "wardfleet/controller/geometry.hpp"
#include "wardfleet/fleet/time.hpp"

namespace wardfleet::fleet {

/// What a robot is doing, as the fleet sees it.
enum class RobotMode {
  kIdle,      ///< no job (it may be driving home)
  kWorking,   ///< doing a job, returning a cancelled job's load, or going where GoTo sent it
  kCharging,  ///< driving to a charger or charging there
  kPaused,    ///< paused by staff (or by an emergency stop): held still
  kError,     ///< the robot reports a fault: held still, its job taken back
  kOffline,   ///< no report for longer than offline_timeout
};
/// "idle", "working", "charging", "paused", "error", "offline".
const char* ToString(RobotMode mode);

/// Where a robot is going, within its mode.
enum class Leg {
  kNone,        ///< standing where it is
  kHome,        ///< to its home (parking) place
  kToPickup,    ///< its job's pickup
  kAtPickup,    ///< waiting at the pickup for "aboard" / "loaded"
  kToDropoff,   ///< its job's drop-off
  kAtDropoff,   ///< waiting at the drop-off for "handed over" / "unloaded"
  kReturnLoad,  ///< a cancelled job's patient or load, back to the pickup
  kAtReturn,    ///< waiting there for staff to take the patient or load off
  kToCharger,   ///< to a free charger
  kCharge,      ///< at a charger until charged
  kBackOff,     ///< resolving a deadlock: to a place off the others' way, then its leg again
  kGoTo,        ///< to the place JobManager::GoTo sent it to (`serve --goal`, the tour, staff)
};
/// "none", "home", "to_pickup", "at_pickup", "to_dropoff", "at_dropoff", "return_load",
/// "at_return", "to_charger", "charge", "back_off", "go_to".
const char* ToString(Leg leg);

/// Whether a robot on this leg drives (to a place or on a back-off) rather than stands or waits.
bool Driving(Leg leg);

/// A leg and its place: what a back-off or a pause goes back to.
struct Errand {
  Leg leg = Leg::kNone;
  std::string place;
  /// It was waiting for the place (taken by another robot) when it left it for the back-off; if
  /// not, the place stays its own meanwhile (JobManager::PlaceTakenBy).
  bool waiting = false;
};

/// A straight move along or across the robot's axis, no turn: off another robot's way (a shunt)
/// or out of a squeeze (a back-out).
struct StraightMove {
  controller::Pose2 end;
  std::string made_way_for;      ///< the robot it makes way for; empty: a back-out
  controller::Pose2 other_pose;  ///< where that robot stood when the move began
  /// At its end, it waits for that robot to move on until then; none until it is there.
  std::optional<Time> wait_until;
};

/// The task's states.
namespace task {
/// Standing where it is (Leg::kNone). `at`: the place it keeps (its home, a go-to's place, where
/// it stayed out of the way); empty when none.
struct Standing {
  std::string at;
};
/// Driving to `place` on `leg` (kHome, kToPickup, kToDropoff, kReturnLoad, kToCharger, kGoTo).
struct Going {
  Leg leg = Leg::kHome;
  std::string place;
  /// The place is taken by another robot: it holds still until it is free (then sent again).
  bool waiting = false;
  /// It stands at the place already: it arrives in the next Update, with no route.
  bool there = false;
};
/// At `place` on `leg` (kAtPickup, kAtDropoff, kAtReturn: waiting for staff; kCharge: charging).
struct Staying {
  Leg leg = Leg::kAtPickup;
  std::string place;
};
/// Off another robot's way (Leg::kBackOff): to the refuge `refuge`, or by the straight move
/// `move` (refuge empty); then `then` again.
struct BackingOff {
  std::string refuge;
  bool waiting = false;  ///< the refuge is taken: it holds still until it is free
  std::optional<StraightMove> move;
  Errand then;
};
}  // namespace task
using Task = std::variant<task::Standing, task::Going, task::Staying, task::BackingOff>;

/// The mode's states, in RobotMode's order (Mode::index() is the RobotMode).
namespace mode {
struct Idle {};
struct Working {};
struct Charging {};
/// Held still by staff or an emergency stop. `was`: the mode it resumes; `resume`: the errand it
/// resumes (none: the back-off's `then`, whose move the pause ended).
struct Paused {
  RobotMode was = RobotMode::kIdle;
  std::optional<Errand> resume;
  bool by_emergency = false;
};
struct Error {};
struct Offline {};
}  // namespace mode
using Mode = std::variant<mode::Idle, mode::Working, mode::Charging, mode::Paused, mode::Error,
                          mode::Offline>;

/// The mode state of `mode` (its data empty).
Mode ModeOf(RobotMode mode);
/// The leg a task is on: kNone standing, kBackOff backing off, else its own.
Leg LegOf(const Task& task);
/// The place a task goes to, waits at or keeps (a straight move's: none).
const std::string& PlaceOf(const Task& task);
/// Whether the task waits for its place, taken by another robot.
bool WaitingFor(const Task& task);
/// The task of a robot on `leg` at or to `place`, not waiting: Standing for kNone, Staying for a
/// leg that waits at its place, else Going. Not for kBackOff (a back-off needs its errand).
Task TaskOn(Leg leg, std::string place);

}  // namespace wardfleet::fleet
