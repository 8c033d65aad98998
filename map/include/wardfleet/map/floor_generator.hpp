#pragma once
// Hospital-like floor plans, drawn from a seed (issue 17): the independent floors the fleet is
// tested on, so that no rule of the fleet is tuned to the built-in ward. Each is a facility file
// (docs/facility-format.md) that loads as it is written: corridors from 2.2 to 3.5 m wide in one
// of several networks (a ring round a core with a dead-end link, a four-way crossing, a spine
// with T-junctions and dead-end branches, a grid of crossings and loops), rooms on either side
// of the corridors with a door each (patient rooms with a bed bay, clean supply with pickups,
// soiled utility and radiology with drop-offs, a lift lobby), alcoves with parking places and
// chargers off the corridors, and ceiling ISNs over every corridor and room.
// docs/floor-plans.md.
//
// Core module: deterministic (std::mt19937 with the seed; the same seed and layout give the same
// file, byte for byte, on every machine).
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace wardfleet::map {

/// The corridor network of a generated floor.
enum class FloorLayout {
  kRing,      ///< a ring corridor round a core, rooms outside and in, a dead-end link leaving it
  kCrossing,  ///< two corridors crossing in a four-way junction, each arm ending at a wall
  kSpine,     ///< one main corridor with branches off it at T-junctions, ending at walls
  kGrid,      ///< two corridors each way crossing: four four-way junctions and loops
};

/// "ring", "crossing", "spine", "grid".
std::string_view ToString(FloorLayout layout);
/// The inverse of ToString; std::nullopt for an unknown name.
std::optional<FloorLayout> ParseFloorLayout(std::string_view name);

struct FloorPlanSettings {
  std::uint32_t seed = 1;
  /// std::nullopt: drawn from the seed.
  std::optional<FloorLayout> layout;
  /// m: the clear widths corridors are drawn from (uniformly, to 0.1 m). 1.2 <= min <= max <= 6.
  double min_corridor_width = 2.2;
  double max_corridor_width = 3.5;
  /// Parking places and chargers, in alcoves off the corridors (the robots' homes): at least
  /// this many of each kind together. 1 to 40.
  int homes = 8;
  /// Throws std::invalid_argument naming the field and value.
  void Validate() const;
};

/// A generated floor: its facility file and what it holds.
struct FloorPlan {
  std::string name;  ///< "generated_<layout>_<seed>"
  FloorLayout layout = FloorLayout::kRing;
  std::string yaml;  ///< the facility file; ParseFacility(yaml) loads it
  /// m: the clear width of each corridor (its zone's name -> width), and the ends of corridors
  /// that end at a wall (dead ends), as "NAME (south end)".
  std::vector<std::pair<std::string, double>> corridors;
  std::vector<std::string> dead_ends;
  double width = 0.0, height = 0.0;  ///< m, the floor's extent
};

/// Draws a floor. Throws std::invalid_argument for bad settings.
FloorPlan GenerateFloorPlan(const FloorPlanSettings& settings);

}  // namespace wardfleet::map
