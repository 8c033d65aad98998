#pragma once
// The commands that look at the facility, the map and routes (docs/cli.md): `map places`,
// `route`, `map render` and `map generate`. Internal to cli/: commands.cpp parses the command line
// and calls these; each returns the process exit status and writes its own messages.

#include <cstdint>
#include <string>
#include <vector>

#include "wardfleet/server/exit_status.hpp"

namespace wardfleet::cli {

/// `wardfleet map places`: the places of the facility (`facility_file` empty: the built-in ward),
/// as a table or as {"places": [...]}.
int MapPlaces(const std::string& facility_file, bool json);

struct RouteOptions {
  std::string from;           ///< a place name or a pose X,Y,HEADING_DEG
  std::string to;             ///< likewise
  std::string facility_file;  ///< empty: the built-in ward
  std::string robot = "bed";  ///< "bed" or "cart"
  std::uint32_t seed = 1;     ///< OMPL's seed (SeedOmpl)
  bool json = false;
};

/// `wardfleet route FROM TO`: plans and time-parameterises one route and prints it.
int Route(const RouteOptions& options);

struct RenderOptions {
  std::string facility_file;       ///< empty: the built-in ward
  std::vector<std::string> route;  ///< empty, or FROM and TO
  std::string robot = "bed";       ///< "bed" or "cart": the footprint drawn (and planned)
  std::uint32_t seed = 1;          ///< for the route
  std::string out = "results/ward.png";
  int width_px = 3000;
};

/// `wardfleet map render`: a PNG of the floor, optionally with a planned route.
int MapRender(const RenderOptions& options);

struct GenerateOptions {
  std::uint32_t seed = 1;
  std::string layout;      ///< "ring", "crossing", "spine", "grid"; empty: drawn from the seed
  double min_width = 2.2;  ///< m, the corridors' clear widths
  double max_width = 3.5;
  int homes = 8;    ///< parking places and chargers
  std::string out;  ///< the facility file to write; empty: standard output
};

/// `wardfleet map generate`: a hospital-like floor plan drawn from a seed, as a facility file
/// (map::GenerateFloorPlan); a summary on standard error.
int MapGenerate(const GenerateOptions& options);

}  // namespace wardfleet::cli
