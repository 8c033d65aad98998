#include "wardfleet/server/demo_facility.hpp"

#include <yaml-cpp/yaml.h>

#include <cstdio>
#include <stdexcept>

namespace wardfleet::server {

std::string WithCorridorPlaces(std::string_view yaml) {
  YAML::Node root;
  try {
    root = YAML::Load(std::string(yaml));
  } catch (const YAML::Exception& e) {
    throw std::invalid_argument(std::string("facility text: ") + e.what());
  }
  if (!root.IsMap() || !root["places"] || !root["places"].IsSequence()) {
    throw std::invalid_argument("facility text: no 'places' list");
  }
  // The main corridor is y 15.95..18.95; its ISNs (2.9 m up at y 17.45, 70 degrees across) see
  // y 15.42..19.48. The places are on its centre line, where the MPC's wall fields balance (a
  // robot sent to a place off the centre line stops on it, 0.5 m away, and never arrives); they
  // are start places, not destinations: the tour does not send robots to parking places.
  const double xs[kCorridorPlaces] = {12.5, 19.0, 25.0, 29.5, 38.5, 45.0, 50.5, 55.5};
  for (int i = 0; i < kCorridorPlaces; ++i) {
    char name[32];
    std::snprintf(name, sizeof name, "corridor_%02d", i + 1);
    YAML::Node place;
    place["name"] = name;
    place["kind"] = "parking";
    YAML::Node pose;
    pose["x"] = xs[i];
    pose["y"] = 17.45;
    pose["heading_deg"] = 0;
    place["pose"] = pose;
    root["places"].push_back(place);
  }
  if (root["name"]) root["name"] = root["name"].as<std::string>() + "_corridor_places";
  YAML::Emitter out;
  out << root;
  return std::string(out.c_str()) + "\n";
}

}  // namespace wardfleet::server
