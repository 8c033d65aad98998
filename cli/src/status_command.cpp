// `wardfleet status`: a DDS client that prints the fleet as the server publishes it (FleetState,
// transient local: a late joiner gets the latest at once), with the age of each robot's plan
// (RobotPlan) as the age of its data.

#include <spdlog/spdlog.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <map>
#include <nlohmann/json.hpp>
#include <numbers>
#include <optional>
#include <string>
#include <vector>

#include "fleet_commands.hpp"
#include "map_commands.hpp"
#include "wardfleet/proto/dds.hpp"
#include "wardfleet/proto/json_output.hpp"
#include "wardfleet/server/validation.hpp"

namespace wardfleet::cli {

using server::Check;

namespace {

using Clock = std::chrono::steady_clock;

std::atomic<bool> g_status_stop{false};
extern "C" void OnStatusSignal(int) { g_status_stop.store(true); }

const char* KindName(wardfleet_msg_RobotKind k) {
  return k == wardfleet_msg_ROBOT_BED ? "bed" : "cart";
}

const char* ModeName(wardfleet_msg_RobotMode m) {
  switch (m) {
    case wardfleet_msg_MODE_IDLE:
      return "idle";
    case wardfleet_msg_MODE_DRIVING:
      return "driving";
    case wardfleet_msg_MODE_CHARGING:
      return "charging";
    case wardfleet_msg_MODE_PAUSED:
      return "paused";
    case wardfleet_msg_MODE_EMERGENCY_STOP:
      return "emergency_stop";
    case wardfleet_msg_MODE_WATCHDOG_BRAKING:
      return "watchdog_braking";
    case wardfleet_msg_MODE_ERROR:
      return "error";
  }
  return "?";
}

struct PlanSeen {
  Clock::time_point at;
  std::size_t points = 0;
  double end_x = 0.0, end_y = 0.0;
};

struct Latest {
  std::string server_id;
  std::uint64_t cycle = 0;
  Clock::time_point at;
  std::vector<wardfleet_msg_RobotState> robots;
};

double Age(Clock::time_point then, Clock::time_point now) {
  return std::chrono::duration<double>(now - then).count();
}

const char* LocalisationName(wardfleet_msg_Localisation l) {
  switch (l) {
    case wardfleet_msg_LOCALISATION_OFFLINE:
      return "offline";
    case wardfleet_msg_LOCALISATION_NOT_SEEN:
      return "not_seen";
    case wardfleet_msg_LOCALISATION_HEADING_UNKNOWN:
      return "heading_unknown";
    case wardfleet_msg_LOCALISATION_LOCALISED:
      return "localised";
  }
  return "unknown";
}

// Why a robot online is not localised, for people; nullptr when it is localised or offline.
const char* UnlocalisedReason(wardfleet_msg_Localisation l) {
  switch (l) {
    case wardfleet_msg_LOCALISATION_NOT_SEEN:
      return "no ISN has detected it; it stands where no ISN sees it (move it into an ISN's "
             "field of view: docs/server.md, \"Where robots can start\")";
    case wardfleet_msg_LOCALISATION_HEADING_UNKNOWN:
      return "seen, its heading not yet known (the heading probe moves it along its axis)";
    default:
      return nullptr;
  }
}

// The health column: ok, offline, or how the server has not localised a robot that is online.
std::string HealthName(const wardfleet_msg_RobotState& r) {
  switch (r.localisation) {
    case wardfleet_msg_LOCALISATION_NOT_SEEN:
      return "not-seen";
    case wardfleet_msg_LOCALISATION_HEADING_UNKNOWN:
      return "heading?";
    case wardfleet_msg_LOCALISATION_OFFLINE:
      return "offline";
    case wardfleet_msg_LOCALISATION_LOCALISED:
      return r.online ? "ok" : "offline";
  }
  return r.online ? "ok" : "offline";
}

void PrintTable(const Latest& s, const std::map<std::string, PlanSeen>& plans,
                Clock::time_point now) {
  std::printf("server %s, cycle %llu, fleet state %.1f s old, %zu robots\n", s.server_id.c_str(),
              static_cast<unsigned long long>(s.cycle), Age(s.at, now), s.robots.size());
  std::printf("%-14s %-5s %-17s %8s %8s %7s %7s %-22s %-10s %7s\n", "robot", "kind", "mode", "x",
              "y", "hdg_deg", "speed", "plan (route ahead)", "health", "age_s");
  for (const auto& r : s.robots) {
    const std::string id(proto::IdView(r.robot_id));
    char plan[64] = "-";
    double age = Age(s.at, now);
    if (auto it = plans.find(id); it != plans.end()) {
      std::snprintf(plan, sizeof plan, "%zu pts to %.1f,%.1f", it->second.points, it->second.end_x,
                    it->second.end_y);
      age = Age(it->second.at, now);
    }
    std::string health = HealthName(r);
    if (r.online && r.mode == wardfleet_msg_MODE_WATCHDOG_BRAKING) health = "watchdog";
    if (r.online && r.mode == wardfleet_msg_MODE_ERROR) health = "error";
    char delay[32];
    std::snprintf(delay, sizeof delay, " %.0fms", r.delay_ms);
    // A robot never seen has no pose to show (its fields are zero).
    char x[16] = "-", y[16] = "-", heading[16] = "-";
    if (r.localisation != wardfleet_msg_LOCALISATION_NOT_SEEN) {
      std::snprintf(x, sizeof x, "%.2f", r.x);
      std::snprintf(y, sizeof y, "%.2f", r.y);
      std::snprintf(heading, sizeof heading, "%.1f", r.heading * 180.0 / std::numbers::pi);
    }
    std::printf("%-14s %-5s %-17s %8s %8s %7s %7.2f %-22s %-10s %7.1f\n", id.c_str(),
                KindName(r.kind), ModeName(r.mode), x, y, heading, r.speed, plan,
                (health + delay).c_str(), age);
  }
  // Why a robot online is not under control, under the table (a column would not hold it).
  for (const auto& r : s.robots) {
    if (const char* why = UnlocalisedReason(r.localisation)) {
      std::printf("%s: online for %.0f s, not localised: %s\n",
                  std::string(proto::IdView(r.robot_id)).c_str(), r.unlocalised_s, why);
    }
  }
  std::fflush(stdout);
}

nlohmann::json ToJson(const Latest& s, Clock::time_point now) {
  nlohmann::json robots = nlohmann::json::array();
  for (const auto& r : s.robots) {
    robots.push_back({{"id", std::string(proto::IdView(r.robot_id))},
                      {"kind", KindName(r.kind)},
                      {"mode", ModeName(r.mode)},
                      {"x", r.x},
                      {"y", r.y},
                      {"heading", r.heading},
                      {"speed", r.speed},
                      {"battery", r.battery},
                      {"delay_ms", r.delay_ms},
                      {"online", static_cast<bool>(r.online)},
                      {"localisation", LocalisationName(r.localisation)},
                      {"unlocalised_s", r.unlocalised_s}});
  }
  return {{"server_id", s.server_id},
          {"cycle", s.cycle},
          {"age_s", Age(s.at, now)},
          {"robots", robots}};
}

}  // namespace

int Status(const StatusOptions& options) {
  if (!(options.timeout > 0) || !std::isfinite(options.timeout)) {
    std::fprintf(stderr, "wardfleet: error: --timeout %g: must be positive\n", options.timeout);
    return kExitBadInput;
  }
  std::signal(SIGINT, OnStatusSignal);
  std::signal(SIGTERM, OnStatusSignal);
  try {
    proto::Participant participant(options.domain);
    proto::Reader<wardfleet_msg_FleetState> states(participant, proto::Topic::kFleetState);
    proto::Reader<wardfleet_msg_RobotPlan> plans_reader(participant, proto::Topic::kRobotPlan);
    proto::WaitSet waitset(participant);
    waitset.Attach(states.ReadCondition(), 1);
    waitset.Attach(plans_reader.ReadCondition(), 2);
    std::map<std::string, Latest> latest;  // per server
    std::map<std::string, PlanSeen> plans;
    const auto start = Clock::now();
    auto last_print = start - std::chrono::hours(1);
    bool printed = false;
    while (!g_status_stop.load()) {
      waitset.Wait(std::chrono::milliseconds(200));
      const auto now = Clock::now();
      bool fresh = false;
      states.Take([&](const wardfleet_msg_FleetState& m, const dds_sample_info_t&) {
        if (auto invalid = Check(m)) {
          std::fprintf(stderr, "wardfleet: warning: FleetState dropped: %s\n",
                       invalid->ToString().c_str());
          return;
        }
        Latest& l = latest[std::string(proto::IdView(m.server_id))];
        l.server_id = proto::IdView(m.server_id);
        l.cycle = m.cycle;
        l.at = now;
        l.robots.assign(m.robots._buffer, m.robots._buffer + m.robots._length);
        fresh = true;
      });
      plans_reader.Take([&](const wardfleet_msg_RobotPlan& m, const dds_sample_info_t&) {
        PlanSeen& p = plans[std::string(proto::IdView(m.robot_id))];
        p.at = now;
        p.points = m.points._length;
        if (m.points._length > 0) {
          p.end_x = m.points._buffer[m.points._length - 1].x;
          p.end_y = m.points._buffer[m.points._length - 1].y;
        }
      });
      if (!latest.empty() && (fresh || now - last_print > std::chrono::seconds(1))) {
        if (!options.watch) {
          // Plans arrive at 10 Hz: give them a moment so that the first table has them.
          if (Age(start, now) < 0.3 && !printed) continue;
        }
        if (options.json) {
          nlohmann::json all = nlohmann::json::array();
          for (const auto& [id, l] : latest) all.push_back(ToJson(l, now));
          std::printf(
              "%s\n",
              proto::DumpJson(all.size() == 1 ? all[0] : nlohmann::json{{"servers", all}}).c_str());
          std::fflush(stdout);
        } else {
          if (options.watch && printed) std::printf("\n");
          for (const auto& [id, l] : latest) PrintTable(l, plans, now);
        }
        printed = true;
        last_print = now;
        if (!options.watch) return 0;
      }
      if (latest.empty() && Age(start, now) > options.timeout && !options.watch) {
        std::fprintf(stderr,
                     "wardfleet: error: no FleetState on domain %u within %.1f s (is `wardfleet "
                     "serve --domain %u` running?)\n",
                     options.domain, options.timeout, options.domain);
        return kExitNoServer;
      }
    }
  } catch (const std::runtime_error& e) {
    std::fprintf(stderr, "wardfleet: error: DDS: %s\n", e.what());
    return 1;
  }
  return 0;
}

}  // namespace wardfleet::cli
