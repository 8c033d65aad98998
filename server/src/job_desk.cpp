#include "wardfleet/server/job_desk.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <stdexcept>

#include "wardfleet/fleet/job_store.hpp"

namespace wardfleet::server {

double UnixNow() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

std::string FormatTimeUtc(double unix_seconds) {
  const auto t = static_cast<time_t>(std::floor(unix_seconds));
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

wardfleet_msg_JobKind ToWire(fleet::JobKind kind) {
  return kind == fleet::JobKind::kPatientTransfer ? wardfleet_msg_JOB_PATIENT_TRANSFER
                                                  : wardfleet_msg_JOB_MATERIAL;
}

wardfleet_msg_JobPriority ToWire(fleet::Priority priority) {
  switch (priority) {
    case fleet::Priority::kRoutine:
      return wardfleet_msg_PRIORITY_ROUTINE;
    case fleet::Priority::kUrgent:
      return wardfleet_msg_PRIORITY_URGENT;
    case fleet::Priority::kStat:
      return wardfleet_msg_PRIORITY_STAT;
  }
  return wardfleet_msg_PRIORITY_ROUTINE;
}

// The IDL's JobState enumerators are in the order of fleet::JobState.
wardfleet_msg_JobState ToWire(fleet::JobState state) {
  return static_cast<wardfleet_msg_JobState>(static_cast<int>(state));
}

fleet::JobKind FromWire(wardfleet_msg_JobKind kind) {
  return kind == wardfleet_msg_JOB_PATIENT_TRANSFER ? fleet::JobKind::kPatientTransfer
                                                    : fleet::JobKind::kMaterial;
}

fleet::Priority FromWire(wardfleet_msg_JobPriority priority) {
  switch (priority) {
    case wardfleet_msg_PRIORITY_URGENT:
      return fleet::Priority::kUrgent;
    case wardfleet_msg_PRIORITY_STAT:
      return fleet::Priority::kStat;
    default:
      return fleet::Priority::kRoutine;
  }
}

fleet::JobState FromWire(wardfleet_msg_JobState state) {
  return static_cast<fleet::JobState>(static_cast<int>(state));
}

static_assert(static_cast<int>(wardfleet_msg_JOB_CANCELLED) ==
              static_cast<int>(fleet::JobState::kCancelled));
static_assert(static_cast<int>(wardfleet_msg_JOB_AT_DROPOFF) ==
              static_cast<int>(fleet::JobState::kAtDropoff));

fleet::JobRequest RequestOf(const wardfleet_msg_JobRequest& m, double submitted_at) {
  fleet::JobRequest r;
  r.id = TextOf(m.job_id);
  r.kind = FromWire(m.kind);
  r.priority = FromWire(m.priority);
  r.requester = TextOf(m.requester);
  r.pickup = TextOf(m.pickup);
  r.dropoff = TextOf(m.dropoff);
  if (m.has_earliest_start) {
    r.earliest_start =
        fleet::TimeAt(m.earliest_start + (m.earliest_start_relative ? submitted_at : 0.0));
  }
  if (m.has_deadline) {
    r.deadline = fleet::TimeAt(m.deadline + (m.deadline_relative ? submitted_at : 0.0));
  }
  return r;
}

namespace {

// A field of at most 64 characters, else std::invalid_argument naming it.
void SetField(char (&dst)[proto::kMaxIdLength + 1], const std::string& value, const char* name) {
  if (value.size() > proto::kMaxIdLength) {
    throw std::invalid_argument(std::string(name) + " '" + value + "' has " +
                                std::to_string(value.size()) + " characters (at most 64)");
  }
  SetText(dst, value);
}

std::string ActorText(const fleet::Actor& a) {
  return std::string(fleet::ToString(a.kind)) + ":" + a.name;
}

}  // namespace

void FillRequest(const fleet::JobRequest& r, const std::string& request_id,
                 wardfleet_msg_JobRequest& m, RelativeTimes relative) {
  SetField(m.request_id, request_id, "request id");
  SetField(m.job_id, r.id, "--id");
  m.kind = ToWire(r.kind);
  m.priority = ToWire(r.priority);
  SetField(m.requester, r.requester, "--requester");
  SetField(m.pickup, r.pickup, "--from");
  SetField(m.dropoff, r.dropoff, "--to");
  m.has_earliest_start = r.earliest_start.has_value();
  m.earliest_start = r.earliest_start ? fleet::Seconds(*r.earliest_start) : 0.0;
  m.has_deadline = r.deadline.has_value();
  m.deadline = r.deadline ? fleet::Seconds(*r.deadline) : 0.0;
  m.earliest_start_relative = relative.earliest_start && r.earliest_start.has_value();
  m.deadline_relative = relative.deadline && r.deadline.has_value();
}

void FillStatus(const fleet::Job& job, const std::string& server_id, wardfleet_msg_JobStatus& m) {
  m = wardfleet_msg_JobStatus{};
  SetText(m.job_id, job.id());
  SetText(m.server_id, server_id);
  m.kind = ToWire(job.request.kind);
  m.priority = ToWire(job.request.priority);
  m.state = ToWire(job.state);
  SetText(m.robot_id, job.robot_id);
  SetText(m.pickup, job.request.pickup);
  SetText(m.dropoff, job.request.dropoff);
  SetText(m.requester, job.request.requester);
  SetText(m.failure_reason, job.failure_reason);
  m.submitted_at = fleet::Seconds(job.submitted_at);
  m.has_earliest_start = job.request.earliest_start.has_value();
  m.earliest_start = job.request.earliest_start ? fleet::Seconds(*job.request.earliest_start) : 0.0;
  m.has_deadline = job.request.deadline.has_value();
  m.deadline = job.request.deadline ? fleet::Seconds(*job.request.deadline) : 0.0;
  if (!job.history.empty()) {
    const fleet::Transition& last = job.history.back();
    m.last_transition_at = fleet::Seconds(last.t);
    SetText(m.last_cause, last.cause);
    SetText(m.last_actor, ActorText(last.actor));
  } else {
    m.last_transition_at = fleet::Seconds(job.submitted_at);
  }
  m.transitions = static_cast<uint32_t>(job.history.size());
}

JobDesk::JobDesk(proto::Participant& participant, std::string server_id)
    : server_id_(std::move(server_id)),
      reply_writer_(participant, proto::Topic::kJobReply),
      status_writer_(participant, proto::Topic::kJobStatus),
      alarm_writer_(participant, proto::Topic::kFleetAlarm) {}

void JobDesk::SetFleet(fleet::Fleet* fleet, std::string refusal) {
  fleet_ = fleet != nullptr && fleet->jobs() != nullptr ? fleet : nullptr;
  refusal_ = std::move(refusal);
}

void JobDesk::Answer(const wardfleet_msg_JobReply& reply) {
  if (!reply_writer_.Write(reply)) {
    spdlog::error("event=write_failed type=JobReply request={}", TextOf(reply.request_id));
  }
}

void JobDesk::Remember(const std::string& request_id, const wardfleet_msg_JobReply& reply) {
  if (answered_.emplace(request_id, reply).second) answer_order_.push_back(request_id);
  while (answer_order_.size() > kMaxRemembered) {
    answered_.erase(answer_order_.front());
    answer_order_.pop_front();
  }
}

void JobDesk::Reject(const std::string& request_id, const std::string& reason) {
  wardfleet_msg_JobReply reply{};
  SetText(reply.request_id, request_id);
  reply.accepted = false;
  SetText(reply.reason, reason);
  ++rejected_;
  Answer(reply);
}

void JobDesk::OnRequest(const wardfleet_msg_JobRequest& m, fleet::Time at) {
  const double now = fleet::Seconds(at);
  const std::string request_id = TextOf(m.request_id);
  if (const auto it = answered_.find(request_id); it != answered_.end()) {
    Answer(it->second);  // a retry: the first answer again
    return;
  }
  ++requests_;
  wardfleet_msg_JobReply reply{};
  SetText(reply.request_id, request_id);
  // Relative times count from the job's first submission: a retry resolves them alike.
  double submitted_at = now;
  if (fleet_ != nullptr && (m.earliest_start_relative || m.deadline_relative)) {
    if (const std::optional<fleet::Job> stored = fleet_->jobs()->FindJob(TextOf(m.job_id))) {
      submitted_at = fleet::Seconds(stored->submitted_at);
    }
  }
  const fleet::JobRequest request = RequestOf(m, submitted_at);
  SetText(reply.job_id, request.id);
  if (fleet_ == nullptr) {
    reply.accepted = false;
    SetText(reply.reason, refusal_);
  } else {
    const fleet::ActionResult r = fleet_->Apply(fleet::SubmitJob{request}, at);
    reply.accepted = r.ok();
    if (r.ok()) {
      reply.created = r.created;
      SetText(reply.job_id, r.job->id());
      reply.state = ToWire(r.job->state);
      SetText(reply.reason, r.created ? "stored" : "a repeat of the stored job");
      spdlog::info("event=job_accepted job={} request={} created={} kind={} from={} to={}",
                   r.job->id(), request_id, r.created, fleet::ToString(request.kind),
                   request.pickup, request.dropoff);
    } else if (r.outcome == fleet::ActionResult::Outcome::kRefused) {
      std::string why = r.error;
      // The job clock is Unix seconds: say the times of a passed deadline as people read them.
      if (request.deadline && fleet::Seconds(*request.deadline) <= now &&
          why.find("has already passed") != std::string::npos) {
        why += " [deadline " + FormatTimeUtc(fleet::Seconds(*request.deadline)) + ", now " +
               FormatTimeUtc(now) + "]";
      }
      // No robot of the kind in the fleet, but some online that are not yet localised: say so.
      const fleet::RobotKind needed = fleet::ServingRobotKind(request.kind);
      const auto& robots = fleet_->jobs()->robots();
      const bool in_fleet = std::any_of(robots.begin(), robots.end(),
                                        [&](const auto& rb) { return rb.second.kind == needed; });
      std::string waiting;
      for (const Unlocalised& u : unlocalised_) {
        if (u.kind != needed || in_fleet) continue;
        waiting += (waiting.empty() ? "" : "; ") + u.id + ": " + u.reason;
      }
      if (!waiting.empty()) {
        why += ". Robots of that kind are online but not localised yet (" + waiting + ")";
      }
      SetText(reply.reason, why);
    } else {
      SetText(reply.reason, r.error);
      spdlog::error("event=store_failed request={} what=\"{}\"", request_id, r.error);
    }
  }
  if (!reply.accepted) {
    ++rejected_;
    spdlog::info("event=job_rejected request={} reason=\"{}\"", request_id, TextOf(reply.reason));
  }
  // A refusal because the store failed is not remembered: a retry may find it writable.
  if (reply.accepted || fleet_ != nullptr) Remember(request_id, reply);
  Answer(reply);
}

void JobDesk::OnCommand(const wardfleet_msg_JobCommand& m, fleet::Time at) {
  const std::string command_id = TextOf(m.command_id);
  if (const auto it = answered_.find(command_id); it != answered_.end()) {
    Answer(it->second);
    return;
  }
  wardfleet_msg_JobReply reply{};
  SetText(reply.request_id, command_id);
  const std::string target = TextOf(m.target);
  const fleet::Actor actor{fleet::ActorKind::kStaff, TextOf(m.actor)};
  if (fleet_ == nullptr) {
    SetText(reply.reason, refusal_);
    Answer(reply);
    return;
  }
  fleet::FleetAction action;
  switch (m.kind) {
    case wardfleet_msg_COMMAND_CANCEL:
      action = fleet::CancelJob{target, actor};
      break;
    case wardfleet_msg_COMMAND_CONFIRM:
      action = fleet::ConfirmJob{target, actor};
      break;
    case wardfleet_msg_COMMAND_PAUSE:
      action = fleet::PauseRobot{target};
      break;
    case wardfleet_msg_COMMAND_RESUME:
      action = fleet::ResumeRobot{target};
      break;
    case wardfleet_msg_COMMAND_REMOVED:
      action = fleet::RemovedFromFloor{target, actor};
      break;
    case wardfleet_msg_COMMAND_EMERGENCY_STOP:
      action = fleet::StopRobots{target};
      break;
    case wardfleet_msg_COMMAND_RELEASE_EMERGENCY:
      action = fleet::ReleaseRobots{};
      break;
    default:  // (Check refuses it before: an IDL value this server does not know)
      SetText(reply.reason, "unknown command kind " + std::to_string(static_cast<int>(m.kind)));
      Answer(reply);
      return;
  }
  const fleet::ActionResult r = fleet_->Apply(action, at);
  if (r.ok()) {
    std::string what;
    switch (m.kind) {
      case wardfleet_msg_COMMAND_CANCEL:
      case wardfleet_msg_COMMAND_CONFIRM:
        SetText(reply.job_id, r.job->id());
        reply.state = ToWire(r.job->state);
        what = r.job->history.empty() ? fleet::ToString(r.job->state) : r.job->history.back().cause;
        break;
      case wardfleet_msg_COMMAND_PAUSE:
        what = "robot " + target + " paused";
        break;
      case wardfleet_msg_COMMAND_RESUME:
        what = "robot " + target + " resumed";
        break;
      case wardfleet_msg_COMMAND_REMOVED:
        what = "robot " + target + " removed from the floor";
        break;
      case wardfleet_msg_COMMAND_EMERGENCY_STOP:
      case wardfleet_msg_COMMAND_RELEASE_EMERGENCY:
        what =
            std::string(m.kind == wardfleet_msg_COMMAND_EMERGENCY_STOP ? "stopped" : "released") +
            ":";
        for (const auto& robot : r.robots) what += " " + robot;
        if (r.robots.empty()) what += " no robot";
        break;
    }
    reply.accepted = true;
    SetText(reply.reason, what);
    spdlog::info("event=job_command command={} kind={} target={} actor={} result=\"{}\"",
                 command_id, static_cast<int>(m.kind), target, actor.name, what);
  } else {
    reply.accepted = false;
    SetText(reply.job_id, target);
    SetText(reply.reason, r.error);
    if (r.outcome == fleet::ActionResult::Outcome::kStoreFailed) {
      spdlog::error("event=store_failed command={} what=\"{}\"", command_id, r.error);
    }
  }
  Remember(command_id, reply);
  Answer(reply);
}

void JobDesk::Publish(const fleet::Job& job) {
  proto::Sample<wardfleet_msg_JobStatus> s(proto::Topic::kJobStatus);
  FillStatus(job, server_id_, *s);
  if (!status_writer_.Write(*s)) {
    spdlog::error("event=write_failed type=JobStatus job={}", job.id());
    return;
  }
  published_[job.id()] = job.history.size();
}

int JobDesk::PublishAlarms(const std::vector<fleet::FleetEvent>& events, fleet::Time at) {
  const double now = fleet::Seconds(at);
  int written = 0;
  auto write = [&](const wardfleet_msg_FleetAlarm& m) {
    if (alarm_writer_.Write(m)) {
      ++written;
    } else {
      spdlog::error("event=write_failed type=FleetAlarm alarm={}", TextOf(m.alarm_id));
    }
  };
  for (const fleet::FleetEvent& e : events) {
    if (!e.alarm) continue;
    wardfleet_msg_FleetAlarm m{};
    SetText(m.alarm_id, server_id_ + "/" + std::to_string(++alarms_raised_));
    SetText(m.server_id, server_id_);
    m.raised_at = now;
    SetText(m.robot_id, e.robot_id);
    SetText(m.job_id, e.job_id);
    SetText(m.what, fleet::Describe(e));
    m.open = true;
    write(m);
    if (e.in_the_way) in_the_way_[e.robot_id] = m;
  }
  if (fleet_ == nullptr) return written;
  const auto& robots = fleet_->jobs()->robots();
  for (auto it = in_the_way_.begin(); it != in_the_way_.end();) {
    const auto robot = robots.find(it->first);
    if (robot != robots.end() && robot->second.stranded_since) {
      ++it;
      continue;
    }
    wardfleet_msg_FleetAlarm& m = it->second;
    m.open = false;
    m.closed_at = now;
    const bool removed = robot != robots.end() && robot->second.removed;
    SetText(m.closed_by, removed ? "removed from the floor" : "the robot reports again");
    write(m);
    it = in_the_way_.erase(it);
  }
  return written;
}

int JobDesk::PublishChanged() {
  if (fleet_ == nullptr) return 0;
  int n = 0;
  for (const auto& [id, job] : fleet_->jobs()->jobs()) {
    const auto it = published_.find(id);
    if (it != published_.end() && it->second == job.history.size()) continue;
    Publish(job);
    ++n;
  }
  return n;
}

}  // namespace wardfleet::server
