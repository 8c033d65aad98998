#pragma once
// Start places for the demo and the end-to-end tests (docs/server.md, "Where robots can start").
//
// The server localises a robot only from ISN detections (robots publish no pose), so a robot must
// start where an ISN sees it. In the built-in ward the ISNs cover the corridors, the lift lobby
// and the link to radiology, but not the rooms, the parking and charging alcoves (their centres
// lie 0.3 m outside the main corridor's ISNs' fields of view) or the supply rooms: a robot started
// there is never seen and never commanded. WithCorridorPlaces adds parking places on the centre
// line of the main corridor, each under an ISN, where robots can start, and leaves everything
// else as it is.

#include <array>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace wardfleet::cli {

/// A place to add to a facility (the file's units: metres and degrees).
struct ExtraPlace {
  std::string name;
  std::string kind = "parking";  ///< a place kind of docs/facility-format.md
  double x = 0.0;
  double y = 0.0;
  double heading_deg = 0.0;
};

/// A room to add (metres, counter-clockwise or not). The simulator's people do not walk through
/// rooms and its walkways skip places in them (docs/sim.md): a room over a stretch of corridor
/// keeps people from walking into robots standing there (they do not avoid robots).
struct ExtraRoom {
  std::string name;
  std::vector<std::array<double, 2>> polygon;
};

/// The facility text `yaml` with `places` appended to its places, `rooms` to its rooms and "_plus"
/// to its name. Throws std::invalid_argument when the text is not a facility with a `places` list.
std::string WithPlaces(std::string_view yaml, std::span<const ExtraPlace> places,
                       std::span<const ExtraRoom> rooms = {});

/// corridor_01 .. corridor_08, west to east on the main corridor's centre line, facing east.
std::vector<ExtraPlace> CorridorPlaces();

/// WithPlaces(yaml, CorridorPlaces()).
std::string WithCorridorPlaces(std::string_view yaml);

}  // namespace wardfleet::cli
