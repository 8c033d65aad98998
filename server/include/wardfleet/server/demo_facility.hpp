#pragma once
// Start places for the demo and the end-to-end tests (docs/server.md, "Where robots can start").
//
// The server localises a robot only from ISN detections (robots publish no pose), so a robot must
// start where an ISN sees it. In the built-in ward the ISNs cover the corridors, the lift lobby
// and the link to radiology, but not the rooms, the parking and charging alcoves (their centres
// lie 0.3 m outside the main corridor's ISNs' fields of view) or the supply rooms: a robot started
// there is never seen and never commanded. WithCorridorPlaces adds parking places on the centre
// line of the main corridor, each under an ISN, where robots can start (and the tour can send
// them), and leaves everything else as it is.

#include <string>
#include <string_view>

namespace wardfleet::server {

/// Names of the places WithCorridorPlaces adds: corridor_01 .. corridor_08, west to east.
inline constexpr int kCorridorPlaces = 8;

/// The facility text `yaml` (the built-in ward's) with the corridor places appended to its places.
/// Throws std::invalid_argument when the text is not a facility with a `places` list.
std::string WithCorridorPlaces(std::string_view yaml);

}  // namespace wardfleet::server
