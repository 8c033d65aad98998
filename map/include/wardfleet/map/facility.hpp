#pragma once
// The facility: one floor of a hospital as the fleet sees it. Walls, doors, rooms and zones, named
// places and the ceiling sensor nodes (ISNs). The file format is docs/facility-format.md; keep the
// two in step.
//
// All lengths in metres, all angles in radians here (the file writes headings and angles in
// degrees, which is what people measure on a drawing). World frame: x east, y north, z up, the
// floor at z = 0.

#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "wardfleet/controller/geometry.hpp"

namespace wardfleet::map {

using controller::ConvexPolygon;
using controller::Pose2;
using controller::Segment;
using controller::Vec2;

enum class PlaceKind { kBedBay, kPickup, kDropoff, kParking, kCharger, kElevatorLobby };

/// "bed_bay", "pickup", "dropoff", "parking", "charger", "elevator_lobby".
std::string_view ToString(PlaceKind kind);
/// The inverse of ToString; std::nullopt for an unknown name.
std::optional<PlaceKind> ParsePlaceKind(std::string_view name);

/// A wall: a polyline of at least two points, `thickness` wide, centred on the polyline.
struct Wall {
  std::string name;  ///< optional in the file; "wall N" (1-based, file order) when not given
  std::vector<Vec2> points;
  double thickness = 0.15;
};

/// A door: an opening of `width` cut in the wall that passes through `position`, along that wall.
/// A closed door is a wall for the robots (and for the planner); an open one is a gap.
struct Door {
  std::string name;
  Vec2 position = Vec2::Zero();
  double width = 1.6;
  bool open = true;
};

/// A named simple polygon (not necessarily convex): a room or a zone.
struct Area {
  std::string name;
  std::vector<Vec2> polygon;  ///< counter-clockwise after loading
  /// Zones only: the highest speed a robot may drive inside (m/s); unset: no limit of its own.
  std::optional<double> speed_limit;
  /// Zones only: a junction (a lobby, a crossing of corridors) where robots turn and cannot keep
  /// out of each other's way: the fleet lets one robot at a time drive through it (docs/lifecycle.md,
  /// "Narrow sections"). Must be convex.
  bool junction = false;
  /// Zones only: a corridor the fleet treats as one lane however wide it is (robots turning into
  /// its doors sweep it whole): reserved in segments like a narrow corridor (docs/lifecycle.md,
  /// "Narrow sections"). Must be a rectangle; not with `junction`.
  bool one_lane = false;
};

/// A named pose a robot can be sent to.
struct Place {
  std::string name;
  PlaceKind kind = PlaceKind::kParking;
  Pose2 pose;  ///< heading: the heading the robot has when it is there (bed: head first)
  /// The room it is in, empty when it is in none (a corridor). The file may name it (the room must
  /// exist and contain the pose); otherwise the loader sets the first room containing the pose.
  std::string room;
  /// Where a robot comes to rest before it moves straight into the place, and moves out to when
  /// it leaves (at the place's heading): for tight places (an alcove 0.3 m deeper than a bed is
  /// wide) that only a straight move fits. Optional; docs/facility-format.md, section 9.
  std::optional<Vec2> approach;
};

/// A ceiling sensor node. It looks straight down; its field of view is a rectangular pyramid,
/// `fov_x` wide along its own x axis (rotated by `yaw` from world +x) and `fov_y` across it.
struct IsnMount {
  std::string id;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  ///< m; z is the mounting height
  double yaw = 0.0;                                    ///< rad
  double fov_x = 1.5708;                               ///< rad, full angle
  double fov_y = 1.5708;                               ///< rad, full angle
  double range = 6.0;                                  ///< m, the farthest return it reports
  double detection_rate = 10.0;                        ///< Hz, object detections
  double cloud_rate = 2.0;                             ///< Hz, point clouds

