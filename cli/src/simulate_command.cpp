#include "simulate_command.hpp"

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "wardfleet/cli/progress.hpp"
#include "wardfleet/map/facility.hpp"
#include "wardfleet/planner/planner.hpp"
#include "wardfleet/proto/json_output.hpp"
#include "wardfleet/runs/ward_sim.hpp"

namespace wardfleet::cli {

namespace {

struct SimulateArguments {
  runs::WardSimSettings settings;
  std::optional<int> robots;
  std::optional<int> beds;
  std::optional<int> carts;
  std::string facility_file;
  std::string offline;  // ROBOT@T[+D]
  std::string events_path;
  bool json = false;
  bool with_jobs = false;
  bool quiet = false;  // no progress lines on standard error
};

// Progress on standard error about every 5 s of wall time, for a run that takes a minute or
// more. The clock for it is read here, at the command line: the simulation only calls this once
// per simulated second and reads nothing back, so the run is the same with it or without
// (--quiet).
runs::WardSimProgressFn ProgressOnStandardError() {
  using Clock = ProgressThrottle::Clock;
  return [throttle = ProgressThrottle(Clock::now(), std::chrono::seconds(5))](
             const runs::WardSimProgress& p) mutable {
    if (!throttle.Due(Clock::now())) return;
    std::fprintf(stderr, "%s\n", SimulateProgressLine(p).c_str());
    std::fflush(stderr);
  };
}

// "bed_2@300" or "bed_2@300+120": the robot goes offline at 300 s (for 120 s).
void ParseOffline(const std::string& text, runs::WardSimSettings& s) {
  const auto at = text.find('@');
  if (at == std::string::npos || at == 0) {
    throw std::invalid_argument("--offline '" + text + "': expected ROBOT@SECONDS[+SECONDS]");
  }
  s.offline_robot = text.substr(0, at);
  const std::string rest = text.substr(at + 1);
  const auto plus = rest.find('+');
  try {
    std::size_t used = 0;
    const std::string first = rest.substr(0, plus);
    s.offline_at = std::stod(first, &used);
    if (used != first.size() || s.offline_at < 0.0) throw std::invalid_argument(first);
    if (plus != std::string::npos) {
      const std::string second = rest.substr(plus + 1);
      s.offline_for = std::stod(second, &used);
      if (used != second.size() || s.offline_for <= 0.0) throw std::invalid_argument(second);
    }
  } catch (const std::exception&) {
    throw std::invalid_argument("--offline '" + text +
                                "': the times must be seconds, ROBOT@SECONDS[+SECONDS]");
  }
}

int RunSimulate(SimulateArguments& a) {
  runs::WardSimSettings& s = a.settings;
  map::Facility facility;
  try {
    // --robots N alone: half beds (rounded up), half carts; --beds/--carts set either.
    const int n = a.robots.value_or(a.beds.value_or(3) + a.carts.value_or(3));
    if (a.beds && a.carts) {
      s.beds = *a.beds;
      s.carts = *a.carts;
      if (a.robots && *a.robots != s.beds + s.carts) {
        throw std::invalid_argument("--robots " + std::to_string(*a.robots) + " is not --beds " +
                                    std::to_string(s.beds) + " + --carts " +
                                    std::to_string(s.carts));
      }
    } else if (a.beds) {
      s.beds = *a.beds;
      s.carts = n - s.beds;
    } else if (a.carts) {
      s.carts = *a.carts;
      s.beds = n - s.carts;
    } else {
      s.beds = (n + 1) / 2;
      s.carts = n - s.beds;
    }
    if (s.beds < 0 || s.carts < 0) {
      throw std::invalid_argument("--robots " + std::to_string(n) +
                                  " is fewer than the beds and carts asked for");
    }
    if (!a.offline.empty()) ParseOffline(a.offline, s);
    facility =
        a.facility_file.empty() ? map::DefaultFacility() : map::LoadFacility(a.facility_file);
    s.Validate();
  } catch (const std::exception& e) {
    std::cerr << "wardfleet: error: " << e.what() << '\n';
    return 2;
  }
  planner::SeedOmpl(s.seed);
  runs::WardSimResult r;
  try {
    r = runs::SimulateWard(facility, s,
                           a.quiet ? runs::WardSimProgressFn() : ProgressOnStandardError());
  } catch (const std::invalid_argument& e) {
    std::cerr << "wardfleet: error: " << e.what() << '\n';
    return 2;
  }
  if (!a.events_path.empty()) {
    std::ofstream out(a.events_path);
    for (const fleet::FleetEvent& e : r.events) {
      char t[32];
      std::snprintf(t, sizeof t, "%9.1f", fleet::Seconds(e.t));
      out << t << (e.alarm ? " ALARM " : " ") << (e.robot_id.empty() ? "-" : e.robot_id) << ' '
          << (e.job_id.empty() ? "-" : e.job_id) << ' ' << fleet::Describe(e) << '\n';
    }
    if (!out) {
      std::cerr << "wardfleet: error: cannot write " << a.events_path << '\n';
      return 2;
    }
  }
  if (a.json) {
    std::cout << proto::DumpJson(runs::WardSimJson(r, a.with_jobs), 2) << '\n';
    return 0;
  }
  std::printf("ward simulation: %s, seed %u, %d beds + %d carts, %s allocation\n",
              r.facility.c_str(), r.seed, s.beds, s.carts, r.greedy ? "greedy" : "assignment");
  std::printf(
      "  jobs: %d accepted, %d completed, %d failed, %d cancelled, %d unfinished, %d lost\n",
      r.jobs_total, r.jobs_completed, r.jobs_failed, r.jobs_cancelled, r.jobs_unfinished,
      r.jobs_lost);
  std::printf("  completion time: mean %.1f s, p95 %.1f s; %.2f jobs per hour\n", r.completion_mean,
              r.completion_p95, r.jobs_per_hour);
  const runs::TimeSplit& ts = r.time_split;
  std::printf(
      "  time per completed job: robot wait %.1f s, driving %.1f s, queues %.1f s, dwell %.1f s\n",
      ts.robot_wait, ts.driving, ts.queues, ts.dwell);
  if (r.traffic_delay_ratio) {
    std::printf(
        "  driving alone %.1f s (routes %.1f s): traffic delay ratio %.2f, with queues %.2f\n",
        ts.free_run, ts.route, *r.traffic_delay_ratio, *r.travel_delay_ratio);
  }
  int zones_shown = 0;
  for (const auto& [zone, d] : runs::LongestFirst(r.queue_by_zone)) {
    if (zones_shown++ == 3) break;
    std::printf("    queued %.0f s at %s\n", d, zone.c_str());
  }
  std::printf("  deadlocks %d (resolved by the wait-for rule %d), collisions %d, charges %d\n",
              r.deadlocks, r.deadlocks_resolved, r.collisions, r.charges);
  for (const std::string& e : r.collision_events) std::printf("    contact: %s\n", e.c_str());
  for (const auto& [id, u] : r.utilisation) {
    std::printf("  %-8s utilisation %5.1f %%, %7.1f m, battery %5.1f %%, %d routes planned\n",
                id.c_str(), 100.0 * u, r.distance.at(id), 100.0 * r.final_soc.at(id),
                r.routes_planned.at(id));
  }
  std::printf("  simulated %.0f s in %.1f s of wall time\n", r.sim_time, r.wall_time);
  return 0;
}

}  // namespace

void AddSimulateCommand(CLI::App& app) {
  auto args = std::make_shared<SimulateArguments>();
  auto* cmd = app.add_subcommand(
      "simulate",
      "the ward's fleet doing a seeded stream of jobs on a simulated clock, as fast as it runs");
  runs::WardSimSettings& s = args->settings;
  cmd->add_option("--robots", args->robots, "robots in all (default 6: half beds, half carts)");
  cmd->add_option("--beds", args->beds, "bed robots");
  cmd->add_option("--carts", args->carts, "cart robots");
  cmd->add_option("--jobs", s.jobs, "jobs requested")->capture_default_str();
  cmd->add_option("--seed", s.seed, "seed of the job stream, the dwells and OMPL")
      ->capture_default_str();
  cmd->add_option("--facility", args->facility_file,
                  "facility file (docs/facility-format.md); default: the built-in ward");
  cmd->add_option("--duration", s.duration, "time cap, simulated seconds")->capture_default_str();
  cmd->add_option("--interarrival", s.mean_interarrival, "mean seconds between job requests")
      ->capture_default_str();
  cmd->add_flag("--greedy", s.greedy,
                "the baseline allocation: first come first served, nearest idle robot");
  cmd->add_flag("--front-leads{false}", s.either_end_leads,
                "the front always leads (the paper's robot); by default beds and carts lead with "
                "their rear where that route is quicker (docs/fleet.md, \"Either end leading\")");
  cmd->add_option("--offline", args->offline,
                  "take a robot offline: ROBOT@SECONDS, or ROBOT@SECONDS+SECONDS to bring it back")
      ->type_name("ROBOT@T[+D]");
  cmd->add_option("--staff-response", s.staff_response,
                  "seconds from the alarm for a robot dead in the way until staff have moved it "
                  "off the floor (0: never)")
      ->capture_default_str();
  cmd->add_option("--store", s.store_path, "the job store's file (default: a temporary file)");
  cmd->add_option("--events", args->events_path, "write every fleet event to this file");
  cmd->add_option("--trace", s.trace_path,
                  "write every robot's state once per simulated second to this CSV file");
  cmd->add_flag("--json", args->json, "print the summary as one JSON object");
  cmd->add_flag("--jobs-detail", args->with_jobs, "with --json: every job's outcome too");
  s.free_run = true;
  cmd->add_flag("!--no-free-run", s.free_run,
                "skip driving each completed job's legs again alone (free_run, route and "
                "traffic_delay_ratio are then left out)");
  cmd->add_flag("--quiet", args->quiet,
                "no progress on standard error (by default a line about every 5 s of wall time: "
                "the simulated time reached and the jobs completed)");
  cmd->callback([args] {
    const int status = RunSimulate(*args);
    if (status == 0) throw CLI::Success();
    throw CLI::RuntimeError(status);
  });
}

}  // namespace wardfleet::cli
