#pragma once
// What the fleet tells about itself (issue 16): each event is a struct of what happened and the
// things it is about, typed (a place, another robot, a leg, a number of metres), not a sentence.
// Its words are made at the edge, by Describe: the server's logs and its FleetAlarm and job
// status topics, `simulate --events`, the summaries. A program reads the fields; a person reads
// Describe(e), and the texts are the ones docs/lifecycle.md quotes.

#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "wardfleet/controller/geometry.hpp"
#include "wardfleet/fleet/job.hpp"
#include "wardfleet/fleet/task.hpp"
#include "wardfleet/fleet/time.hpp"
#include "wardfleet/planner/planner.hpp"

namespace wardfleet::fleet {

/// The kinds of event, one struct each. Places and robots are ids; `sections` are narrow
/// sections' names (Describe writes a run of one corridor's segments as one: corridor_side/3-9).
namespace event {

// --- Jobs ---------------------------------------------------------------------------------------
/// A job request was accepted into the store.
struct Submitted {
  JobKind kind = JobKind::kPatientTransfer;
  std::string pickup, dropoff;
  Priority priority = Priority::kRoutine;
  std::string requester;
};
/// A request the fleet refused (the ward simulation's record of it).
struct Rejected {
  std::string error;
};
/// A job moved to `to` (JobStore::Apply committed it), for `cause`.
struct JobChanged {
  JobState to = JobState::kQueued;
  std::string cause;
};
/// A stored job was taken up again after a restart, in `state`.
struct JobResumed {
  JobState state = JobState::kQueued;
};
/// A cancelled job's robot is back at `place` with the patient or load, waiting for staff.
struct BackWithLoad {
  std::string place;
};
/// Staff (`by`) took a cancelled job's patient or load off the robot at `place`.
struct LoadTakenOff {
  bool patient = true;
  std::string place, by;
};

// --- The robot's lifecycle ----------------------------------------------------------------------
struct ModeChanged {
  RobotMode from = RobotMode::kIdle, to = RobotMode::kIdle;
};
/// Sent on `leg` to `place`: on a route of `route_length` m, or there already (it arrives in the
/// next step), or with no route yet (`no_route`: why; the coordinator retries).
struct Sent {
  Leg leg = Leg::kNone;
  std::string place;
  double route_length = 0.0;
  bool there_already = false;
  std::optional<planner::RouteStatus> no_route;
};
/// Its home is taken by `other`: it parks at `parks_at` instead.
struct HomeTaken {
  std::string home, other, parks_at;
};
/// It waits: `place` is taken by `other`.
struct PlaceTaken {
  std::string place, other;
};
/// A go-to robot arrived at the place it was sent to.
struct Arrived {
  std::string place;
};
struct Parked {
  std::string place;
};
struct ChargingAt {
  std::string place;
};
/// Charged to `state_of_charge` (0 to 1): it leaves the charger.
struct Charged {
  double state_of_charge = 0.0;
};
struct BackOnline {};
struct FaultCleared {};
/// Staff (`by`) moved it off the floor from `at` while it was offline or in error.
struct Removed {
  controller::Pose2 at;
  std::string by;
};

// --- Alarms -------------------------------------------------------------------------------------
/// `why` (a fault, offline) happened to a robot with a patient (or a load) aboard at `at`: staff
/// must take over.
struct LoadAboardAlarm {
  std::string why;
  bool patient = true;
  controller::Pose2 at;
};
/// `why` happened to a robot taking a cancelled job's load back: staff must take over.
struct ReturningLoadAlarm {
  std::string why;
};
/// `why` left a robot dead at `at` in the others' way, in `in` (the narrow sections it stands in,
/// else its zone or room; may be empty): staff to move it off the floor and confirm.
struct InTheWayAlarm {
  std::string why;
  controller::Pose2 at;
  std::vector<std::string> in;
};
/// Staff stopped the fleet (`zone` empty) or a room or zone: `robots` were paused.
struct EmergencyStop {
  std::string zone;
  int robots = 0;
};

// --- Narrow sections ----------------------------------------------------------------------------
/// It reserved the next chain of narrow sections, `ahead` m before its entry.
struct Reserves {
  std::vector<std::string> sections;
  double ahead = 0.0;
};
/// It was refused `section` (held by `held_by`, if any) and waits before its entry, or where it
/// is when no wait pose fits.
struct WaitsForSection {
  std::string section, held_by;
  bool before_entry = true;
};
/// The coordinator planned the robot a route of its own: the sections follow the new route.
struct FollowsNewRoute {};
/// Granted the chain it waited for: on to `place`.
struct Granted {
  std::vector<std::string> sections;
  std::string place;
};

// --- Deadlocks ----------------------------------------------------------------------------------
/// Deadlocked with `other`, it makes way by a straight move of `by` m (ahead or to its left if
/// positive), along its axis or sideways.
struct MakesWay {
  std::string other;
  double by = 0.0;
  bool sideways = false;
};
/// An idle robot in `other`'s way moves off: home, aside and back to `back_to`, or to park at
/// `park_at`.
struct InTheWay {
  enum class Then { kGoesHome, kMakesWayAndComesBack, kParks };
  std::string other;
  Then then = Then::kGoesHome;
  std::string place;  ///< where it comes back to, or parks at
};
/// Robots waiting for each other in a cycle: this one goes first.
struct GoesFirstInCycle {
  std::vector<std::string> others;
};
/// Stuck `stuck_for` s against a wall, it backs out `by` m straight, then replans.
struct BacksOut {
  double stuck_for = 0.0, by = 0.0;
};
/// Stuck `stuck_for` s with no robot near (and no wall to back out from): it replans.
struct StuckAlone {
  double stuck_for = 0.0;
};
/// It does not get to its wait pose for `section`: it waits elsewhere.
struct WaitsElsewhere {
  std::string section;
};
/// Stuck at parking or charging place `place`: it stays there, out of the way.
struct StaysOutOfTheWay {
  std::string place;
};
/// Stuck behind `blocker`, which waits for `sections` it holds: it lets the blocker go first.
struct LetsGoFirst {
  std::string blocker;
  std::vector<std::string> sections;
};
/// Deadlocked with `other`, it waits for `section` off the other's way.
struct WaitsOffItsWay {
  std::string other, section;
};
/// Deadlocked with `other`: no free place to back off to, it replans.
struct NoPlaceToBackOff {
  std::string other;
};
/// Deadlocked with `other`, it backs off to `place`.
struct BacksOffTo {
  std::string other, place;
};
/// It resumes `leg` to `place` while `other` yields, makes way or backs off.
struct ResumesWhile {
  enum class Other { kYields, kMakesWay, kBacksOff };
  Leg leg = Leg::kNone;
  std::string place, other;
  Other does = Other::kYields;
};
/// At the end of a straight move (for `made_way_for`, or a back-out when empty), or at the place
/// it backed off to (`backed_off_to`): it resumes `leg` to `place`.
struct BackOffDone {
  std::string made_way_for;
  std::string backed_off_to;  ///< empty: a straight move
  Leg leg = Leg::kNone;
  std::string place;
};
/// The deadlock measure (StandstillWatch): a robot that should move has not for `still_for` s,
/// on `leg` to `place`.
struct Standstill {
  double still_for = 0.0;
  Leg leg = Leg::kNone;
  std::string place;
};

}  // namespace event

using EventWhat = std::variant<
    event::Submitted, event::Rejected, event::JobChanged, event::JobResumed, event::BackWithLoad,
    event::LoadTakenOff, event::ModeChanged, event::Sent, event::HomeTaken, event::PlaceTaken,
    event::Arrived, event::Parked, event::ChargingAt, event::Charged, event::BackOnline,
    event::FaultCleared, event::Removed, event::LoadAboardAlarm, event::ReturningLoadAlarm,
    event::InTheWayAlarm, event::EmergencyStop, event::Reserves, event::WaitsForSection,
    event::FollowsNewRoute, event::Granted, event::MakesWay, event::InTheWay,
    event::GoesFirstInCycle, event::BacksOut, event::StuckAlone, event::WaitsElsewhere,
    event::StaysOutOfTheWay, event::LetsGoFirst, event::WaitsOffItsWay, event::NoPlaceToBackOff,
    event::BacksOffTo, event::ResumesWhile, event::BackOffDone, event::Standstill>;

/// Something that happened, for logs, status topics and summaries.
struct FleetEvent {
  Time t;
  std::string robot_id;  ///< may be empty
  std::string job_id;    ///< may be empty
  EventWhat what;
  /// Staff must act (a patient aboard a robot that failed, a dead robot in the way, an
  /// emergency stop).
  bool alarm = false;
  /// The alarm is for a robot dead in the others' way (JobManager::AlarmIfInTheWay): it is over
  /// when the robot's stranded_since is empty again (removed from the floor, or reporting again).
  bool in_the_way = false;
};

/// The event in words: "arrived at bay_03", "deadlock with cart_2: backs off to parking_02",
/// "alarm: bed_1 offline at (12.0, 16.5) in corridor_main/4, in the others' way: ...".
std::string Describe(const FleetEvent& e);
/// The kind's name for machines (logs' `kind=`, an API): "submitted", "job_changed", "sent", ...
const char* KindName(const EventWhat& what);
/// Narrow sections' names for a person: a run of one corridor's segments as one
/// ("corridor_side/3-9"), the rest joined with ", ".
std::string SectionNames(const std::vector<std::string>& sections);

}  // namespace wardfleet::fleet