  /// The floor (z = 0) area it sees: the footprint of its pyramid, clipped by its range (as a
  /// polygon: the pyramid's rectangle when the range reaches its corners, else the rectangle with
  /// its corners cut by the range circle, approximated).
  std::vector<Vec2> FloorCoverage(double z = 0.0) const;
  /// Whether the point is inside the field of view and range.
  bool Sees(const Eigen::Vector3d& point) const;
};

/// A static obstacle fixed to the floor (a counter, a shelf): a simple polygon, full height.
struct Fixture {
  std::string name;
  std::vector<Vec2> polygon;
};

struct Facility {
  std::string name;           ///< the file's `name`; the file's stem when it has none
  std::string description;    ///< free text, optional
  std::vector<Vec2> outline;  ///< the floor's boundary, counter-clockwise; everything is inside
  std::vector<Wall> walls;
  std::vector<Door> doors;
  std::vector<Area> rooms;
  std::vector<Area> zones;
  std::vector<Place> places;
  std::vector<IsnMount> isns;
  std::vector<Fixture> fixtures;
  /// The height band robots and what they meet occupy (m above the floor): the map's 2D view is
  /// the occupancy of this band.
  double band_min = 0.05;
  double band_max = 2.0;
  std::string source;  ///< the file it was read from, or "<built-in default ward>"

  const Place* FindPlace(std::string_view name) const;
  const Area* FindRoom(std::string_view name) const;
  /// The first zone (file order) containing p, or nullptr. Files list specific zones (slow zones)
  /// before the areas they lie in (corridors), so this is the most specific one.
  const Area* ZoneAt(const Vec2& p) const;
  /// Whether some ISN sees the floor point p (IsnMount::Sees at z = 0): the server localises a
  /// robot only from the detections of its centre, so a robot standing where this is false is
  /// never localised.
  bool SeenByIsn(const Vec2& p) const;

  /// Everything that is solid at robot height as convex pieces: each wall polyline segment as a
  /// thickened rectangle with the open doors cut out (closed doors stay solid), and each fixture
  /// (a non-convex fixture split into convex pieces).
  ///
  /// At a joint where a polyline turns (and at the closing point of a closed polyline), both
  /// segments' rectangles run on by half the thickness, so corners have no gap; polyline ends are
  /// not extended (a wall ending on another wall's centre line joins it). An open door splits its
  /// segment's rectangle into the pieces either side of the opening. Computed on each call.
  std::vector<ConvexPolygon> SolidPieces() const;
  /// The faces of SolidPieces() as segments (what the controller's boundary APF takes).
  std::vector<Segment> SolidFaces() const;
  /// The door's axis: the unit vector along the wall it is cut in.
  Vec2 DoorAxis(const Door& door) const;
};

/// Whether p is inside the simple polygon (crossing-number test; a point on the boundary may go
/// either way).
bool PolygonContains(std::span<const Vec2> polygon, const Vec2& p);

/// Reads and checks a facility file. Throws std::invalid_argument with "FILE:LINE: what" for
/// anything malformed or inconsistent: unknown keys, unknown place kinds, non-finite numbers, a
/// self-intersecting room or zone, a place inside a wall or outside the floor, a door on no wall,
/// an ISN outside the floor, repeated names (docs/facility-format.md lists every check and its
/// message); "PATH: cannot open facility file: ..." when the file cannot be read.
Facility LoadFacility(const std::string& path);
/// The same from text; `source` names it in messages.
Facility ParseFacility(std::string_view yaml_text, const std::string& source);
/// The built-in default ward (facilities/default_ward.yaml, compiled in), parsed on first use with
/// source "<built-in default ward>"; the same object on every call.
const Facility& DefaultFacility();

/// The facility's place names nearest to `name` (case-insensitive: those containing it, else the
/// three of least edit distance), nearest first: what an "unknown place" message suggests.
std::vector<std::string> ClosestPlaces(const Facility& facility, std::string_view name);
/// The place called `name`; throws std::invalid_argument "unknown place 'NAME' in facility 'F';
/// closest: ..." otherwise.
const Place& RequirePlace(const Facility& facility, std::string_view name);
/// The built-in ward's YAML text.
std::string_view DefaultFacilityYaml();

}  // namespace wardfleet::map
