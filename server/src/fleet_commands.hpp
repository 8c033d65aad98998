#pragma once
// The commands that run the fleet over DDS (docs/server.md, docs/cli.md): `serve`, `status` and
// `demo`. Internal to server/: commands.cpp parses the command line and calls these; each returns
// the process exit status (0 ok, 1 not ok, 2 bad input, 3 output failure) and writes its own
// messages.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace wardfleet::server {

struct ServeOptions {
  std::uint32_t domain = 0;
  std::string facility_file;       ///< empty: the built-in ward
  std::vector<std::string> goals;  ///< ROBOT=PLACE: sent when the robot is discovered
  bool tour = false;               ///< every robot to random places, one after another
  std::uint32_t seed = 1;          ///< the tour's and OMPL's seed
  double duration = 0.0;           ///< s; 0: until SIGINT/SIGTERM
  int threads = 0;                 ///< solver threads; 0: hardware_concurrency
  std::string log_level = "info";  ///< trace, debug, info, warn, error, off
  std::string stats_file;          ///< empty: none; else the JSON stats written at exit
  double blind_speed = 0.3;        ///< m/s, the speed limit in a blind area
  double cloud_budget_ms = 30.0;   ///< ms of each period given to integrating ISN clouds
  /// The job store (SQLite, docs/jobs.md); relative paths are from the working directory.
  std::string store = "wardfleet-jobs.sqlite";
  /// s: a simulation aid, staff confirm every step a job waits on this long after the robot
  /// arrived (0: off, confirmations come over JobCommand only).
  double auto_confirm = 0.0;
  /// s after the start at most to wait for the robots of the store's unfinished jobs before they
  /// are resumed without them (docs/server.md, "Jobs").
  double recover_wait = 10.0;
  /// ROBOT=PLACE: a job robot's home (where it parks between jobs); without one, the nearest
  /// free parking or charger place an ISN sees, else the nearest free place an ISN sees.
  std::vector<std::string> homes;
  /// Check the options (the facility loads, the places of --goal and --home exist, the store's
  /// folder exists), print what would be served and exit 0, or exit 2 naming what is wrong.
  bool check = false;
};
int Serve(const ServeOptions& options);

struct StatusOptions {
  std::uint32_t domain = 0;
  bool watch = false;
  double timeout = 5.0;  ///< s to wait for the first FleetState
  bool json = false;
};
int Status(const StatusOptions& options);

struct DemoOptions {
  int robots = 4;
  /// s of real time; std::nullopt: 60, or with jobs 1800 (the run ends sooner when every job is
  /// done).
  std::optional<double> duration;
  /// Jobs (sim::JobStream) sent to the server as they fall due; 0: the tour of docs/server.md.
  int jobs = 0;
  double interarrival = 30.0;  ///< s, the mean time between job requests
  double dwell = 20.0;         ///< s before the simulated staff confirm a waiting job step
  std::uint32_t seed = 1;
  std::string facility_file;
  bool json = false;
  std::string out = "results";
  std::uint32_t domain = 0;  ///< 0: one of its own, from the process id
  int people = 2;
};
int Demo(const DemoOptions& options);

}  // namespace wardfleet::server
