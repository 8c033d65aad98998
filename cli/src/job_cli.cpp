#include "job_cli.hpp"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "map_commands.hpp"
#include "wardfleet/fleet/job.hpp"
#include "wardfleet/proto/dds.hpp"
#include "wardfleet/proto/json_output.hpp"
#include "wardfleet/server/job_desk.hpp"
#include "wardfleet/server/validation.hpp"

namespace wardfleet::cli {

using server::Check;
using server::FillRequest;
using server::FormatTimeUtc;
using server::FromWire;
using server::RelativeTimes;
using server::TextOf;
using server::UnixNow;

namespace {

using Clock = std::chrono::steady_clock;

std::atomic<bool> g_jobs_stop{false};
extern "C" void OnJobsSignal(int) { g_jobs_stop.store(true); }

void Error(const std::string& message) {
  std::fprintf(stderr, "wardfleet: error: %s\n", message.c_str());
}

std::string NoServer(std::uint32_t domain, double timeout) {
  char buf[160];
  std::snprintf(buf, sizeof buf,
                "no server answering on domain %u within %g s (is wardfleet serve --domain %u "
                "running?)",
                domain, timeout, domain);
  return buf;
}

std::string WhoAmI(const std::string& given) {
  if (!given.empty()) return given;
  const char* user = std::getenv("USER");
  return user != nullptr && *user != '\0' ? user : "cli";
}

// A request id unique to this process and call.
std::string RequestId(const char* what) {
  char host[32] = {};
  gethostname(host, sizeof host - 1);
  const auto ns = std::chrono::system_clock::now().time_since_epoch().count();
  char buf[64];
  std::snprintf(buf, sizeof buf, "%s-%.20s-%d-%lld", what, host, static_cast<int>(getpid()),
                static_cast<long long>(ns % 1000000000000LL));
  return buf;
}

bool Sleep(Clock::time_point until) {
  while (Clock::now() < until) {
    if (g_jobs_stop.load()) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return true;
}

const char* StateName(wardfleet_msg_JobState s) { return fleet::ToString(FromWire(s)); }

nlohmann::ordered_json ReplyJson(const wardfleet_msg_JobReply& r) {
  nlohmann::ordered_json j;
  j["accepted"] = r.accepted;
  j["job_id"] = TextOf(r.job_id);
  if (r.accepted) {
    j["state"] = StateName(r.state);
    j["created"] = r.created;
  }
  j["reason"] = TextOf(r.reason);
  j["request_id"] = TextOf(r.request_id);
  return j;
}

// Sends one message (a JobRequest or a JobCommand) and waits for its JobReply: std::nullopt when
// no server answered within the timeout. The message is sent again every second with the same id
// (the server answers a repeat with its first answer).
template <class Msg>
std::optional<wardfleet_msg_JobReply> Ask(std::uint32_t domain, proto::Topic topic, const Msg& msg,
                                          const std::string& request_id, double timeout) {
  proto::Participant participant(domain);
  proto::Reader<wardfleet_msg_JobReply> replies(participant, proto::Topic::kJobReply);
  proto::Writer<Msg> writer(participant, topic);
  proto::WaitSet waitset(participant);
  waitset.Attach(replies.ReadCondition(), 1);
  const auto end = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                      std::chrono::duration<double>(timeout));
  // A server's reader of the requests, and its writer of the replies: both matched, else what is
  // written now could be lost (the topics are volatile).
  while (writer.MatchedReaders() == 0 || replies.MatchedWriters() == 0) {
    if (Clock::now() > end || !Sleep(Clock::now() + std::chrono::milliseconds(10))) {
      return std::nullopt;
    }
  }
  auto next_send = Clock::now();
  std::optional<wardfleet_msg_JobReply> answer;
  while (!answer) {
    const auto now = Clock::now();
    if (now > end || g_jobs_stop.load()) return std::nullopt;
    if (now >= next_send) {
      if (!writer.Write(msg)) throw std::runtime_error("writing the request failed");
      next_send = now + std::chrono::seconds(1);
    }
    waitset.Wait(std::min(next_send, end) - Clock::now());
    replies.Take([&](const wardfleet_msg_JobReply& r, const dds_sample_info_t&) {
      if (Check(r)) return;  // malformed: not an answer
      if (TextOf(r.request_id) == request_id) answer = r;
    });
  }
  return answer;
}

// Sends the request or command, waits for the reply and reports it: the exit status, and the
// reply as JSON (with `json`) or, when accepted, `on_accepted`'s line.
template <class Msg>
int AskAndReport(std::uint32_t domain, proto::Topic topic, const Msg& msg, const std::string& id,
                 double timeout, bool json, const std::string& rejected_prefix,
                 const std::function<void(const wardfleet_msg_JobReply&)>& on_accepted) {
  std::signal(SIGINT, OnJobsSignal);
  std::optional<wardfleet_msg_JobReply> reply;
  try {
    reply = Ask(domain, topic, msg, id, timeout);
  } catch (const std::exception& e) {
    Error(std::string("DDS: ") + e.what());
    return 1;
  }
  if (!reply) {
    if (json) {
      std::printf("%s\n",
                  proto::DumpJson(nlohmann::ordered_json{{"accepted", false},
                                                         {"reason", NoServer(domain, timeout)}})
                      .c_str());
    }
    Error(NoServer(domain, timeout));
    return kExitNoServer;
  }
  if (json) std::printf("%s\n", proto::DumpJson(ReplyJson(*reply)).c_str());
  if (!reply->accepted) {
    Error(rejected_prefix + "rejected: " + TextOf(reply->reason));
    return kExitBadInput;
  }
  if (!json) on_accepted(*reply);
  return 0;
}

}  // namespace

double ParseTime(const std::string& text, double now) {
  auto bad = [&](const std::string& why) {
    return std::invalid_argument("'" + text + "': " + why +
                                 " (ISO 8601 like 2026-12-14T08:30:00Z or +01:00, or relative "
                                 "like +30m, +2h, +90s)");
  };
  if (text.empty()) throw bad("empty");
  if (text[0] == '+' || text[0] == '-') {
    std::size_t used = 0;
    double n = 0.0;
    try {
      n = std::stod(text.substr(1), &used);
    } catch (const std::exception&) {
      throw bad("not a number after the sign");
    }
    const std::string unit = text.substr(1 + used);
    double scale = 0.0;
    if (unit == "s")
      scale = 1.0;
    else if (unit == "m")
      scale = 60.0;
    else if (unit == "h")
      scale = 3600.0;
    else if (unit == "d")
      scale = 86400.0;
    else
      throw bad("the unit must be s, m, h or d");
    if (!std::isfinite(n) || n < 0) throw bad("not a finite amount");
    return now + (text[0] == '-' ? -1.0 : 1.0) * n * scale;
  }
  int y, mo, d, h, mi;
  char sep;
  int used = 0;
  if (std::sscanf(text.c_str(), "%4d-%2d-%2d%c%2d:%2d%n", &y, &mo, &d, &sep, &h, &mi, &used) != 6 ||
      (sep != 'T' && sep != 't' && sep != ' ')) {
    throw bad("not a time");
  }
  std::size_t i = static_cast<std::size_t>(used);
  double seconds = 0.0;
  if (i < text.size() && text[i] == ':') {
    std::size_t n = 0;
    try {
      seconds = std::stod(text.substr(i + 1), &n);
    } catch (const std::exception&) {
      throw bad("bad seconds");
    }
    if (text[i + 1] == '+' || text[i + 1] == '-') throw bad("bad seconds");
    i += 1 + n;
  }
  if (mo < 1 || mo > 12 || d < 1 || d > 31 || h > 23 || mi > 59 ||
      !(seconds >= 0 && seconds < 61)) {
    throw bad("a field is out of range");
  }
  double offset = 0.0;
  const std::string zone = text.substr(i);
  if (zone == "Z" || zone == "z") {
    offset = 0.0;
  } else if (!zone.empty() && (zone[0] == '+' || zone[0] == '-')) {
    int oh = 0, om = 0;
    if (std::sscanf(zone.c_str() + 1, "%2d:%2d", &oh, &om) != 2 &&
        !(zone.size() == 5 && std::sscanf(zone.c_str() + 1, "%2d%2d", &oh, &om) == 2) &&
        !(zone.size() == 3 && std::sscanf(zone.c_str() + 1, "%2d", &oh) == 1)) {
      throw bad("bad UTC offset");
    }
    if (oh > 23 || om > 59) throw bad("bad UTC offset");
    offset = (zone[0] == '-' ? -1.0 : 1.0) * (oh * 3600.0 + om * 60.0);
  } else {
    throw bad("no time zone: end with Z or an offset such as +01:00");
  }
  std::tm tm{};
  tm.tm_year = y - 1900;
  tm.tm_mon = mo - 1;
  tm.tm_mday = d;
  tm.tm_hour = h;
  tm.tm_min = mi;
  const time_t t = timegm(&tm);
  return static_cast<double>(t) + seconds - offset;
}

std::string FormatTime(double unix_seconds) { return FormatTimeUtc(unix_seconds); }

int Dispatch(const DispatchOptions& o) {
  fleet::JobRequest request;
  RelativeTimes relative;
  const double now = UnixNow();
  try {
    request.kind =
        o.kind == "transfer" ? fleet::JobKind::kPatientTransfer : fleet::JobKind::kMaterial;
    try {
      request.priority = fleet::ParsePriority(o.priority);
    } catch (const std::invalid_argument&) {
      throw std::invalid_argument("--priority '" + o.priority + "': not routine, urgent or stat");
    }
    request.id = o.id;
    request.requester = WhoAmI(o.requester);
    request.pickup = o.from;
    request.dropoff = o.to;
    // A relative time ("+45m") goes as an offset that the server resolves at the job's first
    // submission, so that the same command sent again is a repeat (docs/jobs.md).
    const auto is_relative = [](const std::string& t) {
      return !t.empty() && (t[0] == '+' || t[0] == '-');
    };
    if (!o.earliest.empty()) {
      try {
        relative.earliest_start = is_relative(o.earliest);
        request.earliest_start =
            fleet::TimeAt(ParseTime(o.earliest, relative.earliest_start ? 0.0 : now));
      } catch (const std::invalid_argument& e) {
        throw std::invalid_argument(std::string("--earliest ") + e.what());
      }
    }
    if (!o.deadline.empty()) {
      try {
        relative.deadline = is_relative(o.deadline);
        request.deadline = fleet::TimeAt(ParseTime(o.deadline, relative.deadline ? 0.0 : now));
      } catch (const std::invalid_argument& e) {
        throw std::invalid_argument(std::string("--deadline ") + e.what());
      }
    }
  } catch (const std::invalid_argument& e) {
    Error(e.what());
    return kExitBadInput;
  }
  if (!(o.timeout > 0) || !std::isfinite(o.timeout)) {
    Error("--timeout " + std::to_string(o.timeout) + ": must be positive");
    return kExitBadInput;
  }
  const std::string request_id = RequestId("req");
  proto::Sample<wardfleet_msg_JobRequest> msg(proto::Topic::kJobRequest);
  try {
    FillRequest(request, request_id, *msg, relative);
  } catch (const std::invalid_argument& e) {
    Error(e.what());
    return kExitBadInput;
  }
  return AskAndReport(o.domain, proto::Topic::kJobRequest, *msg, request_id, o.timeout, o.json, "",
                      [](const wardfleet_msg_JobReply& reply) {
                        std::printf("accepted job %s (%s%s)\n", TextOf(reply.job_id).c_str(),
                                    StateName(reply.state),
                                    reply.created ? "" : "; a repeat: the stored job, unchanged");
                      });
}

int RunJobCommand(const JobCommandOptions& o) {
  if (!(o.timeout > 0) || !std::isfinite(o.timeout)) {
    Error("--timeout " + std::to_string(o.timeout) + ": must be positive");
    return kExitBadInput;
  }
  const std::string command_id = RequestId(o.command.c_str());
  proto::Sample<wardfleet_msg_JobCommand> msg(proto::Topic::kJobCommand);
  try {
    proto::SetId(msg->command_id, command_id);
    const std::map<std::string, wardfleet_msg_JobCommandKind> kinds{
        {"cancel", wardfleet_msg_COMMAND_CANCEL},
        {"confirm", wardfleet_msg_COMMAND_CONFIRM},
        {"pause", wardfleet_msg_COMMAND_PAUSE},
        {"resume", wardfleet_msg_COMMAND_RESUME},
        {"removed", wardfleet_msg_COMMAND_REMOVED},
        {"estop", wardfleet_msg_COMMAND_EMERGENCY_STOP},
        {"release", wardfleet_msg_COMMAND_RELEASE_EMERGENCY}};
    msg->kind = kinds.at(o.command);
    proto::SetId(msg->actor, WhoAmI(o.by));
    proto::SetId(msg->target, o.job);
  } catch (const std::invalid_argument& e) {
    Error(e.what());
    return kExitBadInput;
  }
  return AskAndReport(
      o.domain, proto::Topic::kJobCommand, *msg, command_id, o.timeout, o.json,
      o.command + (o.job.empty() ? "" : " " + o.job) + ": ",
      [&](const wardfleet_msg_JobReply& reply) {
        if (o.command == "cancel" || o.command == "confirm") {
          std::printf("%s job %s: %s (%s)\n", o.command == "cancel" ? "cancelled" : "confirmed",
                      o.job.c_str(), StateName(reply.state), TextOf(reply.reason).c_str());
        } else {
          std::printf("%s\n", TextOf(reply.reason).c_str());
        }
      });
}

namespace {

nlohmann::ordered_json StatusJson(const wardfleet_msg_JobStatus& s) {
  nlohmann::ordered_json j;
  j["id"] = TextOf(s.job_id);
  j["kind"] = fleet::ToString(FromWire(s.kind));
  j["priority"] = fleet::ToString(FromWire(s.priority));
  j["state"] = StateName(s.state);
  j["robot"] = TextOf(s.robot_id);
  j["pickup"] = TextOf(s.pickup);
  j["dropoff"] = TextOf(s.dropoff);
  j["requester"] = TextOf(s.requester);
  j["failure_reason"] = TextOf(s.failure_reason);
  j["submitted_at"] = FormatTime(s.submitted_at);
  j["earliest_start"] = s.has_earliest_start ? nlohmann::ordered_json(FormatTime(s.earliest_start))
                                             : nlohmann::ordered_json(nullptr);
  j["deadline"] = s.has_deadline ? nlohmann::ordered_json(FormatTime(s.deadline))
                                 : nlohmann::ordered_json(nullptr);
  j["last_transition_at"] = FormatTime(s.last_transition_at);
  j["last_cause"] = TextOf(s.last_cause);
  j["last_actor"] = TextOf(s.last_actor);
  j["transitions"] = s.transitions;
  j["server_id"] = TextOf(s.server_id);
  return j;
}

void PrintRow(const wardfleet_msg_JobStatus& s) {
  std::printf("%-20s %-16s %-7s %-10s %-10s %-18s %-18s %-20s %s (%s)\n", TextOf(s.job_id).c_str(),
              fleet::ToString(FromWire(s.kind)), fleet::ToString(FromWire(s.priority)),
              StateName(s.state), s.robot_id[0] ? TextOf(s.robot_id).c_str() : "-",
              TextOf(s.pickup).c_str(), TextOf(s.dropoff).c_str(),
              FormatTime(s.last_transition_at).c_str(), TextOf(s.last_cause).c_str(),
              TextOf(s.last_actor).c_str());
}

void PrintHeader() {
  std::printf("%-20s %-16s %-7s %-10s %-10s %-18s %-18s %-20s %s\n", "job", "kind", "prio", "state",
              "robot", "pickup", "dropoff", "since", "last (who)");
}

}  // namespace

namespace {

// Reads a transient-local topic the server writes: waits up to `timeout` for its writer (else
// "no server answering"), reads its history until it has been quiet for 0.3 s (at least 0.5 s),
// calls `list` once with every instance by key, and with `watch` calls `change` with every later
// sample until Ctrl-C. A sample that `replaces` says is older than the one held is dropped.
template <typename Msg>
int ReadServerTopic(std::uint32_t domain, proto::Topic topic, double timeout, bool watch,
                    const std::function<std::string(const Msg&)>& key,
                    const std::function<bool(const Msg& sample, const Msg& held)>& replaces,
                    const std::function<void(const std::map<std::string, Msg>&)>& list,
                    const std::function<void(const Msg&)>& change) {
  if (!(timeout > 0) || !std::isfinite(timeout)) {
    Error("--timeout " + std::to_string(timeout) + ": must be positive");
    return kExitBadInput;
  }
  std::signal(SIGINT, OnJobsSignal);
  std::signal(SIGTERM, OnJobsSignal);
  try {
    proto::Participant participant(domain);
    proto::Reader<Msg> reader(participant, topic);
    proto::WaitSet waitset(participant);
    waitset.Attach(reader.ReadCondition(), 1);
    std::map<std::string, Msg> held;  // by key, in key order
    auto take = [&](bool report) {
      reader.Take([&](const Msg& m, const dds_sample_info_t&) {
        if (Check(m)) return;
        const std::string k = key(m);
        const auto it = held.find(k);
        if (it != held.end() && !replaces(m, it->second)) return;
        held[k] = m;
        if (report) {
          change(m);
          std::fflush(stdout);
        }
      });
    };
    const auto start = Clock::now();
    const auto end =
        start + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(timeout));
    while (reader.MatchedWriters() == 0) {
      if (Clock::now() > end || !Sleep(Clock::now() + std::chrono::milliseconds(10))) {
        Error(NoServer(domain, timeout));
        return kExitNoServer;
      }
    }
    // The writer's history (transient local) arrives just after the match: read until it has
    // been quiet for 0.3 s (at least 0.5 s in all).
    auto quiet_since = Clock::now();
    std::size_t seen = 0;
    const auto matched = Clock::now();
    while (Clock::now() - quiet_since < std::chrono::milliseconds(300) ||
           Clock::now() - matched < std::chrono::milliseconds(500)) {
      waitset.Wait(std::chrono::milliseconds(50));
      take(false);
      if (held.size() != seen) {
        seen = held.size();
        quiet_since = Clock::now();
      }
      if (g_jobs_stop.load()) break;
    }
    list(held);
    std::fflush(stdout);
    if (!watch) return 0;
    while (!g_jobs_stop.load()) {
      waitset.Wait(std::chrono::milliseconds(200));
      take(true);
    }
    return 0;
  } catch (const std::exception& e) {
    Error(std::string("DDS: ") + e.what());
    return 1;
  }
}

nlohmann::ordered_json AlarmJson(const wardfleet_msg_FleetAlarm& a) {
  nlohmann::ordered_json j;
  j["id"] = TextOf(a.alarm_id);
  j["open"] = static_cast<bool>(a.open);
  j["raised_at"] = FormatTime(a.raised_at);
  j["robot"] = TextOf(a.robot_id);
  j["job"] = TextOf(a.job_id);
  j["what"] = TextOf(a.what);
  j["closed_at"] =
      a.open ? nlohmann::ordered_json(nullptr) : nlohmann::ordered_json(FormatTime(a.closed_at));
  j["closed_by"] = TextOf(a.closed_by);
  j["server_id"] = TextOf(a.server_id);
  return j;
}

void PrintAlarm(const wardfleet_msg_FleetAlarm& a) {
  std::printf("%-24s %-6s %-20s %-10s %-14s %s", TextOf(a.alarm_id).c_str(),
              a.open ? "open" : "closed", FormatTime(a.raised_at).c_str(),
              a.robot_id[0] ? TextOf(a.robot_id).c_str() : "-",
              a.job_id[0] ? TextOf(a.job_id).c_str() : "-", TextOf(a.what).c_str());
  if (!a.open) {
    std::printf(" [closed %s: %s]", FormatTime(a.closed_at).c_str(), TextOf(a.closed_by).c_str());
  }
  std::printf("\n");
}

}  // namespace

