#pragma once
// The job commands over DDS (docs/cli.md): `dispatch transfer|material`, `jobs`, `cancel` and
// `confirm`, clients of the job topics `wardfleet serve` answers (docs/jobs.md, "The DDS
// interface"). Exit status (exit_status.hpp): 0 accepted / done, 2 bad input or rejected, 4 no
// server answering.

#include <CLI/CLI.hpp>
#include <cstdint>
#include <optional>
#include <string>

#include "wardfleet/server/exit_status.hpp"

namespace wardfleet::cli {

/// A time on the command line: ISO 8601 (2026-12-14T08:30:00Z, with an offset +01:00 or -0500,
/// seconds and fractions optional) or relative to `now` (+30m, +2h, +90s, +1.5h; a leading '-'
/// for the past). Returns Unix seconds; throws std::invalid_argument naming the text otherwise.
double ParseTime(const std::string& text, double now);
/// Unix seconds as ISO 8601 UTC, to the second ("2026-12-14T08:30:00Z").
std::string FormatTime(double unix_seconds);

struct DispatchOptions {
  std::string kind;  ///< "transfer" or "material" (the subcommand)
  std::string from, to;
  std::string priority = "routine";
  std::string requester;  ///< empty: $USER, else "cli"
  std::string earliest, deadline;
  std::string id;
  std::uint32_t domain = 0;
  double timeout = 10.0;  ///< s
  bool json = false;
};
int Dispatch(const DispatchOptions& options);

struct JobsOptions {
  std::uint32_t domain = 0;
  bool watch = false;
  bool json = false;
  double timeout = 5.0;  ///< s to wait for a server's JobStatus writer
};
int Jobs(const JobsOptions& options);

struct AlarmsOptions {
  std::uint32_t domain = 0;
  bool all = false;  ///< the closed alarms too
  bool watch = false;
  bool json = false;
  double timeout = 5.0;  ///< s to wait for a server's FleetAlarm writer
};
/// The server's alarms (FleetAlarm), oldest first: the open ones, with `all` every one.
int Alarms(const AlarmsOptions& options);

struct JobCommandOptions {
  /// "cancel" or "confirm" (target: a job), "pause", "resume" or "removed" (target: a robot),
  /// "estop" (target: a room or zone, empty: the whole fleet), "release" (no target)
  std::string command;
  std::string job;  ///< the target
  std::string by;   ///< empty: $USER, else "cli"
  std::uint32_t domain = 0;
  double timeout = 10.0;
  bool json = false;
};
int RunJobCommand(const JobCommandOptions& options);

/// Adds `dispatch` (with `transfer` and `material`), `jobs`, `alarms`, `cancel`, `confirm`,
/// `pause`, `resume`, `removed`, `estop` and `release` to the app.
class JobCli {
 public:
  explicit JobCli(CLI::App& app);
  std::optional<int> Run() const;

 private:
  CLI::App* transfer_ = nullptr;
  CLI::App* material_ = nullptr;
  CLI::App* jobs_ = nullptr;
  CLI::App* alarms_ = nullptr;
  CLI::App* cancel_ = nullptr;
  CLI::App* confirm_ = nullptr;
  CLI::App* pause_ = nullptr;
  CLI::App* resume_ = nullptr;
  CLI::App* removed_ = nullptr;
  CLI::App* estop_ = nullptr;
  CLI::App* release_ = nullptr;
  DispatchOptions transfer_options_, material_options_;
  JobsOptions jobs_options_;
  AlarmsOptions alarms_options_;
  JobCommandOptions cancel_options_, confirm_options_, pause_options_, resume_options_,
      removed_options_, estop_options_, release_options_;
};

}  // namespace wardfleet::cli
