#pragma once
// The server's side of the job topics (docs/jobs.md, "The DDS interface"): JobRequests and
// JobCommands in, JobReplies and JobStatus out, around the fleet step's job lifecycle
// (fleet::Fleet::Apply). Internal to server/
// (serve_command.cpp, and bench/bench_jobs.cpp measures it).
//
// Not thread-safe, like the fleet it calls: the serve process calls it on its cycle thread
// only. A request is answered only after JobManager::Submit returned, i.e. after the job's commit
// to the store; a repeat of a request id gets the first answer again (a client that retries after
// a lost reply); a job id stored before gets the store's answer (JobStore::Submit's idempotency).

#include <cstdint>
#include <cstring>
#include <deque>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "wardfleet/fleet/fleet.hpp"
#include "wardfleet/fleet/job.hpp"
#include "wardfleet/proto/dds.hpp"

namespace wardfleet::server {

/// Seconds since the Unix epoch (UTC), the job clock (it survives a restart of the server).
double UnixNow();

/// Unix seconds as ISO 8601 UTC, to the second ("2026-12-14T08:30:00Z").
std::string FormatTimeUtc(double unix_seconds);

/// Copies `text` into a bounded IDL string, cut to fit (with "..." at the end when cut).
template <std::size_t N>
void SetText(char (&dst)[N], std::string_view text) {
  std::string s(text.substr(0, N - 1));
  if (text.size() > N - 1 && N > 4) s.replace(N - 4, 3, "...");
  std::memset(dst, 0, N);
  std::memcpy(dst, s.data(), s.size());
}
/// The text of a bounded IDL string (up to its first NUL).
template <std::size_t N>
std::string TextOf(const char (&src)[N]) {
  return std::string(src, strnlen(src, N));
}

wardfleet_msg_JobKind ToWire(fleet::JobKind kind);
wardfleet_msg_JobPriority ToWire(fleet::Priority priority);
wardfleet_msg_JobState ToWire(fleet::JobState state);
/// The inverses, for values that passed validation (Check).
fleet::JobKind FromWire(wardfleet_msg_JobKind kind);
fleet::Priority FromWire(wardfleet_msg_JobPriority priority);
fleet::JobState FromWire(wardfleet_msg_JobState state);

/// Which times of a request are offsets from the job's submission ("+45m"), not Unix times.
struct RelativeTimes {
  bool earliest_start = false;
  bool deadline = false;
};

/// The request a validated JobRequest carries; a relative time (earliest_start_relative,
/// deadline_relative) is resolved against `submitted_at` (Unix s): the time the job was first
/// submitted when its id is stored already, else now.
fleet::JobRequest RequestOf(const wardfleet_msg_JobRequest& m, double submitted_at);
/// Fills a JobRequest sample (request_id is the caller's); the times `relative` names are
/// offsets in s. Throws std::invalid_argument naming a field longer than the IDL's 64 characters.
void FillRequest(const fleet::JobRequest& request, const std::string& request_id,
                 wardfleet_msg_JobRequest& m, RelativeTimes relative = {});
/// Fills a JobStatus sample from a job.
void FillStatus(const fleet::Job& job, const std::string& server_id, wardfleet_msg_JobStatus& m);

class JobDesk {
 public:
  JobDesk(proto::Participant& participant, std::string server_id);

  /// The fleet whose job lifecycle takes the jobs (it must have one: Fleet::jobs()); nullptr: every
  /// request and command is refused with `refusal` (the store could not be opened, or the server
  /// has not recovered yet).
  void SetFleet(fleet::Fleet* fleet, std::string refusal = {});

  /// A robot online that the server has not yet localised (so not yet in the manager's fleet).
  struct Unlocalised {
    std::string id;
    fleet::RobotKind kind;
    std::string reason;  ///< why, for people: "no ISN has detected it", ...
  };
  /// The robots online but not yet localised, as of the cycle: a request refused because no robot
  /// of the fleet serves its kind names those of that kind, so that the refusal says robots
  /// exist but are not localised.
  void SetUnlocalised(std::vector<Unlocalised> robots) { unlocalised_ = std::move(robots); }

  /// Answers one validated request at `now` (the fleet's clock: Unix time).
  void OnRequest(const wardfleet_msg_JobRequest& m, fleet::Time now);
  /// Executes one validated command and answers it.
  void OnCommand(const wardfleet_msg_JobCommand& m, fleet::Time now);
  /// Answers a message that failed validation (whose request or command id was readable).
  void Reject(const std::string& request_id, const std::string& reason);

  /// Publishes the JobStatus of every job of the manager whose history changed since it was
  /// last published. Returns how many.
  int PublishChanged();
  /// Publishes one job's status (e.g. the store's unfinished jobs at start).
  void Publish(const fleet::Job& job);
  /// Publishes every alarm among the cycle's `events` as an open FleetAlarm at Unix time `now`,
  /// and closes each open alarm for a robot dead in the others' way whose robot is no longer so
  /// (removed from the floor, or reporting again). Returns how many samples it wrote.
  int PublishAlarms(const std::vector<fleet::FleetEvent>& events, fleet::Time now);

  long requests() const { return requests_; }
  long rejected() const { return rejected_; }

 private:
  void Answer(const wardfleet_msg_JobReply& reply);
  void Remember(const std::string& request_id, const wardfleet_msg_JobReply& reply);

  std::string server_id_;
  fleet::Fleet* fleet_ = nullptr;
  std::string refusal_;
  std::vector<Unlocalised> unlocalised_;
  proto::Writer<wardfleet_msg_JobReply> reply_writer_;
  proto::Writer<wardfleet_msg_JobStatus> status_writer_;
  proto::Writer<wardfleet_msg_FleetAlarm> alarm_writer_;
  long alarms_raised_ = 0;
  /// The open alarms for robots dead in the others' way, by robot: the sample as published.
  std::map<std::string, wardfleet_msg_FleetAlarm> in_the_way_;
  // Answers by request id, the newest kMaxRemembered (a retry after a lost reply).
  std::map<std::string, wardfleet_msg_JobReply> answered_;
  std::deque<std::string> answer_order_;
  std::map<std::string, std::size_t> published_;  // job id -> history length published
  long requests_ = 0;
  long rejected_ = 0;
  static constexpr std::size_t kMaxRemembered = 4096;
};

}  // namespace wardfleet::server
