#include "wardfleet/map/world_map.hpp"

#include <octomap/OcTree.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "wardfleet/controller/checks.hpp"

namespace wardfleet::map {

namespace {

// Band cache values besides log-odds: never observed, and held static structure.
constexpr float kUnknown = std::numeric_limits<float>::quiet_NaN();
constexpr float kStatic = std::numeric_limits<float>::infinity();
// Marks of a band voxel within one cloud (OctoMap's computeUpdate: free set minus occupied set).
constexpr std::uint8_t kMarkFree = 1;
constexpr std::uint8_t kMarkHit = 2;

[[noreturn]] void Bad(const std::string& field, double value, const std::string& want) {
  throw std::invalid_argument("MapSettings: " + field + " = " + controller::FormatNumber(value) +
                              ": " + want);
}

float LogOdds(double p) { return static_cast<float>(std::log(p / (1.0 - p))); }

// The mapped region: the facility's bounding box snapped outward to the octree's lattice (which
// is aligned at the world origin), as columns; and the band as octree layers.
struct Region {
  int ix0 = 0, iy0 = 0;  // lattice index of the first column
  int nx = 0, ny = 0;    // columns
  int kz0 = 0, nz = 0;   // lattice index of the lowest band layer, and band layers
  int cells = 1;         // grid cells per column side
};

Region ComputeRegion(const Facility& f, const MapSettings& s) {
  double lo_x = std::numeric_limits<double>::infinity(), lo_y = lo_x;
  double hi_x = -lo_x, hi_y = -lo_x;
  auto add = [&](const Vec2& p) {
    lo_x = std::min(lo_x, p.x());
    lo_y = std::min(lo_y, p.y());
    hi_x = std::max(hi_x, p.x());
    hi_y = std::max(hi_y, p.y());
  };
  for (const Vec2& p : f.outline) add(p);
  for (const ConvexPolygon& piece : f.SolidPieces()) {
    for (const Vec2& p : piece.vertices()) add(p);
  }
  if (!(lo_x <= hi_x) || !(lo_y <= hi_y) || !std::isfinite(lo_x + lo_y + hi_x + hi_y)) {
    throw std::invalid_argument("WorldMap: facility '" + f.name +
                                "' has no extent (no outline and no walls or fixtures)");
  }
  if (!(f.band_min >= 0.0) || !(f.band_max > f.band_min) || !std::isfinite(f.band_max)) {
    throw std::invalid_argument("WorldMap: facility '" + f.name + "' has a bad height band [" +
                                controller::FormatNumber(f.band_min) + ", " +
                                controller::FormatNumber(f.band_max) + "]");
  }
  const double inv = 1.0 / s.octree_resolution;
  // A bound within rounding of a lattice line does not take in the column beyond it.
  constexpr double kSnap = 1e-6;
  Region r;
  r.ix0 = static_cast<int>(std::floor(lo_x * inv + kSnap));
  r.iy0 = static_cast<int>(std::floor(lo_y * inv + kSnap));
  r.nx = static_cast<int>(std::floor(hi_x * inv - kSnap)) - r.ix0 + 1;
  r.ny = static_cast<int>(std::floor(hi_y * inv - kSnap)) - r.iy0 + 1;
  r.kz0 = static_cast<int>(std::floor(f.band_min * inv));
  // Layers that overlap [band_min, band_max) with positive thickness.
  const int kz1 = static_cast<int>(std::ceil(f.band_max * inv - 1e-9)) - 1;
  r.nz = std::max(1, kz1 - r.kz0 + 1);
  r.cells = static_cast<int>(std::lround(s.octree_resolution / s.grid_resolution));
  // The octree's keys are 16 bit around the world origin (+-3276.8 m at 0.10 m).
  constexpr int kHalf = 32768;
  if (r.ix0 < -kHalf || r.iy0 < -kHalf || r.ix0 + r.nx > kHalf || r.iy0 + r.ny > kHalf ||
      r.nz > 250) {
    throw std::invalid_argument("WorldMap: facility '" + f.name +
                                "' does not fit the octree at resolution " +
                                controller::FormatNumber(s.octree_resolution));
  }
  return r;
}

DistanceGrid MakeGrid(const Facility& f, const MapSettings& s) {
  const Region r = ComputeRegion(f, s);
  const Vec2 origin(r.ix0 * s.octree_resolution, r.iy0 * s.octree_resolution);
  return DistanceGrid(origin, s.grid_resolution, r.nx * r.cells, r.ny * r.cells, s.max_distance);
}

const MapSettings& Validated(const MapSettings& s) {
  s.Validate();
  return s;
}

// Whether the axis-aligned square [lo, lo + size]^2 and the convex polygon overlap with positive
// area (touching along an edge does not count: a wall face on a lattice line is not in the next
// column).
bool SquareOverlaps(const Vec2& lo, double size, const ConvexPolygon& poly) {
  constexpr double kShrink = 1e-6;
  const double c = 0.5 * size;
  const ConvexPolygon square =
      ConvexPolygon::Rectangle({lo.x() + c, lo.y() + c, 0.0}, size - kShrink, size - kShrink);
  return controller::Distance(square, poly).overlap;
}

// Convex hull (counter-clockwise, no collinear vertices) of lattice points, exact in integers.
std::vector<std::array<int, 2>> LatticeHull(std::vector<std::array<int, 2>> pts) {
  std::sort(pts.begin(), pts.end());
  pts.erase(std::unique(pts.begin(), pts.end()), pts.end());
  if (pts.size() < 3) return pts;
  auto cross = [](const std::array<int, 2>& o, const std::array<int, 2>& a,
                  const std::array<int, 2>& b) {
    return static_cast<long long>(a[0] - o[0]) * (b[1] - o[1]) -
           static_cast<long long>(a[1] - o[1]) * (b[0] - o[0]);
  };
  std::vector<std::array<int, 2>> h(2 * pts.size());
  std::size_t k = 0;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    while (k >= 2 && cross(h[k - 2], h[k - 1], pts[i]) <= 0) --k;
    h[k++] = pts[i];
  }
  for (std::size_t i = pts.size() - 1, t = k + 1; i-- > 0;) {
    while (k >= t && cross(h[k - 2], h[k - 1], pts[i]) <= 0) --k;
    h[k++] = pts[i];
  }
  h.resize(k - 1);
  return h;
}

}  // namespace

