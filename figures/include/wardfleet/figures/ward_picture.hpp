#pragma once
// The floor plan as a picture (figures/src/ward_picture.cpp): what `map render` draws, and the
// floor under a fleet scenario's tracks. Walls, fixtures and doors, rooms, slow and no-go zones,
// places by kind, ISN coverage, what the ISNs observed, then routes, tracks and labels on top
// (labels placed where they cover nothing drawn). PNG, through plot.hpp.

#include <memory>
#include <span>
#include <string>
#include <vector>

#include "wardfleet/controller/geometry.hpp"
#include "wardfleet/controller/settings.hpp"
#include "wardfleet/figures/plot.hpp"
#include "wardfleet/map/world_map.hpp"
#include "wardfleet/runs/fleet_runner.hpp"

namespace wardfleet::figures {

/// A picture of `world`'s facility, `width_px` wide (the height follows the floor's shape), for a
/// robot of `footprint` (its routes' footprints and end markers). Draw in the order of the
/// functions below: the legend first, then the floor, then what goes on it, then the labels.
class WardPicture {
 public:
  WardPicture(const map::WorldMap& world, const controller::VehicleGeometry& footprint,
              int width_px);
  ~WardPicture();
  WardPicture(const WardPicture&) = delete;
  WardPicture& operator=(const WardPicture&) = delete;

  /// The legend's entries, before anything is drawn. `ends`: a route was asked for; `route`: and
  /// found; `sections`: DrawSections will draw the traffic sections.
  void Legend(bool ends, bool route, bool sections = false);
  void DrawFloor();
  void DrawIsns();
  void DrawZones();
  /// The traffic sections the fleet reserves (fleet::NarrowSections, given by the caller): lanes
  /// (narrow corridors, in their segments) and junctions.
  struct Section {
    std::vector<controller::Vec2> polygon;
    bool junction = false;
  };
  void DrawSections(const std::vector<Section>& sections);
  /// The cells the ISNs have seen occupied (the world map's observed layer).
  void DrawObserved();
  void DrawSolid();
  void DrawPlaces();
  /// A planned route (its poses, footprints every 2 m) and its trajectory's points at
  /// `sample_time` s apart (a time mark every 10 s).
  void DrawRoute(std::span<const controller::Pose2> route,
                 std::span<const controller::Vec2> trajectory, double sample_time);
  /// One robot's track in a fleet run: its path, its footprint every 4 s and at the end, the start
  /// as a dot, and a legend entry.
  void DrawTrack(const std::string& label, const std::vector<controller::Pose2>& poses, double dt,
                 double length, double width, plot::Color color);
  /// People and objects of a fleet run: their outline every few seconds.
  void DrawObstacleTrack(const std::vector<controller::ConvexPolygon>& outlines, plot::Color color);
  void DrawEnds(const controller::Pose2& start, const controller::Pose2& goal, bool ok);
  void SetTitles(const std::string& figure, const std::string& axes);
  /// The rooms' and places' names; those in `emphasised` (the route's ends) in bold.
  void DrawLabels(const std::vector<std::string>& emphasised);
  /// Throws std::runtime_error naming the path when it cannot be written.
  void Save(const std::string& path);

 private:
  class Impl;
  std::unique_ptr<Impl> impl_;
};

/// A PNG of a fleet scenario's run on its facility: every robot's track and footprints, the people.
/// Throws std::runtime_error when the file cannot be written.
void WriteFleetFigure(const runs::FleetRunResult& run, const std::string& path);

}  // namespace wardfleet::figures
