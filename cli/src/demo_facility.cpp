#include "wardfleet/cli/demo_facility.hpp"

#include <yaml-cpp/yaml.h>

#include <cstdio>
#include <stdexcept>

namespace wardfleet::cli {

std::string WithPlaces(std::string_view yaml, std::span<const ExtraPlace> places,
                       std::span<const ExtraRoom> rooms) {
  YAML::Node root;
  try {
    root = YAML::Load(std::string(yaml));
  } catch (const YAML::Exception& e) {
    throw std::invalid_argument(std::string("facility text: ") + e.what());
  }
  if (!root.IsMap() || !root["places"] || !root["places"].IsSequence()) {
    throw std::invalid_argument("facility text: no 'places' list");
  }
  for (const ExtraPlace& p : places) {
    YAML::Node place;
    place["name"] = p.name;
    place["kind"] = p.kind;
    YAML::Node pose;
    pose["x"] = p.x;
    pose["y"] = p.y;
    pose["heading_deg"] = p.heading_deg;
    place["pose"] = pose;
    root["places"].push_back(place);
  }
  for (const ExtraRoom& r : rooms) {
    YAML::Node room;
    room["name"] = r.name;
    for (const auto& [x, y] : r.polygon) {
      YAML::Node point;
      point.push_back(x);
      point.push_back(y);
      room["polygon"].push_back(point);
    }
    root["rooms"].push_back(room);
  }
  if (root["name"]) root["name"] = root["name"].as<std::string>() + "_plus";
  YAML::Emitter out;
  out << root;
  return std::string(out.c_str()) + "\n";
}

std::vector<ExtraPlace> CorridorPlaces() {
  // The main corridor is y 15.95..18.95; its ISNs (2.9 m up at y 17.45, 70 degrees across) see
  // y 15.42..19.48. The places are on its centre line, where the MPC's wall fields balance (a
  // robot sent to a place off the centre line stops on it, 0.5 m away, and never arrives); they
  // are start places, not destinations: the tour does not send robots to parking places.
  // x: between the room doors' approaches, under an ISN.
  const double xs[] = {12.5, 19.0, 25.0, 29.5, 38.5, 45.0, 50.5, 55.5};
  std::vector<ExtraPlace> out;
  for (std::size_t i = 0; i < std::size(xs); ++i) {
    char name[32];
    std::snprintf(name, sizeof name, "corridor_%02zu", i + 1);
    out.push_back({name, "parking", xs[i], 17.45, 0.0});
  }
  return out;
}

std::string WithCorridorPlaces(std::string_view yaml) {
  const std::vector<ExtraPlace> places = CorridorPlaces();
  return WithPlaces(yaml, places);
}

}  // namespace wardfleet::cli