void MapSettings::Validate() const {
  auto finite = [](double v) { return std::isfinite(v); };
  if (!(octree_resolution > 0.0 && octree_resolution <= 1.0))
    Bad("octree_resolution", octree_resolution, "must be in (0, 1] m");
  if (!(grid_resolution > 0.0 && grid_resolution <= octree_resolution))
    Bad("grid_resolution", grid_resolution, "must be in (0, octree_resolution] m");
  const double ratio = octree_resolution / grid_resolution;
  if (std::abs(ratio - std::round(ratio)) > 1e-6)
    Bad("grid_resolution", grid_resolution, "octree_resolution must be an integer multiple of it");
  if (!(max_distance > 0.0) || !finite(max_distance))
    Bad("max_distance", max_distance, "must be positive m");
  if (!(prob_hit > 0.5 && prob_hit < 1.0)) Bad("prob_hit", prob_hit, "must be in (0.5, 1)");
  if (!(prob_miss > 0.0 && prob_miss < 0.5)) Bad("prob_miss", prob_miss, "must be in (0, 0.5)");
  if (!(occupancy_threshold > 0.0 && occupancy_threshold < 1.0))
    Bad("occupancy_threshold", occupancy_threshold, "must be in (0, 1)");
  if (!(clamp_min > 0.0 && clamp_min < occupancy_threshold))
    Bad("clamp_min", clamp_min, "must be in (0, occupancy_threshold)");
  if (!(clamp_max > occupancy_threshold && clamp_max < 1.0))
    Bad("clamp_max", clamp_max, "must be in (occupancy_threshold, 1)");
  if (!(wall_height > 0.0) || !finite(wall_height))
    Bad("wall_height", wall_height, "must be positive m");
  if (!(static_tolerance >= 0.0 && static_tolerance <= octree_resolution))
    Bad("static_tolerance", static_tolerance, "must be in [0, octree_resolution] m");
  if (!(obstacle_max_extent >= octree_resolution) || !finite(obstacle_max_extent))
    Bad("obstacle_max_extent", obstacle_max_extent, "must be at least octree_resolution m");
}

// The octree is the map of record. Alongside it, for the robots' band only, a dense cache of the
// same log-odds (one float per band voxel of the facility's bounding box): rays are walked through
// the cache (a 3D DDA, O(1) per voxel instead of a 16-level descent), updates that cannot change
// anything (clamped) are skipped there, and only voxels whose value does change are written to the
// octree. docs/map.md has the measurements behind it.
struct WorldMap::Impl {
  Impl(const Facility& facility, const MapSettings& s)
      : tree(s.octree_resolution), region(ComputeRegion(facility, s)) {
    tree.setProbHit(s.prob_hit);
    tree.setProbMiss(s.prob_miss);
    tree.setClampingThresMin(s.clamp_min);
    tree.setClampingThresMax(s.clamp_max);
    tree.setOccupancyThres(s.occupancy_threshold);
    l_hit = LogOdds(s.prob_hit);
    l_miss = LogOdds(s.prob_miss);
    l_min = LogOdds(s.clamp_min);
    l_max = LogOdds(s.clamp_max);
    l_occ = LogOdds(s.occupancy_threshold);
    inv_res = 1.0 / s.octree_resolution;
    half = static_cast<int>(tree.coordToKey(0.0));  // the key of the lattice cell at the origin
    const std::size_t columns = static_cast<std::size_t>(region.nx) * region.ny;
    band.assign(columns * region.nz, kUnknown);
    mark.assign(band.size(), 0);
    column_count.assign(columns, 0);
    unsettled_lo.assign(columns, 0);
    unsettled_hi.assign(columns, static_cast<std::uint8_t>(region.nz - 1));
    column_observed.assign(columns, 0);
    column_mark.assign(columns, 0);
    faces = facility.SolidFaces();
    InsertStatic(facility, s);
    for (std::size_t c = 0; c < columns; ++c) UpdateUnsettled(c);
    z_lo = facility.band_min * inv_res - region.kz0;
    z_hi = facility.band_max * inv_res - region.kz0;
    tol = s.static_tolerance * inv_res;
  }

