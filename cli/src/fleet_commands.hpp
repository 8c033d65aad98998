#pragma once
// The commands that run the fleet over DDS (docs/server.md, docs/cli.md): `status` and `demo`
// (`serve` is server/serve.hpp's). Internal to cli/: commands.cpp parses the command line and
// calls these; each returns the process exit status (0 ok, 1 not ok, 2 bad input, 3 output
// failure) and writes its own messages.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "wardfleet/server/serve.hpp"

namespace wardfleet::cli {

using server::ServeOptions;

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
  /// Jobs (runs::JobStream) sent to the server as they fall due; 0: the tour of docs/server.md.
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

}  // namespace wardfleet::cli
