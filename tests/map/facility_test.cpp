#include "wardfleet/map/facility.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <deque>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#ifndef WARDFLEET_SOURCE_DIR
#define WARDFLEET_SOURCE_DIR "."
#endif

namespace wardfleet::map {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kBedLength = 2.6;
constexpr double kBedWidth = 1.0;

std::string SourcePath(const std::string& relative) {
  return std::string(WARDFLEET_SOURCE_DIR) + "/" + relative;
}

std::string ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

// The message ParseFacility throws for `text` (or a marker when it does not throw).
std::string ErrorOf(const std::string& text) {
  try {
    ParseFacility(text, "ward.yaml");
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "<no error>";
}

::testing::AssertionResult Contains(const std::string& message, const std::string& part) {
  if (message.find(part) != std::string::npos) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "'" << message << "' does not contain '" << part << "'";
}

struct Box {
  double x0, y0, x1, y1;
  double width() const { return x1 - x0; }
  double height() const { return y1 - y0; }
};

Box BoundsOf(const std::vector<Vec2>& polygon) {
  Box b{1e9, 1e9, -1e9, -1e9};
  for (const Vec2& p : polygon) {
    b.x0 = std::min(b.x0, p.x());
    b.y0 = std::min(b.y0, p.y());
    b.x1 = std::max(b.x1, p.x());
    b.y1 = std::max(b.y1, p.y());
  }
  return b;
}

bool InsidePolygon(const std::vector<Vec2>& poly, const Vec2& p) {
  bool inside = false;
  for (std::size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++) {
    if ((poly[i].y() > p.y()) != (poly[j].y() > p.y())) {
      const double x = poly[i].x() + (p.y() - poly[i].y()) * (poly[j].x() - poly[i].x()) /
                                         (poly[j].y() - poly[i].y());
      if (p.x() < x) inside = !inside;
    }
  }
  return inside;
}

double BoundaryDistance(const std::vector<Vec2>& poly, const Vec2& p) {
  double d = 1e9;
  for (std::size_t i = 0; i < poly.size(); ++i) {
    d = std::min(
        d, controller::PointSegmentDistance(p, Segment{poly[i], poly[(i + 1) % poly.size()]}));
  }
  return d;
}

// The least distance from the rectangle to any solid piece (0 when it overlaps one).
double Clearance(const std::vector<ConvexPolygon>& solids, const Pose2& pose, double length,
                 double width) {
  const ConvexPolygon foot = ConvexPolygon::Rectangle(pose, length, width);
  double d = 1e9;
  for (const ConvexPolygon& s : solids) d = std::min(d, controller::Distance(foot, s).distance);
  return d;
}

double SignedArea(const std::vector<Vec2>& poly) {
  double a = 0.0;
  for (std::size_t i = 0; i < poly.size(); ++i) {
    const Vec2& p = poly[i];
    const Vec2& q = poly[(i + 1) % poly.size()];
    a += p.x() * q.y() - p.y() * q.x();
  }
  return 0.5 * a;
}

const Facility& Ward() { return DefaultFacility(); }

std::vector<const Place*> PlacesOfKind(const Facility& f, PlaceKind kind) {
  std::vector<const Place*> out;
  for (const Place& p : f.places) {
    if (p.kind == kind) out.push_back(&p);
  }
  return out;
}

const Area* FindZone(const Facility& f, std::string_view name) {
  for (const Area& z : f.zones) {
    if (z.name == name) return &z;
  }
  return nullptr;
}

// Doors whose position lies on the boundary of the area (within a wall's thickness).
std::vector<const Door*> DoorsOf(const Facility& f, const Area& area) {
  std::vector<const Door*> out;
  for (const Door& d : f.doors) {
    if (BoundaryDistance(area.polygon, d.position) <= 0.2) out.push_back(&d);
  }
  return out;
}

// --- The built-in default ward ------------------------------------------------------------------

TEST(DefaultWard, LoadsFromTheBuiltInText) {
  const Facility& f = Ward();
  EXPECT_EQ(f.source, "<built-in default ward>");
  EXPECT_EQ(f.name, "default_ward");
  EXPECT_EQ(&DefaultFacility(), &f) << "parsed once";
  EXPECT_FALSE(f.description.empty());
  // About 60 m x 25 m, plus the link corridor's stub leaving it.
  const Box b = BoundsOf(f.outline);
  EXPECT_NEAR(b.x1, 60.0, 1e-9);
  EXPECT_NEAR(b.y1 - b.y0, 25.0, 1e-9);
  EXPECT_LT(b.x0, -5.0) << "the link corridor leaves the floor to the west";
  EXPECT_GT(SignedArea(f.outline), 0.0) << "stored counter-clockwise";
  EXPECT_DOUBLE_EQ(f.band_min, 0.05);
  EXPECT_DOUBLE_EQ(f.band_max, 2.0);
}

TEST(DefaultWard, TheBuiltInTextIsTheShippedFile) {
  EXPECT_EQ(DefaultFacilityYaml(), ReadFile(SourcePath("facilities/default_ward.yaml")));
  const Facility loaded = LoadFacility(SourcePath("facilities/default_ward.yaml"));
  EXPECT_EQ(loaded.source, SourcePath("facilities/default_ward.yaml"));
  EXPECT_EQ(loaded.places.size(), Ward().places.size());
  EXPECT_EQ(loaded.SolidPieces().size(), Ward().SolidPieces().size());
}

TEST(DefaultWard, AllNamesAreLowercaseWithUnderscores) {
  const Facility& f = Ward();
  std::vector<std::string> names;
  for (const Wall& x : f.walls) names.push_back(x.name);
  for (const Door& x : f.doors) names.push_back(x.name);
  for (const Area& x : f.rooms) names.push_back(x.name);
  for (const Area& x : f.zones) names.push_back(x.name);
  for (const Place& x : f.places) names.push_back(x.name);
  for (const IsnMount& x : f.isns) names.push_back(x.id);
  for (const Fixture& x : f.fixtures) names.push_back(x.name);
  for (const std::string& n : names) {
    EXPECT_FALSE(n.empty());
    for (char c : n) {
      EXPECT_TRUE((c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_') << n;
    }
  }
}

TEST(DefaultWard, TwentySinglePatientRoomsEachWithABedDoorAndOneBedBay) {
  const Facility& f = Ward();
  for (int i = 1; i <= 20; ++i) {
    const std::string name = (i < 10 ? "room_0" : "room_") + std::to_string(i);
    const Area* room = f.FindRoom(name);
    ASSERT_NE(room, nullptr) << name;
    const Box b = BoundsOf(room->polygon);
    EXPECT_GE(std::min(b.width(), b.height()), 4.0) << name;
    EXPECT_GE(std::max(b.width(), b.height()), 5.0) << name;
    const std::vector<const Door*> doors = DoorsOf(f, *room);
    ASSERT_EQ(doors.size(), 1u) << name;
    EXPECT_GE(doors[0]->width, 1.6) << name;
    EXPECT_TRUE(doors[0]->open) << name;
    int bays = 0;
    for (const Place& p : f.places) {
      if (p.room == name) {
        EXPECT_EQ(p.kind, PlaceKind::kBedBay) << p.name;
        ++bays;
      }
    }
    EXPECT_EQ(bays, 1) << name;
  }
  EXPECT_EQ(PlacesOfKind(f, PlaceKind::kBedBay).size(), 20u);
}

// A 2.6 m x 1.0 m bed with 0.15 m to spare all round: the bay's reference point is at least
// 1.3 + 0.15 = 1.45 m from any wall along the bed and 0.5 + 0.15 = 0.65 m across it.
TEST(DefaultWard, EveryBedBayHoldsABedWithMarginAndIsClearOfTheDoorSwing) {
  const Facility& f = Ward();
  const std::vector<ConvexPolygon> solids = f.SolidPieces();
  for (const Place* bay : PlacesOfKind(f, PlaceKind::kBedBay)) {
    EXPECT_GT(Clearance(solids, bay->pose, 2 * 1.45, 2 * 0.65), 0.0) << bay->name;
    // Head to the head wall: the nearest wall ahead of the bed is less than 1.0 m from its head.
    const Vec2 ahead(std::cos(bay->pose.heading), std::sin(bay->pose.heading));
    const Vec2 head = Vec2(bay->pose.x, bay->pose.y) + ahead * (kBedLength / 2);
    double to_wall = 1e9;
    for (double s = 0.0; s < 3.0; s += 0.01) {
      const Vec2 q = head + ahead * s;
      bool solid = false;
      for (const ConvexPolygon& piece : solids) solid = solid || piece.Contains(q);
      if (solid) {
        to_wall = s;
        break;
      }
    }
    EXPECT_LT(to_wall, 1.0) << bay->name;
    EXPECT_GT(to_wall, 0.15) << bay->name;
    // Door leaves (half the width each, double-leaf) sweep a half-width deep band either side.
    const Area* room = f.FindRoom(bay->room);
    ASSERT_NE(room, nullptr) << bay->name;
    const ConvexPolygon bed = ConvexPolygon::Rectangle(bay->pose, kBedLength, kBedWidth);
    for (const Door* door : DoorsOf(f, *room)) {
      const Vec2 axis = f.DoorAxis(*door);
      const ConvexPolygon swing = ConvexPolygon::Rectangle(
          Pose2{door->position.x(), door->position.y(), std::atan2(axis.y(), axis.x())},
          door->width, door->width);
      EXPECT_FALSE(controller::Distance(bed, swing).overlap) << bay->name << " / " << door->name;
    }
  }
}

TEST(DefaultWard, EveryPlaceHoldsABedOnFreeFloor) {
  const Facility& f = Ward();
  const std::vector<ConvexPolygon> solids = f.SolidPieces();
  for (const Place& p : f.places) {
    EXPECT_GE(Clearance(solids, p.pose, kBedLength, kBedWidth), 0.15) << p.name;
  }
}

TEST(DefaultWard, SupportRoomsHavePickupsAndDropoffsBehindBedDoors) {
  const Facility& f = Ward();
  for (const auto& [room_name, kind] : {std::pair{"clean_supply", PlaceKind::kPickup},
                                        std::pair{"soiled_utility", PlaceKind::kDropoff}}) {
    const Area* room = f.FindRoom(room_name);
    ASSERT_NE(room, nullptr) << room_name;
    int count = 0;
    for (const Place& p : f.places) {
      if (p.room == room_name) {
        EXPECT_EQ(p.kind, kind) << p.name;
        ++count;
      }
    }
    EXPECT_GE(count, 1) << room_name;
    const std::vector<const Door*> doors = DoorsOf(f, *room);
    ASSERT_FALSE(doors.empty()) << room_name;
    for (const Door* d : doors) EXPECT_GE(d->width, 1.6) << d->name;
  }
}

TEST(DefaultWard, ElevatorLobbyAtTheWestEndWithTwoLiftPlaces) {
  const Facility& f = Ward();
  const Area* lobby = f.FindRoom("elevator_lobby");
  ASSERT_NE(lobby, nullptr);
  EXPECT_LT(BoundsOf(lobby->polygon).x1, 10.0);
  const std::vector<const Place*> lifts = PlacesOfKind(f, PlaceKind::kElevatorLobby);
  ASSERT_GE(lifts.size(), 2u);
  for (const Place* p : lifts) EXPECT_EQ(p->room, "elevator_lobby") << p->name;
  // Each lift's door is closed (a wall for the robots) and the lift place faces it.
  for (const char* door_name : {"lift_a_door", "lift_b_door"}) {
    const auto door = std::find_if(f.doors.begin(), f.doors.end(),
                                   [&](const Door& d) { return d.name == door_name; });
    ASSERT_NE(door, f.doors.end()) << door_name;
    EXPECT_FALSE(door->open);
  }
  // Slow zones at the lobby's doors: to the main and side corridors and into the radiology link.
  for (const char* door_name : {"lobby_main_door", "lobby_side_door", "radiology_link_door"}) {
    const auto door = std::find_if(f.doors.begin(), f.doors.end(),
                                   [&](const Door& d) { return d.name == door_name; });
    ASSERT_NE(door, f.doors.end()) << door_name;
    EXPECT_TRUE(door->open) << door_name;
    EXPECT_GE(door->width, 1.6) << door_name;
    const Area* zone = f.ZoneAt(door->position);
    ASSERT_NE(zone, nullptr) << door_name;
    ASSERT_TRUE(zone->speed_limit.has_value()) << door_name;
    EXPECT_LE(*zone->speed_limit, 0.6) << door_name;
  }
  // The two corridor doors are in the lobby's own wall.
  EXPECT_EQ(DoorsOf(f, *lobby).size(), 6u) << "2 corridors, 2 lifts, 2 stairs";
}

TEST(DefaultWard, RadiologyAtTheEndOfTheLinkCorridor) {
  const Facility& f = Ward();
  const Place* radiology = f.FindPlace("radiology");
  ASSERT_NE(radiology, nullptr);
  EXPECT_TRUE(radiology->kind == PlaceKind::kDropoff || radiology->kind == PlaceKind::kPickup);
  EXPECT_TRUE(radiology->room.empty());
  EXPECT_LT(radiology->pose.x, 0.0) << "outside the ward's block, in the link";
  const Area* link = FindZone(f, "corridor_radiology_link");
  ASSERT_NE(link, nullptr);
  EXPECT_TRUE(InsidePolygon(link->polygon, {radiology->pose.x, radiology->pose.y}));
  EXPECT_NEAR(std::min(BoundsOf(link->polygon).width(), BoundsOf(link->polygon).height()), 2.4,
              1e-9);
}

TEST(DefaultWard, NurseStationHasACounterAndASlowZone) {
  const Facility& f = Ward();
  const Area* station = f.FindRoom("nurse_station");
  ASSERT_NE(station, nullptr);
  const auto counter = std::find_if(f.fixtures.begin(), f.fixtures.end(), [](const Fixture& x) {
    return x.name == "nurse_station_counter";
  });
  ASSERT_NE(counter, f.fixtures.end());
  for (const Vec2& v : counter->polygon) {
    EXPECT_TRUE(InsidePolygon(station->polygon, v)) << v.transpose();
    const Area* zone = f.ZoneAt(v);
    ASSERT_NE(zone, nullptr);
    ASSERT_TRUE(zone->speed_limit.has_value());
    EXPECT_NEAR(*zone->speed_limit, 0.6, 1e-12);
  }
  // The main corridor in front of it is slow too.
  const Box s = BoundsOf(station->polygon);
  const Area* in_front = f.ZoneAt({0.5 * (s.x0 + s.x1), 17.45});
  ASSERT_NE(in_front, nullptr);
  EXPECT_EQ(in_front->name, "slow_nurse_station");
}

// The corridors' zones are their clear floor: nothing solid inside, and as wide as stated.
TEST(DefaultWard, CorridorsAreClearAndAsWideAsStated) {
  const Facility& f = Ward();
  const std::vector<ConvexPolygon> solids = f.SolidPieces();
  const std::vector<std::pair<std::string, double>> corridors = {{"corridor_main", 3.0},
                                                                 {"corridor_side", 2.4},
                                                                 {"corridor_cross_middle", 2.4},
                                                                 {"corridor_cross_east", 2.4},
                                                                 {"corridor_radiology_link", 2.4}};
  for (const auto& [name, width] : corridors) {
    const Area* zone = FindZone(f, name);
    ASSERT_NE(zone, nullptr) << name;
    EXPECT_FALSE(zone->speed_limit.has_value()) << name;
    const Box b = BoundsOf(zone->polygon);
    EXPECT_NEAR(std::min(b.width(), b.height()), width, 1e-9) << name;
    const ConvexPolygon inner =
        ConvexPolygon::Rectangle(Pose2{0.5 * (b.x0 + b.x1), 0.5 * (b.y0 + b.y1), 0.0},
                                 b.width() - 0.002, b.height() - 0.002);
    for (const ConvexPolygon& s : solids) {
      ASSERT_FALSE(controller::Distance(inner, s).overlap)
          << name << " has something solid near " << s.Centroid().transpose();
    }
  }
}

TEST(DefaultWard, ParkingAndChargingAlcovesKeepTheMainCorridorClear) {
  const Facility& f = Ward();
  const Area* corridor = FindZone(f, "corridor_main");
  ASSERT_NE(corridor, nullptr);
  const std::vector<ConvexPolygon> solids = f.SolidPieces();
  const Box c = BoundsOf(corridor->polygon);
  const std::vector<const Place*> parking = PlacesOfKind(f, PlaceKind::kParking);
  const std::vector<const Place*> chargers = PlacesOfKind(f, PlaceKind::kCharger);
  EXPECT_GE(parking.size(), 2u);
  EXPECT_GE(chargers.size(), 2u);
  std::vector<const Place*> all = parking;
  all.insert(all.end(), chargers.begin(), chargers.end());
  for (const Place* p : all) {
    EXPECT_TRUE(p->room.empty()) << p->name;
    // Along the wall, and the whole bed outside the corridor's clear width.
    EXPECT_NEAR(std::abs(std::sin(p->pose.heading)), 0.0, 1e-9) << p->name;
    const ConvexPolygon bed = ConvexPolygon::Rectangle(p->pose, kBedLength, kBedWidth);
    for (const Vec2& v : bed.vertices()) EXPECT_LT(v.y(), c.y0) << p->name;
    EXPECT_LT(c.y0 - p->pose.y, 1.4) << p->name << " is in an alcove off the main corridor";
    // The alcove is at least 3.2 m long and 1.4 m deep: the 3.2 x 1.4 box round the bed is free.
    const Pose2 alcove{p->pose.x, c.y0 - 0.7, 0.0};
    EXPECT_GT(Clearance(solids, alcove, 3.2, 1.4 - 0.002), 0.0) << p->name;
  }
}

// --- ISN coverage -------------------------------------------------------------------------------

std::vector<Vec2> SamplePoints(const std::vector<Vec2>& polygon, double step) {
  const Box b = BoundsOf(polygon);
  std::vector<Vec2> out;
  // From just inside one edge to just inside the other, every `step`, the last one on the edge.
  const double eps = 1e-6;
  auto axis = [&](double lo, double hi) {
    std::vector<double> v;
    for (double t = lo + eps; t < hi - eps; t += step) v.push_back(t);
    v.push_back(hi - eps);
    return v;
  };
  for (double x : axis(b.x0, b.x1)) {
    for (double y : axis(b.y0, b.y1)) {
      if (InsidePolygon(polygon, {x, y})) out.emplace_back(x, y);
    }
  }
  return out;
}

TEST(DefaultWard, IsnsAreCeilingMountedAsSpecified) {
  const Facility& f = Ward();
  EXPECT_GE(f.isns.size(), 20u);
  for (const IsnMount& isn : f.isns) {
    EXPECT_NEAR(isn.position.z(), 2.9, 1e-9) << isn.id;
    EXPECT_NEAR(isn.fov_x, 90 * kDeg, 1e-9) << isn.id;
    // The six over the parking and charger alcoves see 80 degrees across, so that a robot
    // parked there is localised (facilities/default_ward.yaml).
    const bool over_depot = isn.id == "isn_03" || isn.id == "isn_04" ||
                            (isn.id >= "isn_11" && isn.id <= "isn_14");
    EXPECT_NEAR(isn.fov_y, (over_depot ? 80 : 70) * kDeg, 1e-9) << isn.id;
    EXPECT_NEAR(isn.range, 6.0, 1e-9) << isn.id;
    EXPECT_NEAR(isn.detection_rate, 10.0, 1e-9) << isn.id;
    EXPECT_NEAR(isn.cloud_rate, 2.0, 1e-9) << isn.id;
  }
}

// Every corridor point (every 0.5 m, on the floor) is seen by at least one ISN, most by two.
TEST(DefaultWard, IsnsCoverEveryCorridorTheLobbyAndTheLink) {
  const Facility& f = Ward();
  std::vector<const Area*> areas;
  for (const char* name : {"corridor_main", "corridor_side", "corridor_cross_middle",
                           "corridor_cross_east", "corridor_radiology_link"}) {
    areas.push_back(FindZone(f, name));
    ASSERT_NE(areas.back(), nullptr) << name;
  }
  areas.push_back(f.FindRoom("elevator_lobby"));
  ASSERT_NE(areas.back(), nullptr);
  for (const Area* area : areas) {
    const std::vector<Vec2> points = SamplePoints(area->polygon, 0.5);
    ASSERT_GT(points.size(), 20u) << area->name;
    std::size_t twice = 0;
    for (const Vec2& p : points) {
      int seen = 0;
      for (const IsnMount& isn : f.isns) seen += isn.Sees({p.x(), p.y(), 0.0}) ? 1 : 0;
      EXPECT_GE(seen, 1) << area->name << " at " << p.transpose();
      if (seen >= 2) ++twice;
    }
    EXPECT_GT(static_cast<double>(twice), 0.5 * static_cast<double>(points.size()))
        << area->name << ": " << twice << " of " << points.size() << " seen twice";
  }
}

TEST(IsnMount, SeesWithinItsPyramidAndRange) {
  IsnMount isn;
  isn.position = {10.0, 5.0, 3.0};
  isn.yaw = 90 * kDeg;  // its x axis along world y
  isn.fov_x = 90 * kDeg;
  isn.fov_y = 60 * kDeg;
  isn.range = 5.0;
  // On the floor: 3 m down, so +-3 m along world y (tan 45 = 1) and +-1.732 m along world x.
  EXPECT_TRUE(isn.Sees({10.0, 5.0, 0.0}));
  EXPECT_TRUE(isn.Sees({10.0, 7.9, 0.0}));
  EXPECT_FALSE(isn.Sees({10.0, 8.1, 0.0}));
  EXPECT_TRUE(isn.Sees({11.7, 5.0, 0.0}));
  EXPECT_FALSE(isn.Sees({11.8, 5.0, 0.0}));
  // Corner (1.7, 2.9) at 3 m down: sqrt(1.7^2 + 2.9^2 + 9) = 4.53 m, within range.
  EXPECT_TRUE(isn.Sees({11.7, 7.9, 0.0}));
  isn.range = 4.0;
  EXPECT_FALSE(isn.Sees({11.7, 7.9, 0.0}));
  EXPECT_FALSE(isn.Sees({10.0, 5.0, 3.5})) << "above the sensor";
}

TEST(IsnMount, FloorCoverageIsThePyramidsFootprintCutByTheRange) {
  IsnMount isn;
  isn.position = {0.0, 0.0, 2.0};
  isn.fov_x = 90 * kDeg;
  isn.fov_y = 90 * kDeg;
  isn.range = 10.0;
  // 2 m down: a 4 m x 4 m square, counter-clockwise.
  std::vector<Vec2> c = isn.FloorCoverage();
  ASSERT_EQ(c.size(), 4u);
  EXPECT_NEAR(SignedArea(c), 16.0, 1e-9);
  c = isn.FloorCoverage(1.0);  // at 1 m above the floor: 2 m x 2 m
  EXPECT_NEAR(SignedArea(c), 4.0, 1e-9);
  // Range 2.5 m at 2 m down: a 1.5 m disc inside the square (approximated from inside).
  isn.range = 2.5;
  c = isn.FloorCoverage();
  EXPECT_GT(c.size(), 16u);
  EXPECT_LT(SignedArea(c), std::numbers::pi * 1.5 * 1.5);
  EXPECT_GT(SignedArea(c), 0.99 * std::numbers::pi * 1.5 * 1.5);
  for (const Vec2& v : c) EXPECT_TRUE(isn.Sees({v.x() * 0.999, v.y() * 0.999, 0.0}));
  isn.range = 1.5;  // does not reach the floor
  EXPECT_TRUE(isn.FloorCoverage().empty());
}

// --- Reachability -------------------------------------------------------------------------------

// A bed's configuration space on a 0.1 m x 0.1 m x 22.5 degree lattice: a state is free when the
// 2.6 m x 1.0 m footprint with 0.1 m all round touches nothing solid. Moves: 0.1 m along x or y, or
// a turn in place by 22.5 degrees (all four wheels steer, paper Eq. 1-7). This is only the
// geometric necessary condition (a corridor or door too narrow for a bed shows up here); whether
// the MPC can drive it is the planner's and controller's tests.
class BedLattice {
 public:
  explicit BedLattice(const Facility& f) : solids_(f.SolidPieces()) {
    const Box b = BoundsOf(f.outline);
    x0_ = b.x0;
    y0_ = b.y0;
    nx_ = static_cast<int>(std::ceil(b.width() / kStep)) + 1;
    ny_ = static_cast<int>(std::ceil(b.height() / kStep)) + 1;
    state_.assign(static_cast<std::size_t>(nx_) * ny_ * kHeadings, 0);
    bx_ = static_cast<int>(std::ceil(b.width() / kBucket)) + 1;
    by_ = static_cast<int>(std::ceil(b.height() / kBucket)) + 1;
    buckets_.resize(static_cast<std::size_t>(bx_) * by_);
    const double reach = 0.5 * std::hypot(kBedLength + 2 * kMargin, kBedWidth + 2 * kMargin) + 0.01;
    for (std::size_t i = 0; i < solids_.size(); ++i) {
      const std::vector<Vec2> v(solids_[i].vertices().begin(), solids_[i].vertices().end());
      const Box s = BoundsOf(v);
      for (int ix = Bucket(s.x0 - reach - x0_); ix <= Bucket(s.x1 + reach - x0_); ++ix) {
        for (int iy = Bucket(s.y0 - reach - y0_); iy <= Bucket(s.y1 + reach - y0_); ++iy) {
          if (ix >= 0 && iy >= 0 && ix < bx_ && iy < by_) {
            buckets_[static_cast<std::size_t>(iy) * bx_ + ix].push_back(i);
          }
        }
      }
    }
  }

  // Floods from `start`; afterwards Reached() answers for any pose.
  void Flood(const Pose2& start) {
    std::deque<std::size_t> queue;
    const std::size_t s = Index(start);
    if (!Free(s)) return;
    state_[s] = 2;
    queue.push_back(s);
    while (!queue.empty()) {
      const std::size_t i = queue.front();
      queue.pop_front();
      const int h = static_cast<int>(i % kHeadings);
      const int ix = static_cast<int>(i / kHeadings) % nx_;
      const int iy = static_cast<int>(i / kHeadings) / nx_;
      const int moves[6][3] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
      for (const auto& m : moves) {
        const int jx = ix + m[0], jy = iy + m[1], jh = (h + m[2] + kHeadings) % kHeadings;
        if (jx < 0 || jy < 0 || jx >= nx_ || jy >= ny_) continue;
        const std::size_t j = (static_cast<std::size_t>(jy) * nx_ + jx) * kHeadings + jh;
        if (state_[j] == 2 || !Free(j)) continue;
        state_[j] = 2;
        queue.push_back(j);
      }
    }
  }

  bool Reached(const Pose2& pose) const { return state_[Index(pose)] == 2; }

 private:
  static constexpr double kStep = 0.1;
  static constexpr int kHeadings = 16;
  static constexpr double kBucket = 1.0;
  static constexpr double kMargin = 0.10;  // m, all round the bed

  int Bucket(double offset) const { return static_cast<int>(std::floor(offset / kBucket)); }

  std::size_t Index(const Pose2& p) const {
    const int ix = static_cast<int>(std::lround((p.x - x0_) / kStep));
    const int iy = static_cast<int>(std::lround((p.y - y0_) / kStep));
    const double turns = p.heading / (2 * std::numbers::pi) * kHeadings;
    const int h = static_cast<int>(((std::lround(turns) % kHeadings) + kHeadings) % kHeadings);
    return (static_cast<std::size_t>(iy) * nx_ + ix) * kHeadings + h;
  }

  // 0 unknown, 1 blocked, 2 reached, 3 free (not yet reached).
  bool Free(std::size_t i) {
    if (state_[i] == 1) return false;
    if (state_[i] >= 2) return true;
    const int h = static_cast<int>(i % kHeadings);
    const int ix = static_cast<int>(i / kHeadings) % nx_;
    const int iy = static_cast<int>(i / kHeadings) / nx_;
    const Pose2 pose{x0_ + ix * kStep, y0_ + iy * kStep, h * 2 * std::numbers::pi / kHeadings};
    const ConvexPolygon foot =
        ConvexPolygon::Rectangle(pose, kBedLength + 2 * kMargin, kBedWidth + 2 * kMargin);
    bool free = true;
    const int bx = Bucket(pose.x - x0_), by = Bucket(pose.y - y0_);
    for (std::size_t k : buckets_[static_cast<std::size_t>(by) * bx_ + bx]) {
      if (controller::Distance(foot, solids_[k]).overlap) {
        free = false;
        break;
      }
    }
    state_[i] = free ? 3 : 1;
    return free;
  }

  std::vector<ConvexPolygon> solids_;
  double x0_ = 0.0, y0_ = 0.0;
  int nx_ = 0, ny_ = 0, bx_ = 0, by_ = 0;
  std::vector<std::uint8_t> state_;
  std::vector<std::vector<std::size_t>> buckets_;
};

TEST(DefaultWard, EveryPlaceIsReachableByABedFromTheLifts) {
  const Facility& f = Ward();
  const Place* lift = f.FindPlace("lift_a");
  ASSERT_NE(lift, nullptr);
  BedLattice lattice(f);
  lattice.Flood(lift->pose);
  for (const Place& p : f.places) {
    // Either way round: a bed can arrive head or foot first.
    Pose2 reversed = p.pose;
    reversed.heading += std::numbers::pi;
    EXPECT_TRUE(lattice.Reached(p.pose) || lattice.Reached(reversed)) << p.name;
  }
  // And it cannot get anywhere through a closed door: the lift shafts stay out of reach.
  EXPECT_FALSE(lattice.Reached(Pose2{1.6, 16.4, 90 * kDeg}));
}

// --- A small facility, and what the loader makes of it -------------------------------------------

// Two rooms either side of a wall with a door, a fixture, places and an ISN. Line numbers matter:
// the error tests replace single lines.
constexpr const char* kSmall = R"(name: small
outline: [[0, 0], [10, 0], [10, 6], [0, 6]]
walls:
  - {name: middle, points: [[0, 3], [10, 3]], thickness: 0.2}
  - {points: [[4, 6], [4, 4], [6, 4]]}
doors:
  - {name: middle_door, position: [5, 3], width: 1.6}
  - {name: side_door, position: [8, 3], width: 1.0, open: false}
rooms:
  - {name: north, polygon: [[0, 3.1], [0, 6], [10, 6], [10, 3.1]]}
zones:
  - {name: slow, polygon: [[0, 0], [10, 0], [10, 2.9], [0, 2.9]], speed_limit: 0.5}
fixtures:
  - {name: shelf, polygon: [[7, 0.5], [9, 0.5], [9, 2.5], [8.5, 2.5], [8.5, 1], [7, 1]]}
places:
  - {name: park, kind: parking, pose: {x: 2, y: 1.5, heading_deg: 0}}
  - {name: bay, kind: bed_bay, pose: {x: 7, y: 4.5, heading_deg: 90}, room: north}
  - {name: door_spot, kind: pickup, pose: {x: 5, y: 3, heading_deg: 90}}
isns:
  - {id: cam, position: [5, 1.5, 2.9], yaw_deg: 30, fov_y_deg: 70}
)";

// kSmall with line `line` (1-based) replaced by `text` (or removed when text is empty).
std::string WithLine(int line, const std::string& text) {
  std::istringstream in(kSmall);
  std::string out, l;
  for (int n = 1; std::getline(in, l); ++n) {
    if (n == line) {
      if (!text.empty()) out += text + "\n";
    } else {
      out += l + "\n";
    }
  }
  return out;
}

TEST(FacilityFile, SmallFacilityLoads) {
  const Facility f = ParseFacility(kSmall, "small.yaml");
  EXPECT_EQ(f.name, "small");
  EXPECT_EQ(f.source, "small.yaml");
  ASSERT_EQ(f.walls.size(), 2u);
  EXPECT_EQ(f.walls[0].name, "middle");
  EXPECT_DOUBLE_EQ(f.walls[0].thickness, 0.2);
  EXPECT_EQ(f.walls[1].name, "wall 2") << "unnamed walls are numbered in file order";
  EXPECT_DOUBLE_EQ(f.walls[1].thickness, 0.15);
  ASSERT_EQ(f.doors.size(), 2u);
  EXPECT_TRUE(f.doors[0].open);
  EXPECT_FALSE(f.doors[1].open);
  EXPECT_DOUBLE_EQ(f.doors[1].width, 1.0);
  ASSERT_EQ(f.rooms.size(), 1u);
  EXPECT_GT(SignedArea(f.rooms[0].polygon), 0.0) << "the file's clockwise room is stored CCW";
  EXPECT_FALSE(f.rooms[0].speed_limit.has_value());
  ASSERT_EQ(f.zones.size(), 1u);
  EXPECT_DOUBLE_EQ(f.zones[0].speed_limit.value(), 0.5);
  ASSERT_EQ(f.places.size(), 3u);
  EXPECT_EQ(f.places[0].room, "");
  EXPECT_EQ(f.places[1].room, "north");
  EXPECT_NEAR(f.places[1].pose.heading, 90 * kDeg, 1e-15);
  EXPECT_EQ(f.places[2].kind, PlaceKind::kPickup) << "a place in an open doorway is on free floor";
  ASSERT_EQ(f.isns.size(), 1u);
  EXPECT_NEAR(f.isns[0].yaw, 30 * kDeg, 1e-15);
  EXPECT_NEAR(f.isns[0].fov_x, 1.5708, 1e-12) << "default";
  EXPECT_NEAR(f.isns[0].fov_y, 70 * kDeg, 1e-15);
  EXPECT_DOUBLE_EQ(f.isns[0].range, 6.0);
  EXPECT_DOUBLE_EQ(f.isns[0].detection_rate, 10.0);
  EXPECT_DOUBLE_EQ(f.isns[0].cloud_rate, 2.0);
  EXPECT_DOUBLE_EQ(f.band_min, 0.05);
  EXPECT_DOUBLE_EQ(f.band_max, 2.0);

  EXPECT_EQ(f.FindPlace("bay"), &f.places[1]);
  EXPECT_EQ(f.FindPlace("nowhere"), nullptr);
  EXPECT_EQ(f.FindRoom("north"), &f.rooms[0]);
  EXPECT_EQ(f.FindRoom("south"), nullptr);
  EXPECT_EQ(f.ZoneAt({1, 1}), &f.zones[0]);
  EXPECT_EQ(f.ZoneAt({1, 5}), nullptr);
  EXPECT_TRUE(f.DoorAxis(f.doors[0]).isApprox(Vec2::UnitX()));
}

TEST(FacilityFile, SolidPiecesCutOpenDoorsAndKeepClosedOnes) {
  const Facility f = ParseFacility(kSmall, "small.yaml");
  const std::vector<ConvexPolygon> pieces = f.SolidPieces();
  auto solid_at = [&](const Vec2& p) {
    for (const ConvexPolygon& piece : pieces) {
      if (piece.Contains(p)) return true;
    }
    return false;
  };
  // Wall 'middle': 0.2 m thick along y = 3, the open door's gap is x in [4.2, 5.8].
  EXPECT_TRUE(solid_at({4.1, 3.09}));
  EXPECT_FALSE(solid_at({4.3, 3.0}));
  EXPECT_FALSE(solid_at({5.7, 3.0}));
  EXPECT_TRUE(solid_at({5.9, 2.91}));
  EXPECT_FALSE(solid_at({5.0, 3.11}));
  EXPECT_TRUE(solid_at({8.0, 3.0})) << "the closed door stays solid";
  // Wall 2's corner at (4, 4): the two rectangles overlap, no notch at the outer corner.
  EXPECT_TRUE(solid_at({3.93, 3.93}));
  EXPECT_FALSE(solid_at({3.9, 3.9}));
  // The L-shaped shelf in convex pieces: solid in both legs, free in the notch.
  EXPECT_TRUE(solid_at({7.5, 0.75}));
  EXPECT_TRUE(solid_at({8.75, 2.25}));
  EXPECT_FALSE(solid_at({7.5, 2.0}));
  // Pieces: middle wall 2 either side of the open gap (the closed door is not cut), wall 2 two
  // segments, the shelf at least two.
  EXPECT_GE(pieces.size(), 6u);
  for (const ConvexPolygon& piece : pieces) EXPECT_LE(piece.size(), ConvexPolygon::kMaxVertices);
  const std::vector<Segment> faces = f.SolidFaces();
  std::size_t edges = 0;
  for (const ConvexPolygon& piece : pieces) edges += static_cast<std::size_t>(piece.size());
  EXPECT_EQ(faces.size(), edges);
}

TEST(FacilityFile, ANonConvexFixtureOfManyVerticesIsSplitIntoConvexPieces) {
  // A comb: 3 teeth, 12 vertices, not convex.
  const std::string text = R"(outline: [[0, 0], [20, 0], [20, 20], [0, 20]]
fixtures:
  - name: comb
    polygon: [[1, 1], [10, 1], [10, 5], [9, 5], [9, 2], [6, 2], [6, 5], [5, 5], [5, 2], [2, 2],
              [2, 5], [1, 5]]
)";
  const Facility f = ParseFacility(text, "comb.yaml");
  const std::vector<ConvexPolygon> pieces = f.SolidPieces();
  double area = 0.0;
  for (const ConvexPolygon& piece : pieces) {
    std::vector<Vec2> v(piece.vertices().begin(), piece.vertices().end());
    area += SignedArea(v);
  }
  EXPECT_NEAR(area, 9.0 + 3 * 3.0, 1e-9) << "the pieces tile the comb exactly";
  EXPECT_LE(pieces.size(), 6u);
  EXPECT_EQ(f.name, "comb") << "the file's stem when it has no name";
}

TEST(FacilityFile, PlaceKindNamesRoundTrip) {
  for (PlaceKind kind : {PlaceKind::kBedBay, PlaceKind::kPickup, PlaceKind::kDropoff,
                         PlaceKind::kParking, PlaceKind::kCharger, PlaceKind::kElevatorLobby}) {
    EXPECT_EQ(ParsePlaceKind(ToString(kind)), kind) << ToString(kind);
  }
  EXPECT_EQ(ToString(PlaceKind::kElevatorLobby), "elevator_lobby");
  EXPECT_EQ(ParsePlaceKind("bedbay"), std::nullopt);
  EXPECT_EQ(ParsePlaceKind("Bed_Bay"), std::nullopt);
}

TEST(FacilityFile, TheDocumentationsExampleLoads) {
  // The first ```yaml block of docs/facility-format.md is a complete facility.
  const std::string doc = ReadFile(SourcePath("docs/facility-format.md"));
  const std::size_t begin = doc.find("```yaml\n");
  ASSERT_NE(begin, std::string::npos);
  const std::size_t end = doc.find("```", begin + 8);
  ASSERT_NE(end, std::string::npos);
  const Facility f = ParseFacility(doc.substr(begin + 8, end - begin - 8), "example.yaml");
  EXPECT_FALSE(f.places.empty());
  EXPECT_FALSE(f.isns.empty());
  EXPECT_FALSE(f.doors.empty());
}

TEST(FacilityFile, EmptySectionsReadAsAbsent) {
  const Facility f = ParseFacility(
      "outline: [[0, 0], [4, 0], [4, 4], [0, 4]]\nwalls:\ndoors:\nplaces:\nisns:\n", "e.yaml");
  EXPECT_TRUE(f.walls.empty());
  EXPECT_TRUE(f.places.empty());
}

// --- Malformed files: one test per kind, each with its message ----------------------------------

TEST(FacilityErrors, UnknownPlaceKind) {
  EXPECT_EQ(ErrorOf(WithLine(17,
                             "  - {name: bay_3, kind: bedbay, pose: {x: 7, y: 4.5, "
                             "heading_deg: 90}}")),
            "ward.yaml:17: place 'bay_3': unknown kind 'bedbay' (expected one of bed_bay, pickup, "
            "dropoff, parking, charger, elevator_lobby)");
}

TEST(FacilityErrors, SelfIntersectingRoom) {
  EXPECT_EQ(ErrorOf(WithLine(10,
                             "  - {name: north, polygon: [[0, 3.1], [10, 6], [10, 3.1], "
                             "[0, 6]]}")),
            "ward.yaml:10: room 'north': polygon intersects itself: edge 1 (0, 3.1)-(10, 6) meets "
            "edge 3 (10, 3.1)-(0, 6)");
}

TEST(FacilityErrors, SelfIntersectingZone) {
  EXPECT_TRUE(Contains(ErrorOf(WithLine(12,
                                        "  - {name: slow, polygon: [[0, 0], [10, 2.9], "
                                        "[10, 0], [0, 2.9]], speed_limit: 0.5}")),
                       "ward.yaml:12: zone 'slow': polygon intersects itself"));
}

TEST(FacilityErrors, PolygonWithTooFewVerticesOrNoArea) {
  EXPECT_EQ(ErrorOf(WithLine(10, "  - {name: north, polygon: [[0, 3.1], [10, 6]]}")),
            "ward.yaml:10: room 'north': a polygon needs at least 3 vertices, got 2");
  EXPECT_EQ(ErrorOf(WithLine(10, "  - {name: north, polygon: [[0, 4], [5, 4], [10, 4]]}")),
            "ward.yaml:10: room 'north': polygon turns back on itself at vertex 3 (10, 4)");
  EXPECT_EQ(
      ErrorOf(WithLine(10, "  - {name: north, polygon: [[0, 4], [0.00001, 4], [0, 4.00001]]}")),
      "ward.yaml:10: room 'north': polygon has zero area");
  EXPECT_EQ(ErrorOf(WithLine(10, "  - {name: north, polygon: [[0, 4], [5, 4], [5, 5], [0, 4]]}")),
            "ward.yaml:10: room 'north': the last vertex (0, 4) repeats the first; a polygon "
            "closes itself, list each vertex once");
}

TEST(FacilityErrors, PlaceInsideAWall) {
  EXPECT_EQ(ErrorOf(WithLine(16,
                             "  - {name: park, kind: parking, pose: {x: 2, y: 3.05, "
                             "heading_deg: 0}}")),
            "ward.yaml:16: place 'park' at (2, 3.05) is inside a wall (a place's position must be "
            "on free floor)");
  // A closed door is a wall.
  EXPECT_TRUE(Contains(ErrorOf(WithLine(18,
                                        "  - {name: door_spot, kind: pickup, pose: {x: 8, "
                                        "y: 3, heading_deg: 90}}")),
                       "ward.yaml:18: place 'door_spot' at (8, 3) is inside a wall"));
}

TEST(FacilityFile, APlaceMayHaveAnApproach) {
  const Facility f = ParseFacility(
      WithLine(16, "  - {name: park, kind: parking, pose: {x: 2, y: 1.5, heading_deg: 0}, "
                   "approach: [2, 2.4]}"),
      "ward.yaml");
  ASSERT_TRUE(f.FindPlace("park")->approach.has_value());
  EXPECT_DOUBLE_EQ(f.FindPlace("park")->approach->y(), 2.4);
  EXPECT_FALSE(f.FindPlace("bay")->approach.has_value());
  // The built-in ward's alcove places have theirs on the main corridor's centre line.
  const Facility ward = DefaultFacility();
  for (const char* name : {"parking_01", "parking_02", "parking_03", "charger_01", "charger_02",
                           "charger_03"}) {
    const Place* p = ward.FindPlace(name);
    ASSERT_NE(p, nullptr) << name;
    ASSERT_TRUE(p->approach.has_value()) << name;
    EXPECT_DOUBLE_EQ(p->approach->x(), p->pose.x) << name;
    EXPECT_DOUBLE_EQ(p->approach->y(), 17.45) << name;
  }
}

TEST(FacilityErrors, ABadApproach) {
  auto with = [](const std::string& approach) {
    return ErrorOf(WithLine(16, "  - {name: park, kind: parking, pose: {x: 2, y: 1.5, "
                                "heading_deg: 0}, approach: " + approach + "}"));
  };
  EXPECT_EQ(with("[2, 3]"), "ward.yaml:16: place 'park': approach (2, 3) is inside a wall");
  EXPECT_EQ(with("[2, 7]"),
            "ward.yaml:16: place 'park': approach (2, 7) is outside the floor outline");
  EXPECT_EQ(with("[2, 1.52]"),
            "ward.yaml:16: place 'park': approach (2, 1.52) is 0.02 m from the place (expected "
            "0.1 to 6 m)");
  EXPECT_TRUE(Contains(with("[2]"), "ward.yaml:16"));
}

TEST(FacilityErrors, PlaceInsideAFixture) {
  EXPECT_EQ(ErrorOf(WithLine(16,
                             "  - {name: park, kind: parking, pose: {x: 8.7, y: 2, "
                             "heading_deg: 0}}")),
            "ward.yaml:16: place 'park' at (8.7, 2) is inside fixture 'shelf' (a place's position "
            "must be on free floor)");
}

TEST(FacilityErrors, PlaceOutsideTheFloor) {
  EXPECT_EQ(ErrorOf(WithLine(16,
                             "  - {name: park, kind: parking, pose: {x: 12, y: 1.5, "
                             "heading_deg: 0}}")),
            "ward.yaml:16: place 'park' at (12, 1.5) is outside the floor outline");
}

TEST(FacilityErrors, PlaceInARoomThatDoesNotExist) {
  EXPECT_EQ(ErrorOf(WithLine(17,
                             "  - {name: bay, kind: bed_bay, pose: {x: 7, y: 4.5, "
                             "heading_deg: 90}, room: nort}")),
            "ward.yaml:17: place 'bay': room 'nort' does not exist (did you mean 'north'?)");
  EXPECT_EQ(ErrorOf(WithLine(16,
                             "  - {name: park, kind: parking, pose: {x: 2, y: 1.5, "
                             "heading_deg: 0}, room: north}")),
            "ward.yaml:16: place 'park' at (2, 1.5) is not inside its room 'north'");
}

TEST(FacilityErrors, IsnOutsideTheFloorOrBadlyMounted) {
  EXPECT_EQ(ErrorOf(WithLine(20, "  - {id: cam, position: [5, 7, 2.9]}")),
            "ward.yaml:20: isn 'cam' at (5, 7) is outside the floor outline");
  EXPECT_EQ(ErrorOf(WithLine(20, "  - {id: cam, position: [5, 1.5, 0]}")),
            "ward.yaml:20: isn 'cam': mounting height (position z) must be > 0, got 0");
  EXPECT_EQ(ErrorOf(WithLine(20, "  - {id: cam, position: [5, 1.5, 2.9], fov_x_deg: 0}")),
            "ward.yaml:20: isn 'cam': fov_x_deg must be in (0, 180) degrees, got 0");
  EXPECT_EQ(ErrorOf(WithLine(20, "  - {id: cam, position: [5, 1.5, 2.9], detection_rate: -1}")),
            "ward.yaml:20: isn 'cam': detection_rate must be > 0, got -1");
  EXPECT_EQ(ErrorOf(WithLine(20, "  - {id: cam, position: [5, 1.5]}")),
            "ward.yaml:20: isn 'cam': position: expected a point [x, y, z], got a list of 2 items");
}

TEST(FacilityErrors, DoorOnNoWall) {
  EXPECT_EQ(ErrorOf(WithLine(7, "  - {name: middle_door, position: [5, 2.5], width: 1.6}")),
            "ward.yaml:7: door 'middle_door' at (5, 2.5) is on no wall: the nearest, wall 'middle' "
            "segment 1 (0, 3)-(10, 3), is 0.5 m from it (a door must lie within half the wall's "
            "thickness, 0.1 m, of the wall's centre line)");
  EXPECT_TRUE(Contains(ErrorOf(WithLine(7, "  - {name: middle_door, position: [5, 3.11]}")),
                       "ward.yaml:7: door 'middle_door' at (5, 3.11) is on no wall"))
      << "just beyond the wall's face";
  EXPECT_EQ(ErrorOf(WithLine(7, "  - {name: middle_door, position: [5, 3.1]}")), "<no error>")
      << "on the wall's face";
}

TEST(FacilityErrors, DoorWiderThanItsWallSegmentOrOverlapping) {
  EXPECT_EQ(ErrorOf(WithLine(7, "  - {name: middle_door, position: [5, 4], width: 2.5}")),
            "ward.yaml:7: door 'middle_door' is 2.5 m wide, wider than the 2 m long wall 'wall 2' "
            "segment 2 (4, 4)-(6, 4) it is in");
  EXPECT_EQ(ErrorOf(WithLine(7, "  - {name: middle_door, position: [9.5, 3], width: 1.6}")),
            "ward.yaml:7: door 'middle_door' at (9.5, 3) does not fit in wall 'middle' segment 1 "
            "(0, 3)-(10, 3): its 1.6 m opening runs from 8.7 to 10.3 m along the 10 m segment");
  EXPECT_TRUE(Contains(ErrorOf(WithLine(8, "  - {name: side_door, position: [6, 3]}")),
                       "ward.yaml:8: door 'side_door' overlaps door 'middle_door'"));
}

TEST(FacilityErrors, BadWalls) {
  EXPECT_EQ(ErrorOf(WithLine(4, "  - {name: middle, points: [[0, 3]]}")),
            "ward.yaml:4: wall 'middle': points needs at least 2 points, got 1");
  EXPECT_EQ(ErrorOf(WithLine(4, "  - {name: middle, points: [[0, 3], [10, 3]], thickness: 0}")),
            "ward.yaml:4: wall 'middle': thickness must be > 0, got 0");
  EXPECT_EQ(ErrorOf(WithLine(4, "  - {name: middle, points: [[0, 3], [12, 3]]}")),
            "ward.yaml:4: wall 'middle': point 2 (12, 3) is outside the floor outline");
}

TEST(FacilityErrors, ZoneSpeedLimitNotPositive) {
  EXPECT_EQ(ErrorOf(WithLine(12,
                             "  - {name: slow, polygon: [[0, 0], [10, 0], [10, 2.9], "
                             "[0, 2.9]], speed_limit: 0}")),
            "ward.yaml:12: zone 'slow': speed_limit must be > 0, got 0");
}

TEST(FacilityFile, AZoneMayBeAJunction) {
  const Facility f = ParseFacility(
      WithLine(12, "  - {name: hall, polygon: [[0, 0], [10, 0], [10, 2.9], [0, 2.9]], junction: true}"),
      "ward.yaml");
  const Area* hall = FindZone(f, "hall");
  ASSERT_NE(hall, nullptr);
  EXPECT_TRUE(hall->junction);
  EXPECT_FALSE(FindZone(ParseFacility(kSmall, "small.yaml"), "slow")->junction);
  // The built-in ward's lift lobby is one.
  const Area* lobby = FindZone(DefaultFacility(), "junction_lift_lobby");
  ASSERT_NE(lobby, nullptr);
  EXPECT_TRUE(lobby->junction);
}

TEST(FacilityErrors, AJunctionThatIsNotConvexOrNotABoolean) {
  EXPECT_EQ(ErrorOf(WithLine(12,
                             "  - {name: hall, polygon: [[0, 0], [10, 0], [10, 2.9], [5, 1], "
                             "[0, 2.9]], junction: true}")),
            "ward.yaml:12: zone 'hall': a junction must be convex (its polygon is not)");
  EXPECT_TRUE(Contains(ErrorOf(WithLine(12,
                                        "  - {name: hall, polygon: [[0, 0], [10, 0], [10, 2.9], "
                                        "[0, 2.9]], junction: often}")),
                       "ward.yaml:12"));
}

TEST(FacilityFile, AZoneMayBeAOneLaneCorridor) {
  const Facility f = ParseFacility(
      WithLine(12, "  - {name: hall, polygon: [[0, 0], [10, 0], [10, 2.9], [0, 2.9]], one_lane: true}"),
      "ward.yaml");
  const Area* hall = FindZone(f, "hall");
  ASSERT_NE(hall, nullptr);
  EXPECT_TRUE(hall->one_lane);
  EXPECT_FALSE(hall->junction);
  EXPECT_FALSE(FindZone(ParseFacility(kSmall, "small.yaml"), "slow")->one_lane);
  // The built-in ward's main corridor east of its junctions is one.
  const Area* east = FindZone(DefaultFacility(), "corridor_main_east");
  ASSERT_NE(east, nullptr);
  EXPECT_TRUE(east->one_lane);
}

TEST(FacilityErrors, AOneLaneCorridorThatIsNoRectangleOrAlsoAJunction) {
  EXPECT_EQ(ErrorOf(WithLine(12,
                             "  - {name: hall, polygon: [[0, 0], [10, 0], [10, 2.9], [5, 3.5], "
                             "[0, 2.9]], one_lane: true}")),
            "ward.yaml:12: zone 'hall': a one-lane corridor must be a rectangle (its polygon is "
            "not)");
  EXPECT_EQ(ErrorOf(WithLine(12,
                             "  - {name: hall, polygon: [[0, 0], [10, 0], [10, 2.9], [0, 2.9]], "
                             "junction: true, one_lane: true}")),
            "ward.yaml:12: zone 'hall': a zone is a junction or one lane, not both");
}

TEST(FacilityErrors, UnknownKey) {
  EXPECT_EQ(ErrorOf(WithLine(16,
                             "  - {name: park, kind: parking, pose: {x: 2, y: 1.5, "
                             "hedding_deg: 0}}")),
            "ward.yaml:16: unknown key 'hedding_deg' in place 'park': pose (did you mean "
            "'heading_deg'?); allowed keys: x y heading_deg");
  EXPECT_TRUE(Contains(ErrorOf(WithLine(2, "outlines: [[0, 0], [10, 0], [10, 6], [0, 6]]")),
                       "ward.yaml:2: unknown key 'outlines' at top level (did you mean "
                       "'outline'?)"));
  EXPECT_TRUE(Contains(ErrorOf(WithLine(10,
                                        "  - {name: north, polygon: [[0, 3.1], [0, 6], "
                                        "[10, 6], [10, 3.1]], speed_limit: 1}")),
                       "ward.yaml:10: unknown key 'speed_limit' in room 'north'"))
      << "rooms have no speed limit; zones do";
}

TEST(FacilityErrors, NonFiniteNumber) {
  EXPECT_EQ(ErrorOf(WithLine(16,
                             "  - {name: park, kind: parking, pose: {x: .nan, y: 1.5, "
                             "heading_deg: 0}}")),
            "ward.yaml:16: place 'park': pose.x must be a finite number, got .nan");
  EXPECT_EQ(ErrorOf(WithLine(4, "  - {name: middle, points: [[0, 3], [.inf, 3]]}")),
            "ward.yaml:4: wall 'middle': points[1][0] must be a finite number, got .inf");
  EXPECT_EQ(ErrorOf(WithLine(16,
                             "  - {name: park, kind: parking, pose: {x: \"2\", y: 1.5, "
                             "heading_deg: 0}}")),
            "ward.yaml:16: place 'park': pose.x: expected a number, got the quoted string \"2\"");
}

TEST(FacilityErrors, RepeatedName) {
  EXPECT_EQ(ErrorOf(WithLine(17,
                             "  - {name: park, kind: bed_bay, pose: {x: 7, y: 4.5, "
                             "heading_deg: 90}}")),
            "ward.yaml:17: place name 'park' is used twice (first on line 16)");
  EXPECT_EQ(ErrorOf(WithLine(8, "  - {name: middle_door, position: [8, 3], width: 1.0}")),
            "ward.yaml:8: door name 'middle_door' is used twice (first on line 7)");
  EXPECT_EQ(ErrorOf(WithLine(4, "  - {name: wall 2, points: [[0, 3], [10, 3]]}")),
            "ward.yaml:5: wall name 'wall 2' is used twice (first on line 4)")
      << "a given name may not take an unnamed wall's number";
}

TEST(FacilityErrors, MissingRequiredKey) {
  EXPECT_EQ(ErrorOf(WithLine(16, "  - {name: park, kind: parking, pose: {x: 2, y: 1.5}}")),
            "ward.yaml:16: missing required key 'heading_deg' in place 'park': pose");
  EXPECT_EQ(ErrorOf(WithLine(2, "")), "ward.yaml:1: missing required key 'outline' at top level");
  EXPECT_EQ(ErrorOf(WithLine(7, "  - {position: [5, 3], width: 1.6}")),
            "ward.yaml:7: missing required key 'name' in doors[0]");
}

TEST(FacilityErrors, WrongTypes) {
  EXPECT_EQ(ErrorOf(WithLine(8, "  - {name: side_door, position: [8, 3], open: yes}")),
            "ward.yaml:8: door 'side_door': open: expected true or false, got 'yes'");
  EXPECT_EQ(ErrorOf("outline: [[0, 0], [4, 0], [4, 4], [0, 4]]\nwalls: 3\n"),
            "ward.yaml:2: walls: expected a list, got '3'");
  EXPECT_EQ(ErrorOf("- 1\n- 2\n"),
            "ward.yaml:1: the facility: expected a mapping of keys, got a "
            "list of 2 items");
}

TEST(FacilityErrors, MalformedYamlSyntax) {
  EXPECT_TRUE(Contains(ErrorOf(WithLine(4, "  - {name: middle, points: [[0, 3], [10, 3]")),
                       "ward.yaml:5: YAML syntax error"));
  EXPECT_EQ(ErrorOf(""),
            "ward.yaml:1: the file is empty; a facility is a YAML mapping "
            "(docs/facility-format.md)");
}

TEST(FacilityErrors, FileNotFound) {
  const std::string path =
      (std::filesystem::temp_directory_path() / "wardfleet_no_such_facility.yaml").string();
  try {
    LoadFacility(path);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()),
              path + ": cannot open facility file: No such file or directory");
  }
}

}  // namespace
}  // namespace wardfleet::map