  std::size_t Index(int lx, int ly, int lz) const {
    return (static_cast<std::size_t>(ly) * region.nx + lx) * region.nz + lz;
  }
  octomap::OcTreeKey Key(int lx, int ly, int lz) const {
    return octomap::OcTreeKey(static_cast<octomap::key_type>(lx + region.ix0 + half),
                              static_cast<octomap::key_type>(ly + region.iy0 + half),
                              static_cast<octomap::key_type>(lz + region.kz0 + half));
  }

  // The facility's solid pieces, from the floor to wall_height, occupied at the upper clamp, in
  // the octree and (held, kStatic) in the band cache.
  void InsertStatic(const Facility& facility, const MapSettings& s) {
    const double res = s.octree_resolution;
    const int top = std::max(1, static_cast<int>(std::ceil(s.wall_height * inv_res - 1e-9)));
    for (const ConvexPolygon& piece : facility.SolidPieces()) {
      double lo_x = std::numeric_limits<double>::infinity(), lo_y = lo_x, hi_x = -lo_x,
             hi_y = -lo_x;
      for (const Vec2& p : piece.vertices()) {
        lo_x = std::min(lo_x, p.x());
        lo_y = std::min(lo_y, p.y());
        hi_x = std::max(hi_x, p.x());
        hi_y = std::max(hi_y, p.y());
      }
      const int x0 = std::max(0, static_cast<int>(std::floor(lo_x * inv_res)) - region.ix0);
      const int y0 = std::max(0, static_cast<int>(std::floor(lo_y * inv_res)) - region.iy0);
      const int x1 =
          std::min(region.nx - 1, static_cast<int>(std::floor(hi_x * inv_res)) - region.ix0);
      const int y1 =
          std::min(region.ny - 1, static_cast<int>(std::floor(hi_y * inv_res)) - region.iy0);
      for (int ly = y0; ly <= y1; ++ly) {
        for (int lx = x0; lx <= x1; ++lx) {
          const Vec2 lo((lx + region.ix0) * res, (ly + region.iy0) * res);
          if (!SquareOverlaps(lo, res, piece)) continue;
          for (int kz = 0; kz < top; ++kz) {
            const octomap::OcTreeKey key(static_cast<octomap::key_type>(lx + region.ix0 + half),
                                         static_cast<octomap::key_type>(ly + region.iy0 + half),
                                         static_cast<octomap::key_type>(kz + half));
            tree.setNodeValue(key, l_max, /*lazy_eval=*/true);
            const int lz = kz - region.kz0;
            if (lz >= 0 && lz < region.nz) band[Index(lx, ly, lz)] = kStatic;
          }
        }
      }
    }
    tree.updateInnerOccupancy();
    tree.prune();
  }

  bool StaticAt(double u, double v, int lz) const {
    const int lx = static_cast<int>(std::floor(u)), ly = static_cast<int>(std::floor(v));
    if (lx < 0 || ly < 0 || lx >= region.nx || ly >= region.ny) return false;
    return std::isinf(band[Index(lx, ly, lz)]);
  }

  void Touch(std::size_t idx, std::uint8_t what) {
    if (mark[idx] == 0) touched.push_back(idx);
    mark[idx] |= what;
  }
  // A pass through a voxel that is clamped free or static cannot change it (unless the same cloud
  // also hits it, which Touch(kMarkHit) records on its own): the common case, kept cheap.
  void Pass(std::size_t idx) {
    const float v = band[idx];
    if (v <= l_min || v == kStatic) return;
    Touch(idx, kMarkFree);
  }

