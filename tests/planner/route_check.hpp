#pragma once
// Independent checks of routes for the planner tests: exact footprint clearance against the
// facility's solid pieces (not the planner's grid), and a shortest path for the reference point
// on the map inflated by the footprint's half-width plus the margin (a lower bound of any route's
// length), computed on a grid of this file's own with A* and string pulling.

#include <algorithm>
#include <cmath>
#include <limits>
#include <queue>
#include <vector>

#include "wardfleet/controller/geometry.hpp"
#include "wardfleet/map/clearance.hpp"
#include "wardfleet/map/facility.hpp"

namespace wardfleet::testing {

using controller::ConvexPolygon;
using controller::Pose2;
using controller::Vec2;

// The least distance from an oriented rectangle at each pose to any solid piece of the facility.
using ExactClearance = map::ExactClearance;

// Shortest paths of a point that keeps `inflation` from every solid piece.
class InflatedShortestPath {
 public:
  InflatedShortestPath(const map::Facility& facility, double inflation, double cell = 0.05)
      : cell_(cell) {
    double x0 = 1e9, y0 = 1e9, x1 = -1e9, y1 = -1e9;
    for (const Vec2& p : facility.outline) {
      x0 = std::min(x0, p.x());
      y0 = std::min(y0, p.y());
      x1 = std::max(x1, p.x());
      y1 = std::max(y1, p.y());
    }
    origin_ = Vec2(x0 - 1.0, y0 - 1.0);
    nx_ = static_cast<int>((x1 - x0 + 2.0) / cell) + 1;
    ny_ = static_cast<int>((y1 - y0 + 2.0) / cell) + 1;
    blocked_.assign(static_cast<std::size_t>(nx_) * ny_, 0);
    // Outside the outline is blocked too.
    for (int iy = 0; iy < ny_; ++iy) {
      for (int ix = 0; ix < nx_; ++ix) {
        if (!Inside(facility.outline, Centre(ix, iy))) blocked_[Index(ix, iy)] = 1;
      }
    }
    for (const ConvexPolygon& piece : facility.SolidPieces()) {
      double px0 = 1e9, py0 = 1e9, px1 = -1e9, py1 = -1e9;
      for (const Vec2& v : piece.vertices()) {
        px0 = std::min(px0, v.x());
        py0 = std::min(py0, v.y());
        px1 = std::max(px1, v.x());
        py1 = std::max(py1, v.y());
      }
      const int ix0 = std::max(0, static_cast<int>((px0 - inflation - origin_.x()) / cell) - 1);
      const int iy0 = std::max(0, static_cast<int>((py0 - inflation - origin_.y()) / cell) - 1);
      const int ix1 =
          std::min(nx_ - 1, static_cast<int>((px1 + inflation - origin_.x()) / cell) + 1);
      const int iy1 =
          std::min(ny_ - 1, static_cast<int>((py1 + inflation - origin_.y()) / cell) + 1);
      for (int iy = iy0; iy <= iy1; ++iy) {
        for (int ix = ix0; ix <= ix1; ++ix) {
          if (blocked_[Index(ix, iy)]) continue;
          if (PointPolygonDistance(Centre(ix, iy), piece) < inflation) blocked_[Index(ix, iy)] = 1;
        }
      }
    }
  }

