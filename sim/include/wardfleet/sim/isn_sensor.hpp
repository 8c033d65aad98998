#pragma once
// A simulated ceiling infrastructure sensor node (ISN): the point cloud a real one would send.
//
// The raw frame is a pinhole depth image looking straight down from the mount: pixels_x by
// pixels_y pixels over the mount's rectangular field of view (fov_x along the mount's x axis,
// which is rotated by `yaw` from world +x; fov_y across it), uniform in the image plane (so
// uniform on the floor: at 3 m with 90 x 90 deg and 100 x 100 pixels, one return every 6 cm).
// Each pixel's ray is cast against the floor (z = 0), the facility's solid pieces extruded from the
// floor to `wall_height`, and extra objects (oriented boxes standing on the floor); the nearest
// hit within the mount's range is the return, with optional Gaussian range noise from the
// sensor's own seeded generator.
//
// What it sends is the raw frame reduced on the ISN, as the paper's ISNs process their data
// locally (ReduceCloud): only what can matter to the robots' height band, at the map's
// resolution. docs/map.md gives the sizes and rates.

#include <Eigen/Core>
#include <cstdint>
#include <random>
#include <span>
#include <vector>

#include "wardfleet/controller/geometry.hpp"
#include "wardfleet/map/facility.hpp"
#include "wardfleet/map/world_map.hpp"

namespace wardfleet::sim {

/// Something standing on the floor, as the ISNs see it: a box `length` along pose.heading,
/// `width` across, from the floor up to `height`; pose is the centre of its footprint.
struct BoxObject {
  controller::Pose2 pose;
  double length = 0.0;  ///< m
  double width = 0.0;   ///< m
  double height = 0.0;  ///< m

  /// A parked hospital bed: 2.6 x 1.0 x 0.9 m.
  static BoxObject Bed(const controller::Pose2& pose) { return {pose, 2.6, 1.0, 0.9}; }
  /// A person: 0.5 x 0.5 x 1.8 m.
  static BoxObject Person(const controller::Pose2& pose) { return {pose, 0.5, 0.5, 1.8}; }
};

struct IsnSensorSettings {
  int pixels_x = 100;         ///< pixels along the mount's x axis, [1, 2000]
  int pixels_y = 100;         ///< pixels along the mount's y axis, [1, 2000]
  double wall_height = 2.4;   ///< m, > 0: solid pieces are extruded from the floor to this
  double range_noise = 0.01;  ///< m, >= 0: standard deviation of the range noise (0: none)
  /// m, > 0: the voxel size of the ISN's reduction; the map's octree resolution (the lattice is
  /// the map's: aligned at the world origin).
  double voxel_size = 0.10;

  /// Throws std::invalid_argument naming the field and value.
  void Validate() const;
};

/// The ISN's local reduction of a raw frame, in the map's voxel lattice (size `voxel_size`,
/// aligned at the world origin):
/// - returns above `band_max` are dropped: the sensor is above them, so their rays never enter
///   the robots' band and they tell the map nothing it keeps;
/// - returns in [band_min, band_max] become one point per voxel, the centroid of its returns;
/// - returns below `band_min` (the floor, and range noise about it) become one point per column,
///   their centroid: all such a ray tells is that the band above it is free.
/// Output order: by voxel (deterministic). Non-finite points are dropped.
std::vector<Eigen::Vector3f> ReduceCloud(std::span<const Eigen::Vector3f> raw, double band_min,
                                         double band_max, double voxel_size);

class IsnSensor {
 public:
  /// The sensor of `mount` in `facility` (both copied). Throws std::invalid_argument for bad
  /// settings or a mount with non-finite position or a field of view outside (0, 180) deg.
  IsnSensor(const map::Facility& facility, const map::IsnMount& mount,
            IsnSensorSettings settings = {}, std::uint64_t seed = 1);

  const map::IsnMount& mount() const { return mount_; }
  const IsnSensorSettings& settings() const { return settings_; }

  /// One raw frame: a return for every pixel whose ray hits something within range (world frame).
  std::vector<Eigen::Vector3f> RawScan(std::span<const BoxObject> objects);
  /// One frame as the ISN sends it: RawScan reduced by ReduceCloud with the facility's band.
  map::PointCloud Capture(double stamp, std::span<const BoxObject> objects);

 private:
  struct Prism {
    controller::ConvexPolygon base;
    double height = 0.0;
  };
  map::IsnMount mount_;
  IsnSensorSettings settings_;
  double band_min_ = 0.0;
  double band_max_ = 0.0;
  std::vector<Prism> pieces_;          // solid pieces that can be in view
  std::vector<Eigen::Vector3d> rays_;  // unit ray directions, world frame
  Eigen::Vector2d view_lo_, view_hi_;  // bounding box of the floor footprint
  std::mt19937_64 rng_;
  std::normal_distribution<double> noise_;
};

}  // namespace wardfleet::sim