  // Whether the segment a -> b passes only settled voxels, judged per column: for each column it
  // crosses (2D, the lattice walk of Walk projected), the layers it spans there against the
  // column's span of unsettled layers. True for most rays in steady state; half the steps of
  // Walk, on two bytes per column instead of a float per voxel.
  bool Settled(const Eigen::Vector3d& a, const Eigen::Vector3d& b) const {
    constexpr double kNever = std::numeric_limits<double>::infinity();
    int x = std::clamp(static_cast<int>(std::floor(a.x())), 0, region.nx - 1);
    int y = std::clamp(static_cast<int>(std::floor(a.y())), 0, region.ny - 1);
    const int ex = std::clamp(static_cast<int>(std::floor(b.x())), 0, region.nx - 1);
    const int ey = std::clamp(static_cast<int>(std::floor(b.y())), 0, region.ny - 1);
    int lx = std::abs(ex - x), ly = std::abs(ey - y);
    const double dx = b.x() - a.x(), dy = b.y() - a.y(), dz = b.z() - a.z();
    double tx =
        lx > 0 && dx != 0.0 ? ((ex > x ? x + 1.0 : static_cast<double>(x)) - a.x()) / dx : kNever;
    double ty =
        ly > 0 && dy != 0.0 ? ((ey > y ? y + 1.0 : static_cast<double>(y)) - a.y()) / dy : kNever;
    if (tx == kNever) lx = 0;
    if (ty == kNever) ly = 0;
    const double tdx = dx != 0.0 ? std::abs(1.0 / dx) : 0.0;
    const double tdy = dy != 0.0 ? std::abs(1.0 / dy) : 0.0;
    const std::ptrdiff_t sx = ex > x ? 1 : -1;
    const std::ptrdiff_t sy = ey > y ? region.nx : -static_cast<std::ptrdiff_t>(region.nx);
    std::ptrdiff_t col = static_cast<std::ptrdiff_t>(y) * region.nx + x;
    const int top = region.nz - 1;
    double t_in = 0.0;
    for (int remaining = lx + ly;; --remaining) {
      const double t_out = remaining > 0 ? std::min(tx, ty) : 1.0;
      const std::size_t c = static_cast<std::size_t>(col);
      if (unsettled_lo[c] <= unsettled_hi[c]) {
        // Layers of the segment within this column (one layer of slack either way for rounding).
        double z0 = a.z() + t_in * dz, z1 = a.z() + t_out * dz;
        if (z0 > z1) std::swap(z0, z1);
        const int l0 = std::clamp(static_cast<int>(std::floor(z0)) - 1, 0, top);
        const int l1 = std::clamp(static_cast<int>(std::floor(z1)) + 1, 0, top);
        if (l0 <= unsettled_hi[c] && unsettled_lo[c] <= l1) return false;
      }
      if (remaining == 0) return true;
      t_in = t_out;
      if (tx < ty) {
        col += sx;
        tx = --lx > 0 ? tx + tdx : kNever;
      } else {
        col += sy;
        ty = --ly > 0 ? ty + tdy : kNever;
      }
    }
  }
  // The span of a column's unsettled layers, after one of its voxels changed settledness.
  void UpdateUnsettled(std::size_t column) {
    int lo = region.nz, hi = -1;
    for (int lz = 0; lz < region.nz; ++lz) {
      const float v = band[column * region.nz + lz];
      if (v <= l_min || v == kStatic) continue;
      lo = std::min(lo, lz);
      hi = lz;
    }
    if (hi < 0) {  // none: an empty span
      lo = 1;
      hi = 0;
    }
    unsettled_lo[column] = static_cast<std::uint8_t>(lo);
    unsettled_hi[column] = static_cast<std::uint8_t>(hi);
  }

  // Walks the segment a -> b (band cache coordinates: voxel units, region-relative), already
  // clipped to the region and the band, through every voxel it crosses (Amanatides & Woo). All are
  // free except the last when `hit`. `skip_last`: the last voxel is left alone (a return from the
  // static structure that range noise put just in front of it).
  void Walk(const Eigen::Vector3d& a, const Eigen::Vector3d& b, bool hit, bool skip_last) {
    constexpr double kNever = std::numeric_limits<double>::infinity();
    const int n[3] = {region.nx, region.ny, region.nz};
    const std::ptrdiff_t stride[3] = {region.nz, static_cast<std::ptrdiff_t>(region.nx) * region.nz,
                                      1};
    int start[3], left[3];
    std::ptrdiff_t step[3];
    double t_max[3], t_delta[3];
    for (int k = 0; k < 3; ++k) {
      start[k] = std::clamp(static_cast<int>(std::floor(a[k])), 0, n[k] - 1);
      const int end = std::clamp(static_cast<int>(std::floor(b[k])), 0, n[k] - 1);
      left[k] = std::abs(end - start[k]);
      step[k] = end > start[k] ? stride[k] : -stride[k];
      const double d = b[k] - a[k];
      // An axis already at the end voxel never steps again (so that rounding cannot step past
      // it): its next boundary is never reached.
      if (left[k] == 0 || d == 0.0) {
        left[k] = 0;
        t_max[k] = kNever;
        t_delta[k] = 0.0;
      } else {
        const double boundary = end > start[k] ? start[k] + 1.0 : static_cast<double>(start[k]);
        t_max[k] = (boundary - a[k]) / d;
        t_delta[k] = std::abs(1.0 / d);
      }
    }
    // The loop on scalars (kept in registers): the hot path of the whole map.
    double tx = t_max[0], ty = t_max[1], tz = t_max[2];
    const double dx = t_delta[0], dy = t_delta[1], dz = t_delta[2];
    int lx = left[0], ly = left[1], lz = left[2];
    const std::ptrdiff_t sx = step[0], sy = step[1], sz = step[2];
    std::ptrdiff_t idx = static_cast<std::ptrdiff_t>(Index(start[0], start[1], start[2]));
    for (int remaining = lx + ly + lz; remaining > 0; --remaining) {
      Pass(static_cast<std::size_t>(idx));
      if (tx < ty && tx < tz) {
        idx += sx;
        tx = --lx > 0 ? tx + dx : kNever;
      } else if (ty < tz) {
        idx += sy;
        ty = --ly > 0 ? ty + dy : kNever;
      } else {
        idx += sz;
        tz = --lz > 0 ? tz + dz : kNever;
      }
    }
    if (skip_last) return;
    if (hit) {
      Touch(static_cast<std::size_t>(idx), kMarkHit);
    } else {
      Pass(static_cast<std::size_t>(idx));
    }
  }

