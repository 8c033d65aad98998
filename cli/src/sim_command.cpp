#include "sim_command.hpp"

#include <CLI/CLI.hpp>
#include <atomic>
#include <csignal>
#include <iostream>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "wardfleet/map/facility.hpp"
#include "wardfleet/sim/dds_sim.hpp"

namespace wardfleet::cli {

namespace {

// Set by SIGINT/SIGTERM. A signal handler can reach nothing but a global, and a lock-free atomic
// is what it may safely write; the simulator polls it at least every 10 ms.
std::atomic<bool> g_stop_requested{false};
static_assert(std::atomic<bool>::is_always_lock_free);

extern "C" void RequestStop(int) { g_stop_requested.store(true); }

struct SimArguments {
  sim::WardSimOptions options;
  std::string facility_file;
  std::vector<std::string> robot_specs;
  std::vector<std::string> silences;
};

int RunSim(SimArguments& a) {
  try {
    a.options.facility =
        a.facility_file.empty() ? map::DefaultFacility() : map::LoadFacility(a.facility_file);
    for (const std::string& s : a.robot_specs) {
      a.options.robot_specs.push_back(sim::ParseRobotSpec(s));
    }
    for (const std::string& s : a.silences) a.options.silences.push_back(sim::ParseIsnSilence(s));
    sim::Validate(a.options);
  } catch (const std::exception& e) {  // std::invalid_argument; a facility file that cannot be read
    std::cerr << "wardfleet: error: " << e.what() << '\n';
    return 2;
  }
  g_stop_requested.store(false);
  const auto old_int = std::signal(SIGINT, RequestStop);
  const auto old_term = std::signal(SIGTERM, RequestStop);
  int status = 0;
  try {
    status = sim::RunWardSim(a.options, g_stop_requested);
  } catch (const std::exception& e) {
    std::cerr << "wardfleet: error: " << e.what() << '\n';
    status = 2;
  }
  std::signal(SIGINT, old_int);
  std::signal(SIGTERM, old_term);
  return status;
}

}  // namespace

void AddSimCommand(CLI::App& app) {
  auto args = std::make_shared<SimArguments>();
  auto* cmd = app.add_subcommand(
      "sim", "run the simulated ward (robots, ISNs, people) as a DDS process, in real time");
  sim::WardSimOptions& o = args->options;
  cmd->add_option("--domain", o.domain, "DDS domain id")->capture_default_str();
  cmd->add_option("--facility", args->facility_file,
                  "facility file (docs/facility-format.md); default: the built-in ward");
  cmd->add_option("--robots", o.robots,
                  "number of robots (default: as many as --robot gives, else 3)");
  cmd->add_option("--robot", args->robot_specs, "a robot ID=KIND@PLACE (KIND bed or cart)")
      ->type_name("ID=KIND@PLACE");
  cmd->add_option("--people", o.people, "people walking the corridors")->capture_default_str();
  cmd->add_option("--seed", o.seed, "seed of every random draw")->capture_default_str();
  cmd->add_option("--duration", o.duration, "seconds to run; 0: until SIGINT or SIGTERM")
      ->capture_default_str();
  cmd->add_option("--truth", o.truth_path, "write the ground truth here (JSON lines, 20 Hz)");
  cmd->add_option("--silence-isn", args->silences, "that ISN stops publishing at that time")
      ->type_name("ISN_ID@SECONDS");
  cmd->callback([args] {
    const int status = RunSim(*args);
    if (status == 0) throw CLI::Success();
    throw CLI::RuntimeError(status);
  });
}

}  // namespace wardfleet::cli