int Jobs(const JobsOptions& o) {
  return ReadServerTopic<wardfleet_msg_JobStatus>(
      o.domain, proto::Topic::kJobStatus, o.timeout, o.watch,
      [](const wardfleet_msg_JobStatus& s) { return TextOf(s.job_id); },
      [](const wardfleet_msg_JobStatus& s, const wardfleet_msg_JobStatus& held) {
        return s.transitions >= held.transitions;
      },
      [&](const std::map<std::string, wardfleet_msg_JobStatus>& jobs) {
        if (o.json && !o.watch) {
          nlohmann::ordered_json all = nlohmann::ordered_json::array();
          for (const auto& [id, s] : jobs) all.push_back(StatusJson(s));
          std::printf("%s\n", proto::DumpJson(nlohmann::ordered_json{{"jobs", all}}).c_str());
        } else if (o.json) {
          for (const auto& [id, s] : jobs) {
            std::printf("%s\n", proto::DumpJson(StatusJson(s)).c_str());
          }
        } else {
          std::printf("%zu jobs on domain %u\n", jobs.size(), o.domain);
          if (!jobs.empty()) PrintHeader();
          for (const auto& [id, s] : jobs) PrintRow(s);
        }
      },
      [&](const wardfleet_msg_JobStatus& s) {
        if (o.json) {
          std::printf("%s\n", proto::DumpJson(StatusJson(s)).c_str());
        } else {
          PrintRow(s);
        }
      });
}