  octomap::OcTreeKey KeyOf(std::size_t idx) const {
    const int lz = static_cast<int>(idx % region.nz);
    const std::size_t column = idx / region.nz;
    return Key(static_cast<int>(column % region.nx), static_cast<int>(column / region.nx), lz);
  }
  // The octree's child order as one number: interleaved key bits, most significant level first,
  // so that sorting groups the changes by subtree at every depth.
  std::uint64_t Morton(std::size_t idx) const {
    const octomap::OcTreeKey key = KeyOf(idx);
    std::uint64_t code = 0;
    for (int bit = static_cast<int>(tree.getTreeDepth()) - 1; bit >= 0; --bit) {
      code = (code << 3) | octomap::computeChildIdx(key, bit);
    }
    return code;
  }

  // Writes this cloud's changed band voxels into the octree in one pass over the union of their
  // paths: what OctoMap's setNodeValue(..., lazy_eval = false) does per voxel (expand a pruned
  // node on the way down; on the way up prune what became uniform, else take the children's
  // maximum), but each inner node once per cloud instead of once per changed voxel below it.
  void SyncOctree() {
    if (changes.empty()) return;
    std::sort(changes.begin(), changes.end(),
              [](const Change& a, const Change& b) { return a.morton < b.morton; });
    if (tree.getRoot() == nullptr) {
      tree.setNodeValue(KeyOf(changes.front().idx), changes.front().value, /*lazy_eval=*/true);
    }
    SyncRecurs(tree.getRoot(), false, 0, 0, changes.size());
    changes.clear();
  }
  void SyncRecurs(octomap::OcTreeNode* node, bool just_created, unsigned depth, std::size_t begin,
                  std::size_t end) {
    const unsigned tree_depth = tree.getTreeDepth();
    if (depth == tree_depth) {
      node->setLogOdds(changes[end - 1].value);
      return;
    }
    const unsigned shift = 3 * (tree_depth - 1 - depth);
    for (std::size_t b = begin; b < end;) {
      const unsigned child = static_cast<unsigned>((changes[b].morton >> shift) & 7u);
      std::size_t e = b + 1;
      while (e < end && ((changes[e].morton >> shift) & 7u) == child) ++e;
      bool created = false;
      if (!tree.nodeChildExists(node, child)) {
        if (!tree.nodeHasChildren(node) && !just_created) {
          tree.expandNode(node);  // a pruned node: its children take its value
        } else {
          tree.createNodeChild(node, child);
          created = true;
        }
      }
      SyncRecurs(tree.getNodeChild(node, child), created, depth + 1, b, e);
      b = e;
    }
    if (!tree.pruneNode(node)) node->updateOccupancyChildren();
  }

  IntegrationStats Integrate(const PointCloud& cloud, DistanceGrid& grid) {
    IntegrationStats stats;
    stats.points_in = cloud.points.size();
    const Eigen::Vector3d shift(region.ix0, region.iy0, region.kz0);
    const Eigen::Vector3d a = cloud.origin * inv_res - shift;
    const double box_lo[3] = {0.0, 0.0, z_lo};
    const double box_hi[3] = {static_cast<double>(region.nx), static_cast<double>(region.ny), z_hi};
    for (const Eigen::Vector3f& p : cloud.points) {
      const Eigen::Vector3d b = p.cast<double>() * inv_res - shift;
      // Liang-Barsky: the part of a -> b inside the region and the band.
      double t0 = 0.0, t1 = 1.0;
      bool inside = true;
      for (int k = 0; k < 3 && t0 <= t1; ++k) {
        const double d = b[k] - a[k];
        if (b[k] < box_lo[k] || b[k] > box_hi[k] || (k < 2 && b[k] == box_hi[k])) inside = false;
        if (d == 0.0) {
          if (a[k] < box_lo[k] || a[k] > box_hi[k]) t1 = -1.0;
          continue;
        }
        double ta = (box_lo[k] - a[k]) / d, tb = (box_hi[k] - a[k]) / d;
        if (ta > tb) std::swap(ta, tb);
        t0 = std::max(t0, ta);
        t1 = std::min(t1, tb);
      }
      if (!(t0 <= t1)) continue;  // never enters the band within the mapped region
      const Eigen::Vector3d s = a + t0 * (b - a);
      const Eigen::Vector3d e = inside ? b : Eigen::Vector3d(a + t1 * (b - a));
      bool skip_last = false;
      if (inside && tol > 0.0) {
        const int lz = std::clamp(static_cast<int>(std::floor(b.z())), 0, region.nz - 1);
        for (int dy = -1; dy <= 1 && !skip_last; ++dy) {
          for (int dx = -1; dx <= 1 && !skip_last; ++dx) {
            skip_last = StaticAt(b.x() + dx * tol, b.y() + dy * tol, lz);
          }
        }
      }
      if (!Settled(s, e)) {
        ++stats.rays_cast;
        Walk(s, e, inside, skip_last);
        continue;
      }
      ++stats.rays_settled;
      if (inside && !skip_last) {
        // Every voxel on the way is clamped free or static: only the hit can change anything.
        Touch(Index(std::clamp(static_cast<int>(std::floor(e.x())), 0, region.nx - 1),
                    std::clamp(static_cast<int>(std::floor(e.y())), 0, region.ny - 1),
                    std::clamp(static_cast<int>(std::floor(e.z())), 0, region.nz - 1)),
              kMarkHit);
      }
    }

    // Apply: each touched voxel once, a hit winning over a pass (OctoMap's computeUpdate).
    for (const std::size_t idx : touched) {
      const bool hit = (mark[idx] & kMarkHit) != 0;
      mark[idx] = 0;
      const float v = band[idx];
      if (std::isinf(v)) continue;  // static structure: held
      const bool known = !std::isnan(v);
      if (known && (hit ? v >= l_max : v <= l_min)) continue;  // clamped: nothing can change
      const float before = known ? v : 0.0f;
      Set(idx, std::clamp(before + (hit ? l_hit : l_miss), l_min, l_max), stats);
    }
    touched.clear();
    return Finish(grid, stats);
  }

