#pragma once
// The 2D view of the world for planning and control: occupancy of the robots' height band on a
// regular grid, and a truncated Euclidean distance field over it, kept up to date incrementally.
//
// Two layers: `static` (the facility's walls and fixtures, rasterised once, never cleared by what
// the sensors see) and `observed` (columns the OctoMap holds occupied in the band). A cell is
// occupied when either layer says so. Changes to the observed layer only mark cells dirty; Update()
// recomputes the distance field in the dirty region grown by the truncation distance, which is
// exact (a cell's truncated distance depends only on occupied cells within that distance).

#include <cstdint>
#include <span>
#include <vector>

#include "wardfleet/controller/geometry.hpp"

namespace wardfleet::map {

using controller::ConvexPolygon;
using controller::Pose2;
using controller::Vec2;

/// Axis-aligned cell index box, inclusive.
struct CellBox {
  int x0 = 0, y0 = 0, x1 = -1, y1 = -1;
  bool empty() const { return x1 < x0 || y1 < y0; }
};

class DistanceGrid {
 public:
  /// `origin`: world position of the lower-left corner of cell (0, 0). Distances are truncated at
  /// `max_distance` (m): anything farther reads as max_distance.
  DistanceGrid(Vec2 origin, double resolution, int size_x, int size_y, double max_distance);

  double resolution() const { return resolution_; }
  int size_x() const { return size_x_; }
  int size_y() const { return size_y_; }
  Vec2 origin() const { return origin_; }
  double max_distance() const { return max_distance_; }

  bool InBounds(int ix, int iy) const { return ix >= 0 && iy >= 0 && ix < size_x_ && iy < size_y_; }
  /// The cell containing p (may be out of bounds).
  void CellOf(const Vec2& p, int* ix, int* iy) const;
  Vec2 CellCentre(int ix, int iy) const;

  /// Static layer: every cell the polygon touches (conservative) becomes occupied. Call before
  /// the first Update(), or call Update() after.
  void AddStatic(const ConvexPolygon& piece);
  /// Observed layer. Out-of-bounds cells are ignored.
  void SetObserved(int ix, int iy, bool occupied);
  bool Occupied(int ix, int iy) const;  ///< out of bounds: occupied (outside the floor)
  bool StaticOccupied(int ix, int iy) const;
  bool ObservedOccupied(int ix, int iy) const;
  /// Whether any cell of the observed layer in the cell box [x0, x1] x [y0, y1] is occupied
  /// (exact). Blocks of kObservedBlock x kObservedBlock cells keep counts, so that the map's
  /// queries skip the empty floor without looking at its cells.
  bool AnyObservedIn(int x0, int y0, int x1, int y1) const;
  static constexpr int kObservedBlock = 16;

  /// Recomputes the distance field where cells changed since the last Update(). Returns the
  /// region whose distances were recomputed (empty when nothing changed).
  CellBox Update();
  /// Increases by one on every Update() that changed any occupancy.
  std::uint64_t revision() const { return revision_; }

  /// Distance (m) from p to the nearest occupied cell's boundary, bilinearly interpolated,
  /// truncated at max_distance; 0 inside an occupied cell; 0 outside the grid.
  double Distance(const Vec2& p) const;
  /// Distance at a cell centre, as stored.
  float CellDistance(int ix, int iy) const;

  /// Clearance (m) of an oriented rectangle (length along pose.heading, width across): the least
  /// distance from it to any occupied cell; 0 when it overlaps one. Truncated at max_distance.
  double FootprintClearance(const Pose2& pose, double length, double width) const;
  /// FootprintClearance(...) >= margin, with early exits (faster than computing the clearance).
  bool FootprintFree(const Pose2& pose, double length, double width, double margin) const;

  /// Approximate memory held (bytes).
  std::size_t MemoryBytes() const;

 private:
  bool SomethingInside(const Pose2& pose, double length, double width,
                       double boundary_clearance) const;
  bool SegmentClear(const Vec2& a, const Vec2& b, double threshold) const;
  // implementation detail: cells stored row-major (iy * size_x + ix)
  Vec2 origin_;
  double resolution_;
  int size_x_;
  int size_y_;
  double max_distance_;
  std::vector<std::uint8_t> static_;
  std::vector<std::uint8_t> observed_;
  std::vector<std::uint32_t> observed_blocks_;  // occupied observed cells per block
  int blocks_x_ = 0;
  std::vector<float> distance_;
  CellBox dirty_;
  std::uint64_t revision_ = 0;
};

}  // namespace wardfleet::map
