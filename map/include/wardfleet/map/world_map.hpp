#pragma once
// The world model: an OctoMap of the facility (the static structure from the facility file, and
// what the ceiling ISNs observe, integrated by ray casting from each sensor's origin) and the 2D
// view of the robots' height band that planning and control query (DistanceGrid), kept up to date
// from the octree cells that changed.
//
// Deterministic, no threads, no clock: time comes in with the data. OctoMap stays behind a pimpl so
// that its headers do not reach every file that includes this one.

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "wardfleet/map/facility.hpp"
#include "wardfleet/map/grid.hpp"

namespace wardfleet::map {

/// One point cloud as an ISN sends it (see docs/map.md for what an ISN reduces locally and why).
struct PointCloud {
  std::string isn_id;
  double stamp = 0.0;                                ///< s, the facility's time
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();  ///< the sensor's position, world frame (m)
  std::vector<Eigen::Vector3f> points;               ///< returns, world frame (m)
};

/// Settings of the world map. Validate() (called by WorldMap's constructor) throws
/// std::invalid_argument naming the field and its value.
struct MapSettings {
  /// m, (0, 1]; an integer multiple of grid_resolution. 0.10 is what docs/map.md measured to
  /// meet the targets (0.05 costs about 8x the memory and 4-8x the time).
  double octree_resolution = 0.10;
  double grid_resolution = 0.05;     ///< m, (0, octree_resolution]: the 2D view's cell size
  double max_distance = 2.0;         ///< m, > 0: truncation of the distance field
  double prob_hit = 0.7;             ///< (0.5, 1): occupancy update of a voxel holding a return
  double prob_miss = 0.4;            ///< (0, 0.5): occupancy update of a voxel a ray passes through
  double clamp_min = 0.12;           ///< (0, occupancy_threshold): lower clamp (OctoMap's default)
  double clamp_max = 0.97;           ///< (occupancy_threshold, 1): upper clamp (OctoMap's default)
  double occupancy_threshold = 0.5;  ///< (0, 1): a voxel above it is occupied
  /// m, > 0: the facility's solid pieces are inserted into the octree from the floor to this
  /// height (occupied, held: rays do not change them).
  double wall_height = 2.4;
  /// m, [0, octree_resolution]: a return whose horizontal distance to a static voxel (same
  /// height) is at most this is a return from the static structure (range noise pushes returns
  /// off a wall's face into the free voxel in front of it; without this every wall in view would
  /// grow a thin "observed" sliver). Returns from anything else farther from the wall still count.
  double static_tolerance = 0.05;
  /// m, >= octree_resolution: NearbyGeometry splits an observed region whose bounding box is
  /// larger than this (in x or y) so that each polygon hugs its part (a convex hull of a long or
  /// bent region would cover free space).
  double obstacle_max_extent = 1.5;

  void Validate() const;
};

/// What one Integrate() call did (for the benchmarks and the logs).
struct IntegrationStats {
  std::size_t points_in = 0;  ///< points the cloud carried
  /// Rays walked voxel by voxel: those that cross a voxel an update could still change. The
  /// others (rays_settled) cross only voxels already clamped free or static, so only their end
  /// point (a hit) is applied; rays that never enter the band within the map are in neither.
  std::size_t rays_cast = 0;
  std::size_t rays_settled = 0;
  std::size_t voxels_updated = 0;   ///< octree leaf updates (voxels whose log-odds changed)
  std::size_t columns_changed = 0;  ///< 2D columns whose band occupancy flipped
  CellBox grid_region;              ///< grid region whose distances were recomputed
};

class WorldMap {
 public:
  explicit WorldMap(const Facility& facility, MapSettings settings = {});
  ~WorldMap();
  WorldMap(WorldMap&&) noexcept;
  WorldMap& operator=(WorldMap&&) noexcept;

  const Facility& facility() const { return facility_; }
  const MapSettings& settings() const { return settings_; }

  /// Integrates one cloud: each ray from cloud.origin to a point, clipped to the robots' height
  /// band [facility.band_min, facility.band_max] and to the facility's bounding box, marks the
  /// voxels it crosses free and the voxel of its point occupied (when the point itself lies in
  /// the band), each voxel at most once per cloud (a hit wins). A point within
  /// settings.static_tolerance of static structure counts as a return from it (not a hit).
  /// Static voxels are held. Then the grid's observed layer follows the columns whose band
  /// occupancy flipped and the grid's distances are updated there.
  ///
  /// Throws std::invalid_argument naming the ISN for an unknown isn_id, and naming the ISN (and
  /// the point's index) for a non-finite origin or point; the cloud is then not integrated at all.
  IntegrationStats Integrate(const PointCloud& cloud);

  /// The ground a robot stands on: every band voxel of the columns whose centres lie in the box
  /// (centred on pose, half_length along its heading, half_width across) is set free (the lower
  /// clamp), the static structure held; the grid follows. A body in the band there is the robot
  /// itself, so what the map holds there is its own returns from before anyone knew it was a robot
  /// (Nav2's obstacle layer clears the footprint for the same reason). Throws
  /// std::invalid_argument for a non-finite pose or a negative or non-finite half size.
  IntegrationStats ClearFootprint(const Pose2& pose, double half_length, double half_width);

  /// The 2D view (static layer from the facility, observed layer from the octree).
  const DistanceGrid& grid() const { return grid_; }

  /// Occupancy of the octree at a point: +1 occupied, 0 free, -1 unknown. Rays only update the
  /// band: above band_max the octree holds the static structure (up to wall_height) and nothing
  /// else.
  int OccupancyAt(const Eigen::Vector3d& p) const;

  /// What the controller's APF needs near a pose: the facility's solid faces within `radius` (of
  /// `centre`), and the observed (non-static) occupied grid cells within `radius`, grouped into
  /// connected components (8-neighbourhood), each split until it is no larger than
  /// settings.obstacle_max_extent and its convex hull has at most ConvexPolygon::kMaxVertices
  /// vertices; each piece is the convex hull of its cells' squares (it covers them).
  struct Nearby {
    std::vector<Segment> walls;
    std::vector<ConvexPolygon> obstacles;
  };
  Nearby NearbyGeometry(const Vec2& centre, double radius) const;

  /// Bytes held: the octree (OcTree::memoryUsage()), the grid, and the dense band cache beside
  /// the octree (docs/map.md).
  std::size_t MemoryBytes() const;
  std::size_t OctreeLeafCount() const;
  /// Writes the octree as an OctoMap .bt file (viewable with octovis).
  void WriteOctree(const std::string& path) const;

 private:
  struct Impl;
  Facility facility_;
  MapSettings settings_;
  DistanceGrid grid_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace wardfleet::map