  // Every band voxel whose column's centre lies in the box (pose's frame: |along| <= half_length,
  // |across| <= half_width) to the lower clamp, the static structure held.
  IntegrationStats ClearBox(const Pose2& pose, double half_length, double half_width,
                            DistanceGrid& grid) {
    IntegrationStats stats;
    const double c = std::cos(pose.heading), s = std::sin(pose.heading);
    const double reach = std::hypot(half_length, half_width);
    const double res = 1.0 / inv_res;
    const int x0 =
        std::max(0, static_cast<int>(std::floor((pose.x - reach) * inv_res)) - region.ix0);
    const int y0 =
        std::max(0, static_cast<int>(std::floor((pose.y - reach) * inv_res)) - region.iy0);
    const int x1 = std::min(region.nx - 1,
                            static_cast<int>(std::floor((pose.x + reach) * inv_res)) - region.ix0);
    const int y1 = std::min(region.ny - 1,
                            static_cast<int>(std::floor((pose.y + reach) * inv_res)) - region.iy0);
    for (int ly = y0; ly <= y1; ++ly) {
      for (int lx = x0; lx <= x1; ++lx) {
        const double dx = (lx + region.ix0 + 0.5) * res - pose.x;
        const double dy = (ly + region.iy0 + 0.5) * res - pose.y;
        if (std::abs(c * dx + s * dy) > half_length || std::abs(-s * dx + c * dy) > half_width) {
          continue;
        }
        for (int lz = 0; lz < region.nz; ++lz) {
          const std::size_t idx = Index(lx, ly, lz);
          const float v = band[idx];
          if (std::isinf(v) || v == l_min) continue;  // static (held), or free already
          Set(idx, l_min, stats);
        }
      }
    }
    return Finish(grid, stats);
  }

  // One band voxel to a new log-odds: the octree change queued, the column's settledness and
  // occupied count kept, the column queued for the grid when its occupancy may have flipped.
  void Set(std::size_t idx, float after, IntegrationStats& stats) {
    const float v = band[idx];
    const bool known = !std::isnan(v);
    const float before = known ? v : 0.0f;
    band[idx] = after;
    changes.push_back({Morton(idx), idx, after});
    ++stats.voxels_updated;
    const std::size_t column = idx / region.nz;
    if ((known && before <= l_min) != (after <= l_min)) UpdateUnsettled(column);
    const bool was_occupied = known && before > l_occ;
    const bool is_occupied = after > l_occ;
    if (was_occupied == is_occupied) return;
    column_count[column] = static_cast<std::uint8_t>(column_count[column] + (is_occupied ? 1 : -1));
    if (!column_mark[column]) {
      column_mark[column] = 1;
      touched_columns.push_back(column);
    }
  }

  // The queued changes into the octree, and the 2D view: the grid cells under each column whose
  // band occupancy flipped, and the grid's distances there.
  IntegrationStats Finish(DistanceGrid& grid, IntegrationStats& stats) {
    SyncOctree();
    for (const std::size_t column : touched_columns) {
      column_mark[column] = 0;
      const std::uint8_t occupied = column_count[column] > 0 ? 1 : 0;
      if (occupied == column_observed[column]) continue;
      column_observed[column] = occupied;
      ++stats.columns_changed;
      const int lx = static_cast<int>(column % region.nx),
                ly = static_cast<int>(column / region.nx);
      for (int cy = 0; cy < region.cells; ++cy) {
        for (int cx = 0; cx < region.cells; ++cx) {
          grid.SetObserved(lx * region.cells + cx, ly * region.cells + cy, occupied != 0);
        }
      }
    }
    touched_columns.clear();
    stats.grid_region = grid.Update();
    return stats;
  }

  std::size_t MemoryBytes() const {
    return tree.memoryUsage() + band.capacity() * sizeof(float) + mark.capacity() +
           column_count.capacity() + column_observed.capacity() + column_mark.capacity() +
           unsettled_lo.capacity() + unsettled_hi.capacity() +
           touched.capacity() * sizeof(std::size_t) +
           touched_columns.capacity() * sizeof(std::size_t) + changes.capacity() * sizeof(Change) +
           faces.capacity() * sizeof(Segment);
  }