int Alarms(const AlarmsOptions& o) {
  return ReadServerTopic<wardfleet_msg_FleetAlarm>(
      o.domain, proto::Topic::kFleetAlarm, o.timeout, o.watch,
      [](const wardfleet_msg_FleetAlarm& a) { return TextOf(a.alarm_id); },
      // An alarm is raised once and closed once: a closed one is never opened again.
      [](const wardfleet_msg_FleetAlarm& a, const wardfleet_msg_FleetAlarm& held) {
        return held.open || !a.open;
      },
      [&](const std::map<std::string, wardfleet_msg_FleetAlarm>& alarms) {
        std::vector<const wardfleet_msg_FleetAlarm*> shown;
        for (const auto& [id, a] : alarms) {
          if (a.open || o.all) shown.push_back(&a);
        }
        // Oldest first (the ids sort "server/10" before "server/9").
        std::stable_sort(shown.begin(), shown.end(),
                         [](const auto* a, const auto* b) { return a->raised_at < b->raised_at; });
        if (o.json && !o.watch) {
          nlohmann::ordered_json all = nlohmann::ordered_json::array();
          for (const auto* a : shown) all.push_back(AlarmJson(*a));
          std::printf("%s\n", proto::DumpJson(nlohmann::ordered_json{{"alarms", all}}).c_str());
        } else if (o.json) {
          for (const auto* a : shown) std::printf("%s\n", proto::DumpJson(AlarmJson(*a)).c_str());
        } else {
          std::printf("%zu %salarms on domain %u\n", shown.size(), o.all ? "" : "open ", o.domain);
          for (const auto* a : shown) PrintAlarm(*a);
        }
      },
      [&](const wardfleet_msg_FleetAlarm& a) {
        if (o.json) {
          std::printf("%s\n", proto::DumpJson(AlarmJson(a)).c_str());
        } else {
          PrintAlarm(a);
        }
      });
}

