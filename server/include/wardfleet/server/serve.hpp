#pragma once
// The serve process (docs/server.md): the fleet step run at 10 Hz over DDS. `Serve` runs it until
// SIGINT/SIGTERM or the duration, and returns the process exit status (0 ok, 1 not ok, 2 bad
// input, 3 output failure); it writes its own messages. cli/ parses the command line and the
// configuration file into ServeOptions.

#include <cstdint>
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
  /// A robot that may lead with either end does where that route is quicker
  /// (fleet::CoordinatorSettings::either_end_leads). Off in serve (the front leads, the paper's
  /// robot) until the second plan it makes at each leg's start is measured within the cycle: in
  /// the clean-clone check of 0e2794b the crossing e2e tests saw command gaps of 0.30 s with it on.
  bool either_end_leads = false;
};
int Serve(const ServeOptions& options);

}  // namespace wardfleet::server
