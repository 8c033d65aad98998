#pragma once
// The command-line parsing of `serve`, `status`, `demo` and the job commands (fleet_commands.hpp
// runs them), kept out of commands.cpp: FleetCli adds the three subcommands to the app before it
// parses, and Run() runs the one that was parsed.

#include <CLI/CLI.hpp>
#include <optional>

#include "fleet_commands.hpp"
#include "job_cli.hpp"

namespace wardfleet::cli {

class FleetCli {
 public:
  explicit FleetCli(CLI::App& app);
  /// The exit status of the fleet command that was parsed; std::nullopt when none was.
  std::optional<int> Run() const;

 private:
  CLI::App* serve_ = nullptr;
  CLI::App* status_ = nullptr;
  CLI::App* demo_ = nullptr;
  ServeOptions serve_options_;
  std::string serve_config_;  // --config FILE
  StatusOptions status_options_;
  DemoOptions demo_options_;
  JobCli job_cli_;  // dispatch, jobs, cancel, confirm (job_cli.cpp)
};

}  // namespace wardfleet::cli
