#include "wardfleet/map/world_map.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "wardfleet/sim/isn_sensor.hpp"

namespace wardfleet::map {
namespace {

using sim::BoxObject;

// A corridor 12 m long and 2.4 m clear (x 0.15..11.85, y 0.15..2.55; walls 0.15 m thick along
// y = 0.075 and y = 2.625 and across both ends), a 3 x 2 m room on its north side reached through
// a gap (x 4..6) in the north wall, and four ceiling ISNs 2.9 m up along the corridor's centre
// line, 3 m apart: each sees 5.8 m x 4.06 m of floor (90 x 70 deg), so every spot of the corridor
// is seen by two or three of them. The room has no ISN.
Facility Corridor() {
  Facility f;
  f.name = "test corridor";
  f.outline = {{0, 0}, {12, 0}, {12, 5.7}, {0, 5.7}};
  auto wall = [&](std::vector<Vec2> points) {
    Wall w;
    w.points = std::move(points);
    w.thickness = 0.15;
    f.walls.push_back(w);
  };
  wall({{0.075, 0.075}, {11.925, 0.075}, {11.925, 2.625}, {6.0, 2.625}});
  wall({{4.0, 2.625}, {0.075, 2.625}, {0.075, 0.075}});
  wall({{4.0, 2.625}, {4.0, 5.625}, {6.0, 5.625}, {6.0, 2.625}});
  for (int i = 0; i < 4; ++i) {
    IsnMount m;
    m.id = "isn_" + std::to_string(i + 1);
    m.position = {1.5 + 3.0 * i, 1.35, 2.9};
    m.fov_x = 90.0 * M_PI / 180.0;
    m.fov_y = 70.0 * M_PI / 180.0;
    f.isns.push_back(m);
  }
  return f;
}

// All the facility's ISNs, each with its own seed.
std::vector<sim::IsnSensor> Sensors(const Facility& f, std::uint64_t seed) {
  std::vector<sim::IsnSensor> out;
  for (std::size_t i = 0; i < f.isns.size(); ++i)
    out.emplace_back(f, f.isns[i], sim::IsnSensorSettings{}, seed + i);
  return out;
}

// One cloud cycle: every ISN sends one cloud of the scene, integrated in turn.
void Cycle(WorldMap& map, std::vector<sim::IsnSensor>& sensors, double stamp,
           const std::vector<BoxObject>& scene) {
  for (sim::IsnSensor& s : sensors) map.Integrate(s.Capture(stamp, scene));
}

int ObservedCells(const DistanceGrid& g) {
  int n = 0;
  for (int y = 0; y < g.size_y(); ++y) {
    for (int x = 0; x < g.size_x(); ++x) n += g.ObservedOccupied(x, y) && !g.StaticOccupied(x, y);
  }
  return n;
}

// The same grid built from scratch: static layer from the facility, observed layer copied.
DistanceGrid FromScratch(const WorldMap& map) {
  const DistanceGrid& g = map.grid();
  DistanceGrid fresh(g.origin(), g.resolution(), g.size_x(), g.size_y(), g.max_distance());
  for (const ConvexPolygon& piece : map.facility().SolidPieces()) fresh.AddStatic(piece);
  for (int y = 0; y < g.size_y(); ++y) {
    for (int x = 0; x < g.size_x(); ++x) {
      if (g.ObservedOccupied(x, y)) fresh.SetObserved(x, y, true);
    }
  }
  fresh.Update();
  return fresh;
}

// Number of cells whose occupancy or distance differs (distances to 1e-5 m).
int Differences(const DistanceGrid& a, const DistanceGrid& b) {
  int n = 0;
  for (int y = 0; y < a.size_y(); ++y) {
    for (int x = 0; x < a.size_x(); ++x) {
      if (a.Occupied(x, y) != b.Occupied(x, y) ||
          std::abs(a.CellDistance(x, y) - b.CellDistance(x, y)) > 1e-5f) {
        ++n;
      }
    }
  }
  return n;
}

// A bed parked across the middle of the corridor's width, along it, where a cart must pass.
const Pose2 kBedPose{7.5, 1.35, 0.0};
// A cart (1.2 x 0.7 m) driving down the corridor through that spot, 5 cm margin.
constexpr double kCartLength = 1.2, kCartWidth = 0.7, kMargin = 0.05;

TEST(WorldMap, GridStartsFromTheFacilityAlone) {
  const Facility f = Corridor();
  const WorldMap map(f);
  EXPECT_EQ(ObservedCells(map.grid()), 0);
  EXPECT_EQ(Differences(map.grid(), FromScratch(map)), 0);
  EXPECT_TRUE(map.grid().FootprintFree(kBedPose, kCartLength, kCartWidth, kMargin));
  // The grid is the facility's bounding box (outline 12 x 5.7 m) at 0.05 m.
  EXPECT_EQ(map.grid().size_x(), 240);
  EXPECT_EQ(map.grid().size_y(), 114);
  EXPECT_GT(map.MemoryBytes(), 0u);
}

TEST(WorldMap, ParkedBedAppearsAndGoesAwayWhenMoved) {
  const Facility f = Corridor();
  WorldMap map(f);
  std::vector<sim::IsnSensor> sensors = Sensors(f, 11);
  double t = 0.0;
  for (int i = 0; i < 3; ++i, t += 0.5) Cycle(map, sensors, t, {});  // the empty corridor
  EXPECT_TRUE(map.grid().FootprintFree(kBedPose, kCartLength, kCartWidth, kMargin));

  // Parked: one hit per ISN and cycle takes a voxel from free (clamped, log-odds -1.99) to
  // occupied in three hits (+0.85 each): one to two cycles with two or three ISNs on it.
  const std::vector<BoxObject> bed{BoxObject::Bed(kBedPose)};
  for (int i = 0; i < 4; ++i, t += 0.5) Cycle(map, sensors, t, bed);
  EXPECT_FALSE(map.grid().FootprintFree(kBedPose, kCartLength, kCartWidth, kMargin));
  int ix, iy;
  map.grid().CellOf({kBedPose.x, kBedPose.y}, &ix, &iy);
  EXPECT_TRUE(map.grid().ObservedOccupied(ix, iy));
  EXPECT_EQ(map.OccupancyAt({kBedPose.x, kBedPose.y, 0.85}), 1);  // the bed's top voxel
  // The observed cells are the bed's footprint (2.6 x 1.0 m = 1040 cells of 5 cm), give or take
  // the 0.10 m octree columns along its edges, and nothing else.
  const int bed_cells = ObservedCells(map.grid());
  EXPECT_GT(bed_cells, 900);
  EXPECT_LT(bed_cells, 1500);

  // Moved away: each voxel the bed held (clamped at +3.48) needs nine misses (-0.41 each) to turn
  // free; with two or three ISNs seeing it, four to five cycles. Eight cycles leave margin.
  for (int i = 0; i < 8; ++i, t += 0.5) Cycle(map, sensors, t, {});
  EXPECT_TRUE(map.grid().FootprintFree(kBedPose, kCartLength, kCartWidth, kMargin));
  EXPECT_FALSE(map.grid().ObservedOccupied(ix, iy));
  EXPECT_EQ(map.OccupancyAt({kBedPose.x, kBedPose.y, 0.85}), 0);
  // And the whole 2D view is again what the facility alone gives: no residue anywhere, no
  // slivers along the walls.
  const WorldMap fresh(f);
  EXPECT_EQ(ObservedCells(map.grid()), 0);
  EXPECT_EQ(Differences(map.grid(), fresh.grid()), 0);
}

// A robot whose returns went into the map before anyone knew it was a robot (its announcement
// lost): once it is known and localised, the ground it stands on is cleared, and the map is again
// what the facility alone gives (under 20 % packet loss a cart stood inside its own returns and
// never moved: no route from an invalid start).
TEST(WorldMap, ClearingAFootprintTakesTheRobotsOwnReturnsOutOfTheMap) {
  const Facility f = Corridor();
  WorldMap map(f);
  std::vector<sim::IsnSensor> sensors = Sensors(f, 5);
  double t = 0.0;
  const std::vector<BoxObject> bed{BoxObject::Bed(kBedPose)};
  for (int i = 0; i < 4; ++i, t += 0.5) Cycle(map, sensors, t, bed);
  ASSERT_FALSE(map.grid().FootprintFree(kBedPose, kCartLength, kCartWidth, kMargin));

  // The bed's box with a margin of a quarter metre all round (the server's keep-out).
  const IntegrationStats cleared = map.ClearFootprint(kBedPose, 1.3 + 0.25, 0.5 + 0.25);
  EXPECT_GT(cleared.voxels_updated, 0u);
  EXPECT_GT(cleared.columns_changed, 200u);
  EXPECT_TRUE(map.grid().FootprintFree(kBedPose, kCartLength, kCartWidth, kMargin));
  EXPECT_EQ(map.OccupancyAt({kBedPose.x, kBedPose.y, 0.85}), 0);
  EXPECT_EQ(ObservedCells(map.grid()), 0);
  EXPECT_EQ(Differences(map.grid(), FromScratch(map)), 0);
  EXPECT_EQ(Differences(map.grid(), WorldMap(f).grid()), 0);
  // Cleared once is cleared: nothing left to change.
  EXPECT_EQ(map.ClearFootprint(kBedPose, 1.55, 0.75).voxels_updated, 0u);
}

// Only the box is cleared, and never the facility's walls: a box reaching over the corridor's
// south wall leaves the wall and an object outside the box where they are.
TEST(WorldMap, ClearingAFootprintKeepsWallsAndWhatLiesOutsideTheBox) {
  const Facility f = Corridor();
  WorldMap map(f);
  std::vector<sim::IsnSensor> sensors = Sensors(f, 9);
  const Pose2 other{2.5, 1.35, 0.0};
  const std::vector<BoxObject> scene{BoxObject::Bed(kBedPose), BoxObject::Bed(other)};
  double t = 0.0;
  for (int i = 0; i < 4; ++i, t += 0.5) Cycle(map, sensors, t, scene);
  const int both = ObservedCells(map.grid());
  // Turned a quarter: 2.6 m across a corridor of 2.4 m, into both walls.
  map.ClearFootprint({kBedPose.x, kBedPose.y, M_PI / 2}, 1.6, 0.8);
  const int left = ObservedCells(map.grid());
  EXPECT_GT(left, both / 3);
  EXPECT_FALSE(map.grid().FootprintFree(other, kCartLength, kCartWidth, kMargin));
  EXPECT_EQ(map.OccupancyAt({kBedPose.x, 0.075, 1.0}), 1);  // the south wall
  EXPECT_EQ(Differences(map.grid(), FromScratch(map)), 0);
  EXPECT_THROW(map.ClearFootprint({NAN, 1.0, 0.0}, 1.0, 1.0), std::invalid_argument);
  EXPECT_THROW(map.ClearFootprint(kBedPose, -1.0, 1.0), std::invalid_argument);
}

TEST(WorldMap, IncrementalDistanceFieldEqualsFromScratch) {
  const Facility f = Corridor();
  WorldMap map(f);
  std::vector<sim::IsnSensor> sensors = Sensors(f, 23);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> along(0.8, 11.2), across(0.5, 2.2), heading(-M_PI, M_PI);
  double t = 0.0;
  int changed_updates = 0;
  // A bed parked, moved, then gone, and people standing and walking about meanwhile.
  for (int phase = 0; phase < 6; ++phase) {
    std::vector<BoxObject> scene;
    if (phase == 1 || phase == 2) scene.push_back(BoxObject::Bed({3.0, 1.0, 0.2}));
    if (phase == 3 || phase == 4) scene.push_back(BoxObject::Bed({9.0, 1.6, -0.1}));
    const int people = phase == 5 ? 0 : 3;
    for (int p = 0; p < people; ++p) {
      scene.push_back(BoxObject::Person({along(rng), across(rng), heading(rng)}));
    }
    for (int i = 0; i < 3; ++i, t += 0.5) {
      for (sim::IsnSensor& s : sensors) {
        const IntegrationStats stats = map.Integrate(s.Capture(t, scene));
        changed_updates += stats.columns_changed > 0;
      }
      // Every cell, after every cycle.
      ASSERT_EQ(Differences(map.grid(), FromScratch(map)), 0)
          << "phase " << phase << " cycle " << i;
    }
  }
  EXPECT_GT(changed_updates, 10);  // the sequence did change the grid, many times
}

TEST(WorldMap, OctreeHoldsWallsFreeSpaceAndUnknown) {
  const Facility f = Corridor();
  WorldMap map(f);
  // Before any cloud: the walls (inserted from the facility up to the wall height, 2.4 m) and
  // nothing else.
  EXPECT_EQ(map.OccupancyAt({6.0, 0.075, 1.0}), 1);   // south wall
  EXPECT_EQ(map.OccupancyAt({6.0, 0.075, 2.3}), 1);   // above the band, below the wall height
  EXPECT_EQ(map.OccupancyAt({6.0, 0.075, 2.5}), -1);  // above the wall
  EXPECT_EQ(map.OccupancyAt({6.0, 1.35, 1.0}), -1);   // the corridor, not seen yet
  const std::size_t leaves_before = map.OctreeLeafCount();

  std::vector<sim::IsnSensor> sensors = Sensors(f, 31);
  for (int i = 0; i < 3; ++i) Cycle(map, sensors, 0.5 * i, {});
  EXPECT_GT(map.OctreeLeafCount(), leaves_before);
  // Walls stay occupied (rays never clear static structure); the corridor's band is free where
  // the ISNs' pyramids reach: everywhere up to 1.0 m (at 1.0 m each reaches 1.9 m along the
  // corridor, more than half the 3 m spacing), and under each ISN up to the band's top.
  EXPECT_EQ(map.OccupancyAt({6.0, 0.075, 1.0}), 1);
  EXPECT_EQ(map.OccupancyAt({11.925, 1.35, 0.5}), 1);  // east end wall
  for (const double x : {0.5, 3.0, 6.0, 9.0, 11.5}) {
    for (const double z : {0.07, 0.5, 1.0}) {
      EXPECT_EQ(map.OccupancyAt({x, 1.35, z}), 0) << "x " << x << " z " << z;
    }
  }
  EXPECT_EQ(map.OccupancyAt({4.5, 1.35, 1.95}), 0);
  // Unknown: between two ISNs near the band's top (at 1.95 m a pyramid is 0.95 m wide each side
  // of its ISN, so 6.0 is 0.55 m outside both), above the band (rays are clipped to it), below
  // the floor, and the room nobody sees.
  EXPECT_EQ(map.OccupancyAt({6.0, 1.35, 1.95}), -1);
  EXPECT_EQ(map.OccupancyAt({6.0, 1.35, 2.2}), -1);
  EXPECT_EQ(map.OccupancyAt({6.0, 1.35, -0.05}), -1);
  EXPECT_EQ(map.OccupancyAt({5.0, 4.8, 1.0}), -1);

  const std::string path = ::testing::TempDir() + "world_map_test.bt";
  map.WriteOctree(path);
  std::ifstream in(path, std::ios::binary);
  std::string first_line;
  std::getline(in, first_line);
  EXPECT_EQ(first_line, "# Octomap OcTree binary file");
  std::remove(path.c_str());
  EXPECT_THROW(map.WriteOctree("/nonexistent-dir/x.bt"), std::runtime_error);
}

TEST(WorldMap, BadCloudsAreRejectedWhole) {
  const Facility f = Corridor();
  WorldMap map(f);
  sim::IsnSensor sensor(f, f.isns[1], {}, 3);
  const PointCloud good = sensor.Capture(0.0, {});
  ASSERT_GT(good.points.size(), 1000u);
  const std::size_t leaves = map.OctreeLeafCount();
  const std::uint64_t revision = map.grid().revision();

  auto message = [&](const PointCloud& cloud) {
    try {
      map.Integrate(cloud);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no exception");
  };
  PointCloud unknown = good;
  unknown.isn_id = "isn_99";
  EXPECT_NE(message(unknown).find("unknown ISN 'isn_99'"), std::string::npos) << message(unknown);

  PointCloud bad_origin = good;
  bad_origin.origin.y() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(message(bad_origin).find("ISN 'isn_2': non-finite origin"), std::string::npos)
      << message(bad_origin);

  // A bad point late in the cloud: nothing before it may have been integrated either.
  PointCloud bad_point = good;
  bad_point.points[1000].z() = std::numeric_limits<float>::infinity();
  EXPECT_NE(message(bad_point).find("ISN 'isn_2': point 1000 is not finite"), std::string::npos)
      << message(bad_point);

  EXPECT_EQ(map.OctreeLeafCount(), leaves);
  EXPECT_EQ(map.grid().revision(), revision);
  EXPECT_EQ(map.OccupancyAt({4.5, 1.35, 1.0}), -1);
  // The same cloud without the bad point goes in.
  map.Integrate(good);
  EXPECT_EQ(map.OccupancyAt({4.5, 1.35, 1.0}), 0);
}

TEST(WorldMap, NearbyGeometryGivesWallsAndObservedRegionsAsPolygons) {
  const Facility f = Corridor();
  WorldMap map(f);
  std::vector<sim::IsnSensor> sensors = Sensors(f, 41);
  const std::vector<BoxObject> scene{BoxObject::Bed(kBedPose), BoxObject::Person({3.0, 0.8, 0.0})};
  for (int i = 0; i < 4; ++i) Cycle(map, sensors, 0.5 * i, scene);

  const WorldMap::Nearby near = map.NearbyGeometry({kBedPose.x, kBedPose.y}, 3.0);
  // Walls: exactly the solid faces within 3 m.
  std::size_t faces_within = 0;
  for (const Segment& s : f.SolidFaces()) {
    faces_within += controller::PointSegmentDistance({kBedPose.x, kBedPose.y}, s) <= 3.0;
  }
  EXPECT_EQ(near.walls.size(), faces_within);
  // The bed (the person at x = 3 is 4.5 m away), split into pieces no larger than 1.5 m, that
  // together cover every observed cell within the radius, each a convex polygon of at most 16
  // vertices, none reaching far past the bed.
  ASSERT_GE(near.obstacles.size(), 2u);
  for (const ConvexPolygon& p : near.obstacles) {
    EXPECT_LE(p.size(), ConvexPolygon::kMaxVertices);
    for (const Vec2& v : p.vertices()) {
      EXPECT_NEAR(v.x(), kBedPose.x, 1.3 + 0.15);
      EXPECT_NEAR(v.y(), kBedPose.y, 0.5 + 0.15);
    }
  }
  const DistanceGrid& g = map.grid();
  for (int y = 0; y < g.size_y(); ++y) {
    for (int x = 0; x < g.size_x(); ++x) {
      if (!g.ObservedOccupied(x, y) || g.StaticOccupied(x, y)) continue;
      const Vec2 c = g.CellCentre(x, y);
      if ((c - Vec2(kBedPose.x, kBedPose.y)).norm() > 2.9) continue;
      bool covered = false;
      for (const ConvexPolygon& p : near.obstacles) covered = covered || p.Contains(c);
      EXPECT_TRUE(covered) << "cell (" << x << ", " << y << ")";
    }
  }
  // Around the person only: one small polygon.
  const WorldMap::Nearby person = map.NearbyGeometry({3.0, 0.8}, 1.0);
  ASSERT_EQ(person.obstacles.size(), 1u);
  EXPECT_TRUE(person.obstacles[0].Contains({3.0, 0.8}));
  EXPECT_LT(person.obstacles[0].BoundingRadius(), 0.6);
  // Where nothing was observed: no obstacles.
  EXPECT_TRUE(map.NearbyGeometry({10.5, 1.35}, 0.8).obstacles.empty());
}

TEST(WorldMap, SettingsAreValidated) {
  const Facility f = Corridor();
  auto message = [&](MapSettings s) {
    try {
      WorldMap map(f, s);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no exception");
  };
  MapSettings s;
  s.octree_resolution = 0.07;
  EXPECT_NE(message(s).find("grid_resolution = 0.05"), std::string::npos) << message(s);
  s = {};
  s.prob_hit = 0.4;
  EXPECT_NE(message(s).find("prob_hit = 0.4"), std::string::npos) << message(s);
  s = {};
  s.clamp_max = 0.3;
  EXPECT_NE(message(s).find("clamp_max = 0.3"), std::string::npos) << message(s);
  s = {};
  s.static_tolerance = 0.5;
  EXPECT_NE(message(s).find("static_tolerance = 0.5"), std::string::npos) << message(s);
  Facility empty;
  empty.name = "nothing";
  EXPECT_THROW(WorldMap{empty}, std::invalid_argument);
}

TEST(IsnSensor, ReduceCloudKeepsWhatTheBandNeeds) {
  const std::vector<Eigen::Vector3f> raw{{0.01f, 0.02f, 0.01f},
                                         {0.03f, 0.04f, -0.01f},  // floor, one column: merged
                                         {0.21f, 0.02f, 0.0f},    // floor, another column
                                         {0.51f, 0.52f, 0.81f},
                                         {0.53f, 0.58f, 0.89f},  // one band voxel: centroid
                                         {0.51f, 0.52f, 0.91f},  // the voxel above it
                                         {0.51f, 0.52f, 2.3f},   // above the band: dropped
                                         {std::numeric_limits<float>::quiet_NaN(), 0.0f, 0.5f}};
  const std::vector<Eigen::Vector3f> out = sim::ReduceCloud(raw, 0.05, 2.0, 0.10);
  ASSERT_EQ(out.size(), 4u);
  EXPECT_NEAR(out[0].x(), 0.02f, 1e-6);  // (0.01 + 0.03) / 2
  EXPECT_NEAR(out[0].z(), 0.0f, 1e-6);
  EXPECT_NEAR(out[1].x(), 0.21f, 1e-6);
  EXPECT_NEAR(out[2].y(), 0.55f, 1e-6);  // (0.52 + 0.58) / 2
  EXPECT_NEAR(out[2].z(), 0.85f, 1e-6);
  EXPECT_NEAR(out[3].z(), 0.91f, 1e-6);
}

TEST(IsnSensor, SeesTheFloorWallsAndObjects) {
  const Facility f = Corridor();
  sim::IsnSensorSettings quiet;
  quiet.range_noise = 0.0;
  sim::IsnSensor sensor(f, f.isns[1], quiet, 1);  // at (4.5, 1.35, 2.9)
  const std::vector<Eigen::Vector3f> empty = sensor.RawScan({});
  // Every pixel returns (the farthest, a floor corner, is sqrt(2.9^2 + 2.9^2 + 2.03^2) = 4.6 m
  // away, within the 6 m range).
  EXPECT_EQ(empty.size(), 100u * 100u);
  int floor = 0, wall = 0;
  for (const Eigen::Vector3f& p : empty) {
    floor += std::abs(p.z()) < 1e-4f;
    wall += p.y() < 0.15f + 1e-4f && p.z() > 1e-4f;  // the south wall's face or top
  }
  EXPECT_GT(floor, 5000);
  EXPECT_GT(wall, 100);
  // A person under the sensor: its top at 1.8 m.
  const std::vector<BoxObject> person{BoxObject::Person({4.5, 1.35, 0.3})};
  int top = 0;
  for (const Eigen::Vector3f& p : sensor.RawScan(person)) top += std::abs(p.z() - 1.8f) < 1e-4f;
  // 0.5 x 0.5 m at 1.1 m below the sensor: (0.5 / (2 * 1.1 * tan 45 deg / 100))
  // x (0.5 / (2 * 1.1 * tan 35 deg / 100)) = 22.7 x 32.5 pixels.
  EXPECT_NEAR(top, 22.7 * 32.5, 60);
  // Seeded noise: the same seed gives the same cloud.
  sim::IsnSensor a(f, f.isns[1], {}, 9), b(f, f.isns[1], {}, 9);
  EXPECT_EQ(a.Capture(0.0, person).points, b.Capture(0.0, person).points);
  const PointCloud cloud = a.Capture(0.5, person);
  EXPECT_EQ(cloud.isn_id, "isn_2");
  EXPECT_EQ(cloud.origin, f.isns[1].position);
  for (const Eigen::Vector3f& p : cloud.points) EXPECT_LE(p.z(), f.band_max);
}

}  // namespace
}  // namespace wardfleet::map