  // Length of the shortest path from a to b (A* on the 8-connected grid, then string pulled with
  // line-of-sight tests); +infinity when there is none.
  double Length(const Vec2& a, const Vec2& b) const {
    const int s = CellIndex(a), g = CellIndex(b);
    if (s < 0 || g < 0) return std::numeric_limits<double>::infinity();
    std::vector<float> cost(blocked_.size(), std::numeric_limits<float>::infinity());
    std::vector<int> parent(blocked_.size(), -1);
    using Entry = std::pair<float, int>;
    std::priority_queue<Entry, std::vector<Entry>, std::greater<>> open;
    const auto h = [&](int i) { return static_cast<float>((Centre(i % nx_, i / nx_) - b).norm()); };
    cost[s] = 0.0f;
    open.push({h(s), s});
    while (!open.empty()) {
      const auto [f, i] = open.top();
      open.pop();
      if (i == g) break;
      if (f - h(i) > cost[i] + 1e-4f) continue;
      const int ix = i % nx_, iy = i / nx_;
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dx = -1; dx <= 1; ++dx) {
          if (dx == 0 && dy == 0) continue;
          const int jx = ix + dx, jy = iy + dy;
          if (jx < 0 || jy < 0 || jx >= nx_ || jy >= ny_) continue;
          const int j = Index(jx, jy);
          if (blocked_[j] && j != g) continue;
          const float step = static_cast<float>(cell_ * ((dx && dy) ? std::sqrt(2.0) : 1.0));
          if (cost[i] + step < cost[j]) {
            cost[j] = cost[i] + step;
            parent[j] = i;
            open.push({cost[j] + h(j), j});
          }
        }
      }
    }
    if (parent[g] < 0) return std::numeric_limits<double>::infinity();
    std::vector<Vec2> cells;
    for (int i = g; i >= 0; i = parent[i]) cells.push_back(Centre(i % nx_, i / nx_));
    std::reverse(cells.begin(), cells.end());
    cells.front() = a;
    cells.back() = b;
    // String pulling: from each kept point, the farthest later point in sight.
    double length = 0.0;
    std::size_t i = 0;
    while (i + 1 < cells.size()) {
      std::size_t j = i + 1;
      for (std::size_t k = cells.size() - 1; k > i + 1; --k) {
        if (InSight(cells[i], cells[k])) {
          j = k;
          break;
        }
      }
      length += (cells[j] - cells[i]).norm();
      i = j;
    }
    return length;
  }

 private:
  static bool Inside(const std::vector<Vec2>& polygon, const Vec2& p) {
    bool inside = false;
    for (std::size_t i = 0, j = polygon.size() - 1; i < polygon.size(); j = i++) {
      const Vec2& u = polygon[i];
      const Vec2& v = polygon[j];
      if ((u.y() > p.y()) != (v.y() > p.y()) &&
          p.x() < (v.x() - u.x()) * (p.y() - u.y()) / (v.y() - u.y()) + u.x()) {
        inside = !inside;
      }
    }
    return inside;
  }
  static double PointPolygonDistance(const Vec2& p, const ConvexPolygon& poly) {
    if (poly.Contains(p)) return 0.0;
    double least = std::numeric_limits<double>::infinity();
    for (int i = 0; i < poly.size(); ++i) {
      const controller::Segment edge{poly.vertex(i), poly.vertex((i + 1) % poly.size())};
      least = std::min(least, controller::PointSegmentDistance(p, edge));
    }
    return least;
  }
  bool InSight(const Vec2& a, const Vec2& b) const {
    const int steps = static_cast<int>(std::ceil((b - a).norm() / (0.5 * cell_))) + 1;
    for (int k = 0; k <= steps; ++k) {
      const int i = CellIndex(a + (b - a) * (static_cast<double>(k) / steps));
      if (i < 0) return false;
      if (blocked_[i] && k != 0 && k != steps) return false;  // the ends were checked exactly
    }
    return true;
  }
  int Index(int ix, int iy) const { return iy * nx_ + ix; }
  Vec2 Centre(int ix, int iy) const { return origin_ + cell_ * Vec2(ix + 0.5, iy + 0.5); }
  int CellIndex(const Vec2& p) const {
    const int ix = static_cast<int>(std::floor((p.x() - origin_.x()) / cell_));
    const int iy = static_cast<int>(std::floor((p.y() - origin_.y()) / cell_));
    if (ix < 0 || iy < 0 || ix >= nx_ || iy >= ny_) return -1;
    return Index(ix, iy);
  }

  double cell_;
  Vec2 origin_;
  int nx_ = 0, ny_ = 0;
  std::vector<std::uint8_t> blocked_;
};

}  // namespace wardfleet::testing