  octomap::OcTree tree;
  Region region;
  float l_hit = 0, l_miss = 0, l_min = 0, l_max = 0, l_occ = 0;
  double inv_res = 10.0;
  int half = 0;
  double z_lo = 0.0, z_hi = 0.0;           // the band in cache coordinates
  double tol = 0.0;                        // static_tolerance in voxel units
  std::vector<float> band;                 // log-odds per band voxel; kUnknown, kStatic
  std::vector<std::uint8_t> mark;          // per cloud: kMarkFree | kMarkHit
  std::vector<std::uint8_t> column_count;  // occupied non-static band voxels per column
  // Per column, the lowest and highest band layer whose voxel a pass could change (neither
  // clamped free nor static); lo > hi when there is none.
  std::vector<std::uint8_t> unsettled_lo, unsettled_hi;
  std::vector<std::uint8_t> column_observed;  // what the grid's observed layer holds
  std::vector<std::uint8_t> column_mark;      // per cloud: in touched_columns
  std::vector<std::size_t> touched;
  struct Change {
    std::uint64_t morton;
    std::size_t idx;
    float value;
  };
  std::vector<Change> changes;  // per cloud: band voxels whose log-odds changed
  std::vector<std::size_t> touched_columns;
  std::vector<Segment> faces;
};

WorldMap::WorldMap(const Facility& facility, MapSettings settings)
    : facility_(facility),
      settings_(Validated(settings)),
      grid_(MakeGrid(facility_, settings_)),
      impl_(std::make_unique<Impl>(facility_, settings_)) {
  for (const ConvexPolygon& piece : facility_.SolidPieces()) grid_.AddStatic(piece);
  grid_.Update();
}

WorldMap::~WorldMap() = default;
WorldMap::WorldMap(WorldMap&&) noexcept = default;
WorldMap& WorldMap::operator=(WorldMap&&) noexcept = default;

IntegrationStats WorldMap::Integrate(const PointCloud& cloud) {
  const bool known = std::any_of(facility_.isns.begin(), facility_.isns.end(),
                                 [&](const IsnMount& m) { return m.id == cloud.isn_id; });
  if (!known) {
    throw std::invalid_argument("WorldMap::Integrate: unknown ISN '" + cloud.isn_id +
                                "' (not in facility '" + facility_.name + "')");
  }
  if (!cloud.origin.allFinite()) {
    throw std::invalid_argument("WorldMap::Integrate: ISN '" + cloud.isn_id +
                                "': non-finite origin (" +
                                controller::FormatNumber(cloud.origin.x()) + ", " +
                                controller::FormatNumber(cloud.origin.y()) + ", " +
                                controller::FormatNumber(cloud.origin.z()) + ")");
  }
  for (std::size_t i = 0; i < cloud.points.size(); ++i) {
    const Eigen::Vector3f& p = cloud.points[i];
    if (!p.allFinite()) {
      throw std::invalid_argument(
          "WorldMap::Integrate: ISN '" + cloud.isn_id + "': point " + std::to_string(i) +
          " is not finite (" + controller::FormatNumber(p.x()) + ", " +
          controller::FormatNumber(p.y()) + ", " + controller::FormatNumber(p.z()) + ")");
    }
  }
  return impl_->Integrate(cloud, grid_);
}

IntegrationStats WorldMap::ClearFootprint(const Pose2& pose, double half_length,
                                          double half_width) {
  if (!std::isfinite(pose.x) || !std::isfinite(pose.y) || !std::isfinite(pose.heading)) {
    throw std::invalid_argument(
        "WorldMap::ClearFootprint: non-finite pose (" + controller::FormatNumber(pose.x) + ", " +
        controller::FormatNumber(pose.y) + ", " + controller::FormatNumber(pose.heading) + ")");
  }
  if (!(half_length >= 0.0) || !(half_width >= 0.0) || !std::isfinite(half_length + half_width)) {
    throw std::invalid_argument("WorldMap::ClearFootprint: bad half size " +
                                controller::FormatNumber(half_length) + " x " +
                                controller::FormatNumber(half_width) + " m");
  }
  return impl_->ClearBox(pose, half_length, half_width, grid_);
}

int WorldMap::OccupancyAt(const Eigen::Vector3d& p) const {
  const octomap::OcTreeNode* node = impl_->tree.search(p.x(), p.y(), p.z());
  if (node == nullptr) return -1;
  return impl_->tree.isNodeOccupied(node) ? 1 : 0;
}

