#pragma once
// The job model (issue 5): patient transfers and material runs, their states and the legal
// transitions between them, the history that answers "who moved this patient when", and the
// checks a request must pass before it is accepted. docs/jobs.md has the state machine and the
// cancel semantics; keep the two in step.
//
// Core module: no clock of its own. Every time here is seconds on the caller's clock (the
// server's, or the simulation's), passed in as an argument.

#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "wardfleet/fleet/robot.hpp"
#include "wardfleet/fleet/time.hpp"
#include "wardfleet/map/facility.hpp"

namespace wardfleet::fleet {

enum class JobKind {
  kPatientTransfer,  ///< a bed goes to the patient's bay, carries the patient to the drop-off
  kMaterial,         ///< a cart goes to the pickup, is loaded, carries the load to the drop-off
};
/// "patient_transfer", "material".
const char* ToString(JobKind kind);
/// The inverse of ToString; throws std::invalid_argument naming the text otherwise.
JobKind ParseJobKind(std::string_view text);
/// The robot kind that serves a job kind: beds carry patients, carts carry material.
RobotKind ServingRobotKind(JobKind kind);

enum class Priority { kRoutine, kUrgent, kStat };
/// "routine", "urgent", "stat".
const char* ToString(Priority priority);
/// The inverse of ToString; throws std::invalid_argument naming the text otherwise.
Priority ParsePriority(std::string_view text);

enum class JobState {
  kQueued,     ///< accepted, waiting for a robot
  kAssigned,   ///< a robot is chosen; it has not set off yet
  kToPickup,   ///< the robot drives to the pickup (a transfer: the patient's bed bay)
  kAtPickup,   ///< the robot waits at the pickup for "aboard" / "loaded"
  kToDropoff,  ///< the patient or the load is aboard; the robot drives to the drop-off
  kAtDropoff,  ///< the robot waits at the drop-off for "handed over" / "unloaded"
  kCompleted,  ///< final: delivered
  kFailed,     ///< final: could not be done (the transition's cause is the reason)
  kCancelled,  ///< final: cancelled by the requester, staff or the system
};
/// "queued", "assigned", "to_pickup", "at_pickup", "to_dropoff", "at_dropoff", "completed",
/// "failed", "cancelled".
const char* ToString(JobState state);
/// The inverse of ToString; throws std::invalid_argument naming the text otherwise.
JobState ParseJobState(std::string_view text);
/// completed, failed and cancelled: no transition leaves them.
bool IsFinal(JobState state);
/// Whether `from -> to` is one of the state machine's transitions (docs/jobs.md).
bool IsLegalTransition(JobState from, JobState to);

/// Who caused a transition.
enum class ActorKind {
  kRequester,  ///< the person or hospital system that asked for the job (submit, cancel)
  kStaff,      ///< a staff member's confirmation (aboard, loaded, handed over, unloaded, cancel)
  kSystem,     ///< wardfleet itself (allocation, arrival, a robot going offline)
};
/// "requester", "staff", "system".
const char* ToString(ActorKind kind);
/// The inverse of ToString; throws std::invalid_argument naming the text otherwise.
ActorKind ParseActorKind(std::string_view text);

struct Actor {
  ActorKind kind = ActorKind::kSystem;
  std::string name;  ///< who: "nurse.kim", "ward-3 EHR", "allocator"; never empty
  bool operator==(const Actor&) const = default;
};

/// What a client asks for. Two requests are the same request when every field is equal
/// (idempotent resubmission, JobStore::Submit).
struct JobRequest {
  /// Given by the client for idempotency (1 to 64 characters: letters, digits, '-', '_', '.', ':'),
  /// or empty: the store assigns one.
  std::string id;
  JobKind kind = JobKind::kPatientTransfer;
  Priority priority = Priority::kRoutine;
  std::string requester;  ///< who asks; never empty
  std::string pickup;     ///< a place of the facility (a transfer: the patient's bed bay)
  std::string dropoff;    ///< a place of the facility, not the pickup
  /// Not to be picked up before this.
  std::optional<Time> earliest_start;
  /// To be delivered by then.
  std::optional<Time> deadline;

  bool operator==(const JobRequest&) const = default;
};

/// One entry of a job's history.
struct Transition {
  Time t;
  /// The state left; std::nullopt for the first entry, the submission (to = kQueued).
  std::optional<JobState> from;
  JobState to = JobState::kQueued;
  /// Why: "submitted", "patient aboard", "robot bed_2 offline", ...; for kFailed the failure
  /// reason. Never empty.
  std::string cause;
  Actor actor;
  /// The robot doing the job after this transition (empty while queued and when none).
  std::string robot_id;

  bool operator==(const Transition&) const = default;
};

struct Job {
  JobRequest request;  ///< request.id is always set
  JobState state = JobState::kQueued;
  std::string robot_id;        ///< the robot doing it; empty when none
  std::string failure_reason;  ///< set when state is kFailed
  Time submitted_at;
  std::vector<Transition> history;  ///< oldest first; the first entry is the submission

  const std::string& id() const { return request.id; }
  bool operator==(const Job&) const = default;
};

/// A new job in state queued, its history the submission by the requester at time t. The
/// request's id must be set. Throws std::invalid_argument for an empty id or a non-finite t.
Job NewJob(JobRequest request, Time t);

/// Moves the job to `to` at time t and appends the transition to its history. `robot_id` is the
/// robot doing the job from then on: required for kAssigned, kept from the job when empty for
/// the driving and waiting states, and cleared on kQueued (the job is unassigned). Throws
/// std::invalid_argument naming the job, its state and `to` for a transition the state machine
/// does not have, and for an empty cause or actor name, a non-finite t, a t earlier than the last
/// transition's, or kAssigned without a robot.
const Transition& ApplyTransition(Job& job, JobState to, Time t, std::string cause, Actor actor,
                                  std::string robot_id = {});

/// Whether the patient or the load is on the robot: the job is in to_dropoff or at_dropoff, or it
/// was cancelled or failed from one of them.
bool LoadAboard(const Job& job);
/// Where the robot takes a cancelled job's patient or load: the pickup when LoadAboard (a patient
/// goes back to the bed bay they came from, material to where it was loaded), else std::nullopt
/// (the robot is free: it takes its next job or parks). docs/jobs.md.
std::optional<std::string> ReturnPlaceAfterCancel(const Job& job);

/// Checks a request before it is accepted, at time `now`. Throws std::invalid_argument with a
/// message for the first problem found, in this order:
/// - a malformed id (too long, characters other than those JobRequest::id allows);
/// - an empty requester;
/// - an unknown pickup or drop-off (the message names it and the closest places,
///   map::ClosestPlaces);
/// - pickup == dropoff;
/// - a non-finite earliest start or deadline, a deadline at or before `now` (already passed), an
///   earliest start after the deadline;
/// - a kind no robot in the fleet serves (`fleet_kinds`: the kinds of the fleet's robots).
void ValidateRequest(const JobRequest& request, const map::Facility& facility, Time now,
                     std::span<const RobotKind> fleet_kinds);

}  // namespace wardfleet::fleet