JobCli::JobCli(CLI::App& app) {
  auto* dispatch = app.add_subcommand("dispatch", "ask the fleet for a job (docs/cli.md)");
  dispatch->require_subcommand(1);
  auto add_dispatch = [&](const char* name, const char* help, DispatchOptions& d) {
    CLI::App* c = dispatch->add_subcommand(name, help);
    d.kind = name;
    c->add_option("--from", d.from, "the pickup place (a transfer: the patient's bed bay)")
        ->required();
    c->add_option("--to", d.to, "the drop-off place")->required();
    c->add_option("--priority", d.priority, "routine, urgent or stat")->capture_default_str();
    c->add_option("--requester", d.requester, "who asks (default: $USER)");
    c->add_option("--earliest", d.earliest, "not before TIME (ISO 8601 or +30m)")
        ->type_name("TIME");
    c->add_option("--deadline", d.deadline, "delivered by TIME (ISO 8601 or +2h)")
        ->type_name("TIME");
    c->add_option("--id", d.id, "the job's id, for idempotency (default: the store assigns job-N)");
    c->add_option("--domain", d.domain, "DDS domain id")->capture_default_str();
    c->add_option("--timeout", d.timeout, "seconds to wait for the server's answer")
        ->capture_default_str();
    c->add_flag("--json", d.json, "print the reply as one JSON object");
    return c;
  };
  transfer_ = add_dispatch("transfer", "a patient transfer (a bed robot)", transfer_options_);
  material_ = add_dispatch("material", "a material run (a cart robot)", material_options_);

  jobs_ = app.add_subcommand("jobs", "list the jobs as the server publishes them");
  jobs_->add_option("--domain", jobs_options_.domain, "DDS domain id")->capture_default_str();
  jobs_->add_flag("--watch", jobs_options_.watch, "then print every change, until Ctrl-C");
  jobs_->add_flag("--json", jobs_options_.json,
                  "JSON: {\"jobs\": [...]} (with --watch: a line per job)");
  jobs_->add_option("--timeout", jobs_options_.timeout, "seconds to wait for a server")
      ->capture_default_str();

  alarms_ = app.add_subcommand("alarms", "list the alarms for staff as the server publishes them");
  alarms_->add_option("--domain", alarms_options_.domain, "DDS domain id")->capture_default_str();
  alarms_->add_flag("--all", alarms_options_.all, "the closed alarms too");
  alarms_->add_flag("--watch", alarms_options_.watch,
                    "then print every new or closed alarm, until Ctrl-C");
  alarms_->add_flag("--json", alarms_options_.json,
                    "JSON: {\"alarms\": [...]} (with --watch: a line per alarm)");
  alarms_->add_option("--timeout", alarms_options_.timeout, "seconds to wait for a server")
      ->capture_default_str();

  enum class Target { kJob, kRobot, kZone, kNone };
  auto add_command = [&](const char* name, const char* help, JobCommandOptions& c,
                         Target target = Target::kJob) {
    CLI::App* a = app.add_subcommand(name, help);
    c.command = name;
    switch (target) {
      case Target::kJob:
        a->add_option("JOB", c.job, "the job's id")->required();
        break;
      case Target::kRobot:
        a->add_option("ROBOT", c.job, "the robot's id")->required();
        break;
      case Target::kZone:
        a->add_option("ZONE", c.job, "a room or zone of the facility (default: the whole fleet)");
        break;
      case Target::kNone:
        break;
    }
    a->add_option("--by", c.by, "who (default: $USER)");
    a->add_option("--domain", c.domain, "DDS domain id")->capture_default_str();
    a->add_option("--timeout", c.timeout, "seconds to wait for the server's answer")
        ->capture_default_str();
    a->add_flag("--json", c.json, "print the reply as one JSON object");
    return a;
  };
  cancel_ = add_command("cancel", "cancel a job", cancel_options_);
  confirm_ = add_command("confirm",
                         "confirm the step a job waits on (aboard/loaded, handed over/unloaded)",
                         confirm_options_);
  pause_ = add_command("pause", "stop a robot where it is until resumed", pause_options_,
                       Target::kRobot);
  resume_ = add_command("resume", "let a paused robot go on", resume_options_, Target::kRobot);
  removed_ = add_command("removed",
                         "staff moved a robot that is offline or in error off the floor "
                         "(docs/lifecycle.md)",
                         removed_options_, Target::kRobot);
  estop_ = add_command("estop", "emergency stop: every robot, or those in a room or zone",
                       estop_options_, Target::kZone);
  release_ = add_command("release", "release the emergency stop: the robots it stopped go on",
                         release_options_, Target::kNone);
}

std::optional<int> JobCli::Run() const {
  if (transfer_->parsed()) return Dispatch(transfer_options_);
  if (material_->parsed()) return Dispatch(material_options_);
  if (jobs_->parsed()) return Jobs(jobs_options_);
  if (alarms_->parsed()) return Alarms(alarms_options_);
  if (cancel_->parsed()) return RunJobCommand(cancel_options_);
  if (confirm_->parsed()) return RunJobCommand(confirm_options_);
  if (pause_->parsed()) return RunJobCommand(pause_options_);
  if (resume_->parsed()) return RunJobCommand(resume_options_);
  if (removed_->parsed()) return RunJobCommand(removed_options_);
  if (estop_->parsed()) return RunJobCommand(estop_options_);
  if (release_->parsed()) return RunJobCommand(release_options_);
  return std::nullopt;
}

}  // namespace wardfleet::cli