WorldMap::Nearby WorldMap::NearbyGeometry(const Vec2& centre, double radius) const {
  Nearby out;
  for (const Segment& face : impl_->faces) {
    if (controller::PointSegmentDistance(centre, face) <= radius) out.walls.push_back(face);
  }
  if (!(radius > 0.0)) return out;

  // Observed, non-static cells whose square meets the disk.
  const double res = grid_.resolution();
  int x0, y0, x1, y1;
  grid_.CellOf(centre - Vec2(radius, radius), &x0, &y0);
  grid_.CellOf(centre + Vec2(radius, radius), &x1, &y1);
  x0 = std::max(x0, 0);
  y0 = std::max(y0, 0);
  x1 = std::min(x1, grid_.size_x() - 1);
  y1 = std::min(y1, grid_.size_y() - 1);
  if (x1 < x0 || y1 < y0 || !grid_.AnyObservedIn(x0, y0, x1, y1)) return out;
  const int w = x1 - x0 + 1, h = y1 - y0 + 1;
  std::vector<int> label(static_cast<std::size_t>(w) * h, 0);  // -1 candidate, >0 component
  const Vec2 origin = grid_.origin();
  for (int iy = y0; iy <= y1; ++iy) {
    for (int ix = x0; ix <= x1; ++ix) {
      if (!grid_.ObservedOccupied(ix, iy) || grid_.StaticOccupied(ix, iy)) continue;
      const Vec2 lo = origin + Vec2(ix * res, iy * res);
      const Vec2 nearest(std::clamp(centre.x(), lo.x(), lo.x() + res),
                         std::clamp(centre.y(), lo.y(), lo.y() + res));
      if ((nearest - centre).norm() > radius) continue;
      label[static_cast<std::size_t>(iy - y0) * w + (ix - x0)] = -1;
    }
  }

  // Connected components (8-neighbourhood), in scan order; each split until it is small and its
  // hull has at most kMaxVertices vertices.
  const int max_cells =
      std::max(1, static_cast<int>(std::floor(settings_.obstacle_max_extent / res)));
  std::vector<std::array<int, 2>> component, stack;
  int next_label = 0;
  auto emit = [&](auto&& self, std::vector<std::array<int, 2>> cells) -> void {
    int lo_x = cells[0][0], hi_x = lo_x, lo_y = cells[0][1], hi_y = lo_y;
    for (const auto& c : cells) {
      lo_x = std::min(lo_x, c[0]);
      hi_x = std::max(hi_x, c[0]);
      lo_y = std::min(lo_y, c[1]);
      hi_y = std::max(hi_y, c[1]);
    }
    std::vector<std::array<int, 2>> hull;
    const bool small = hi_x - lo_x + 1 <= max_cells && hi_y - lo_y + 1 <= max_cells;
    if (small) {
      std::vector<std::array<int, 2>> corners;
      corners.reserve(cells.size() * 4);
      for (const auto& c : cells) {
        corners.push_back({c[0], c[1]});
        corners.push_back({c[0] + 1, c[1]});
        corners.push_back({c[0] + 1, c[1] + 1});
        corners.push_back({c[0], c[1] + 1});
      }
      hull = LatticeHull(std::move(corners));
    }
    if (small && static_cast<int>(hull.size()) <= ConvexPolygon::kMaxVertices) {
      std::vector<Vec2> vertices;
      vertices.reserve(hull.size());
      for (const auto& v : hull) vertices.push_back(origin + Vec2(v[0] * res, v[1] * res));
      out.obstacles.push_back(ConvexPolygon::FromVertices(vertices));
      return;
    }
    // Split at the middle of the longer side (a single cell is a square, so this ends).
    const bool along_x = hi_x - lo_x >= hi_y - lo_y;
    const int cut = along_x ? (lo_x + hi_x + 1) / 2 : (lo_y + hi_y + 1) / 2;
    std::vector<std::array<int, 2>> low, high;
    for (const auto& c : cells) ((along_x ? c[0] : c[1]) < cut ? low : high).push_back(c);
    self(self, std::move(low));
    self(self, std::move(high));
  };
  for (int iy = 0; iy < h; ++iy) {
    for (int ix = 0; ix < w; ++ix) {
      if (label[static_cast<std::size_t>(iy) * w + ix] != -1) continue;
      ++next_label;
      component.clear();
      stack.assign(1, {ix, iy});
      label[static_cast<std::size_t>(iy) * w + ix] = next_label;
      while (!stack.empty()) {
        const auto c = stack.back();
        stack.pop_back();
        component.push_back({c[0] + x0, c[1] + y0});
        for (int dy = -1; dy <= 1; ++dy) {
          for (int dx = -1; dx <= 1; ++dx) {
            const int nx = c[0] + dx, ny = c[1] + dy;
            if (nx < 0 || ny < 0 || nx >= w || ny >= h) continue;
            int& l = label[static_cast<std::size_t>(ny) * w + nx];
            if (l != -1) continue;
            l = next_label;
            stack.push_back({nx, ny});
          }
        }
      }
      emit(emit, component);
    }
  }
  return out;
}

std::size_t WorldMap::MemoryBytes() const { return impl_->MemoryBytes() + grid_.MemoryBytes(); }

std::size_t WorldMap::OctreeLeafCount() const { return impl_->tree.getNumLeafNodes(); }

void WorldMap::WriteOctree(const std::string& path) const {
  std::ofstream out(path, std::ios::binary);
  if (!out || !impl_->tree.writeBinaryConst(out) || !out.flush()) {
    throw std::runtime_error("WorldMap::WriteOctree: cannot write '" + path + "'");
  }
}

}  // namespace wardfleet::map
