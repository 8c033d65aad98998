#include "wardfleet/fleet/job.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>
#include <utility>

namespace wardfleet::fleet {
namespace {

// One table per enum, so that ToString and Parse cannot drift apart.
template <typename Enum, std::size_t N>
Enum ParseFrom(const std::array<std::pair<Enum, const char*>, N>& names, std::string_view text,
               const char* what) {
  for (const auto& [value, name] : names) {
    if (text == name) return value;
  }
  std::string expected;
  for (std::size_t i = 0; i < N; ++i) {
    expected += std::string(i == 0 ? "" : i + 1 == N ? " or " : ", ") + names[i].second;
  }
  throw std::invalid_argument("unknown " + std::string(what) + " '" + std::string(text) +
                              "' (expected " + expected + ")");
}

template <typename Enum, std::size_t N>
const char* NameOf(const std::array<std::pair<Enum, const char*>, N>& names, Enum value) {
  for (const auto& [v, name] : names) {
    if (v == value) return name;
  }
  return "?";
}

constexpr std::array<std::pair<JobKind, const char*>, 2> kJobKinds{{
    {JobKind::kPatientTransfer, "patient_transfer"},
    {JobKind::kMaterial, "material"},
}};
constexpr std::array<std::pair<Priority, const char*>, 3> kPriorities{{
    {Priority::kRoutine, "routine"},
    {Priority::kUrgent, "urgent"},
    {Priority::kStat, "stat"},
}};
constexpr std::array<std::pair<JobState, const char*>, 9> kStates{{
    {JobState::kQueued, "queued"},
    {JobState::kAssigned, "assigned"},
    {JobState::kToPickup, "to_pickup"},
    {JobState::kAtPickup, "at_pickup"},
    {JobState::kToDropoff, "to_dropoff"},
    {JobState::kAtDropoff, "at_dropoff"},
    {JobState::kCompleted, "completed"},
    {JobState::kFailed, "failed"},
    {JobState::kCancelled, "cancelled"},
}};
constexpr std::array<std::pair<ActorKind, const char*>, 3> kActorKinds{{
    {ActorKind::kRequester, "requester"},
    {ActorKind::kStaff, "staff"},
    {ActorKind::kSystem, "system"},
}};

bool DrivingOrWaiting(JobState s) {
  return s == JobState::kToPickup || s == JobState::kAtPickup || s == JobState::kToDropoff ||
         s == JobState::kAtDropoff;
}

bool CarriesLoad(JobState s) { return s == JobState::kToDropoff || s == JobState::kAtDropoff; }

std::string JobName(const Job& job) { return "job '" + job.id() + "'"; }

}  // namespace

const char* ToString(JobKind kind) { return NameOf(kJobKinds, kind); }
JobKind ParseJobKind(std::string_view text) { return ParseFrom(kJobKinds, text, "job kind"); }
RobotKind ServingRobotKind(JobKind kind) {
  return kind == JobKind::kPatientTransfer ? RobotKind::kBed : RobotKind::kCart;
}

const char* ToString(Priority priority) { return NameOf(kPriorities, priority); }
Priority ParsePriority(std::string_view text) { return ParseFrom(kPriorities, text, "priority"); }

const char* ToString(JobState state) { return NameOf(kStates, state); }
JobState ParseJobState(std::string_view text) { return ParseFrom(kStates, text, "job state"); }

const char* ToString(ActorKind kind) { return NameOf(kActorKinds, kind); }
ActorKind ParseActorKind(std::string_view text) {
  return ParseFrom(kActorKinds, text, "actor kind");
}

bool IsFinal(JobState state) {
  return state == JobState::kCompleted || state == JobState::kFailed ||
         state == JobState::kCancelled;
}

// The state machine of docs/jobs.md. Every unfinished state may fail or be cancelled; a job goes
// back to queued (to be given to another robot) only while nothing is aboard.
bool IsLegalTransition(JobState from, JobState to) {
  if (IsFinal(from)) return false;
  if (to == JobState::kFailed || to == JobState::kCancelled) return true;
  switch (from) {
    case JobState::kQueued:
      return to == JobState::kAssigned;
    case JobState::kAssigned:
      return to == JobState::kToPickup || to == JobState::kQueued;
    case JobState::kToPickup:
      return to == JobState::kAtPickup || to == JobState::kQueued;
    case JobState::kAtPickup:
      return to == JobState::kToDropoff || to == JobState::kQueued;
    case JobState::kToDropoff:
      return to == JobState::kAtDropoff;
    case JobState::kAtDropoff:
      return to == JobState::kCompleted;
    default:
      return false;
  }
}

Job NewJob(JobRequest request, Time t) {
  if (request.id.empty()) throw std::invalid_argument("NewJob: the request has no id");
  if (!std::isfinite(Seconds(t))) {
    throw std::invalid_argument("job '" + request.id + "': submission time " +
                                std::to_string(Seconds(t)) + " is not finite");
  }
  Job job;
  job.request = std::move(request);
  job.submitted_at = t;
  job.history.push_back(Transition{t, std::nullopt, JobState::kQueued, "submitted",
                                   Actor{ActorKind::kRequester, job.request.requester}, ""});
  return job;
}

const Transition& ApplyTransition(Job& job, JobState to, Time t, std::string cause, Actor actor,
                                  std::string robot_id) {
  if (!IsLegalTransition(job.state, to)) {
    throw std::invalid_argument(JobName(job) + " is " + ToString(job.state) + ": it cannot go to " +
                                ToString(to) + (IsFinal(job.state) ? " (it is finished)" : ""));
  }
  if (!std::isfinite(Seconds(t))) {
    throw std::invalid_argument(JobName(job) + ": transition time " + std::to_string(Seconds(t)) +
                                " is not finite");
  }
  if (!job.history.empty() && t < job.history.back().t) {
    throw std::invalid_argument(
        JobName(job) + ": transition to " + ToString(to) + " at t = " + std::to_string(Seconds(t)) +
        " s is before its last one at t = " + std::to_string(Seconds(job.history.back().t)) + " s");
  }
  if (cause.empty()) {
    throw std::invalid_argument(JobName(job) + ": transition to " + std::string(ToString(to)) +
                                " without a cause");
  }
  if (actor.name.empty()) {
    throw std::invalid_argument(JobName(job) + ": transition to " + std::string(ToString(to)) +
                                " without an actor name");
  }
  if (to == JobState::kAssigned && robot_id.empty()) {
    throw std::invalid_argument(JobName(job) + ": assigned without a robot");
  }
  if (to == JobState::kQueued) {
    robot_id.clear();
  } else if (robot_id.empty()) {
    robot_id = job.robot_id;
  }
  if (DrivingOrWaiting(to) && robot_id != job.robot_id) {
    throw std::invalid_argument(JobName(job) + ": " + ToString(to) + " by robot '" + robot_id +
                                "', but it is assigned to '" + job.robot_id + "'");
  }
  job.state = to;
  job.robot_id = robot_id;
  if (to == JobState::kFailed) job.failure_reason = cause;
  job.history.push_back(
      Transition{t, job.history.empty() ? std::nullopt : std::optional(job.history.back().to), to,
                 std::move(cause), std::move(actor), std::move(robot_id)});
  return job.history.back();
}

bool LoadAboard(const Job& job) {
  if (CarriesLoad(job.state)) return true;
  if (job.state != JobState::kCancelled && job.state != JobState::kFailed) return false;
  const Transition& last = job.history.back();
  return last.from.has_value() && CarriesLoad(*last.from);
}

std::optional<std::string> ReturnPlaceAfterCancel(const Job& job) {
  if (job.state != JobState::kCancelled || !LoadAboard(job)) return std::nullopt;
  return job.request.pickup;
}

void ValidateRequest(const JobRequest& request, const map::Facility& facility, Time now,
                     std::span<const RobotKind> fleet_kinds) {
  const std::string name = request.id.empty() ? "job request" : "job '" + request.id + "'";
  if (request.id.size() > 64) {
    throw std::invalid_argument(name + ": the id has " + std::to_string(request.id.size()) +
                                " characters (at most 64)");
  }
  const auto allowed = [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '-' ||
           c == '_' || c == '.' || c == ':';
  };
  if (const auto bad = std::find_if_not(request.id.begin(), request.id.end(), allowed);
      bad != request.id.end()) {
    throw std::invalid_argument(name +
                                ": the id may hold letters, digits, '-', '_', '.' and ':' "
                                "only, not '" +
                                std::string(1, *bad) + "'");
  }
  if (request.requester.empty()) throw std::invalid_argument(name + ": no requester");
  for (const auto& [role, place] :
       {std::pair{"pickup", &request.pickup}, std::pair{"drop-off", &request.dropoff}}) {
    try {
      map::RequirePlace(facility, *place);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(name + ": " + role + ": " + e.what());
    }
  }
  if (request.pickup == request.dropoff) {
    throw std::invalid_argument(name + ": pickup and drop-off are the same place '" +
                                request.pickup + "'");
  }
  for (const auto& [what, time] : {std::pair{"earliest start", &request.earliest_start},
                                   std::pair{"deadline", &request.deadline}}) {
    if (time->has_value() && !std::isfinite(Seconds(**time))) {
      throw std::invalid_argument(name + ": " + what + " " + std::to_string(Seconds(**time)) +
                                  " is not finite");
    }
  }
  if (request.deadline && *request.deadline <= now) {
    throw std::invalid_argument(
        name + ": the deadline t = " + std::to_string(Seconds(*request.deadline)) +
        " s has already passed (now t = " + std::to_string(Seconds(now)) + " s)");
  }
  if (request.earliest_start && request.deadline && *request.earliest_start > *request.deadline) {
    throw std::invalid_argument(
        name + ": the earliest start t = " + std::to_string(Seconds(*request.earliest_start)) +
        " s is after the deadline t = " + std::to_string(Seconds(*request.deadline)) + " s");
  }
  const RobotKind needed = ServingRobotKind(request.kind);
  if (std::find(fleet_kinds.begin(), fleet_kinds.end(), needed) == fleet_kinds.end()) {
    throw std::invalid_argument(name + ": no robot serves " + ToString(request.kind) +
                                " jobs (they need a " + ToString(needed) +
                                ", and the fleet has none)");
  }
}

}  // namespace wardfleet::fleet
