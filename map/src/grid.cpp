#include "wardfleet/map/grid.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>

#include "wardfleet/controller/checks.hpp"

namespace wardfleet::map {

namespace {

constexpr float kFar = std::numeric_limits<float>::max() / 4.0f;

// Squared 1D distance transform of f (Felzenszwalb & Huttenlocher, "Distance Transforms of
// Sampled Functions", 2012): d[q] = min_p (q - p)^2 + f[p]. v, z are scratch of size n and n + 1.
void DistanceTransform1d(const float* f, int n, float* d, int* v, float* z) {
  int k = 0;
  v[0] = 0;
  z[0] = -kFar;
  z[1] = kFar;
  for (int q = 1; q < n; ++q) {
    if (f[q] >= kFar) continue;  // no obstacle here: contributes nothing
    if (f[v[k]] >= kFar) {       // the envelope so far is empty: start it here
      v[0] = q;
      k = 0;
      z[0] = -kFar;
      z[1] = kFar;
      continue;
    }
    float s = 0.0f;
    while (true) {
      const int p = v[k];
      s = ((f[q] + static_cast<float>(q) * static_cast<float>(q)) -
           (f[p] + static_cast<float>(p) * static_cast<float>(p))) /
          (2.0f * static_cast<float>(q - p));
      if (s > z[k] || k == 0) break;
      --k;
    }
    if (s <= z[k]) {  // k == 0 and q dominates everything before it
      v[0] = q;
      z[0] = -kFar;
      z[1] = kFar;
      continue;
    }
    ++k;
    v[k] = q;
    z[k] = s;
    z[k + 1] = kFar;
  }
  if (f[v[0]] >= kFar) {  // no obstacle on this line at all
    std::fill(d, d + n, kFar);
    return;
  }
  k = 0;
  for (int q = 0; q < n; ++q) {
    while (z[k + 1] < static_cast<float>(q)) ++k;
    const float dq = static_cast<float>(q - v[k]);
    d[q] = dq * dq + f[v[k]];
  }
}

using Box = Eigen::AlignedBox2d;

Box BoundsOf(const ConvexPolygon& poly) {
  Box box;
  for (const Vec2& v : poly.vertices()) box.extend(v);
  return box;
}

// Whether the axis-aligned square [lo, lo + size]^2 and the convex polygon (whose bounding box is
// `bounds`) overlap with positive area (separating axes: the square's two and the polygon's edge
// normals).
bool SquareOverlapsPolygon(const Vec2& lo, double size, const ConvexPolygon& poly,
                           const Box& bounds) {
  constexpr double kEps = 1e-9;
  if (bounds.max().x() <= lo.x() + kEps || bounds.min().x() >= lo.x() + size - kEps) return false;
  if (bounds.max().y() <= lo.y() + kEps || bounds.min().y() >= lo.y() + size - kEps) return false;
  const Vec2 corners[4] = {lo, lo + Vec2(size, 0.0), lo + Vec2(size, size), lo + Vec2(0.0, size)};
  const int n = poly.size();
  for (int i = 0; i < n; ++i) {
    const Vec2& a = poly.vertex(i);
    const Vec2& b = poly.vertex((i + 1) % n);
    const Vec2 normal(b.y() - a.y(), a.x() - b.x());  // outward for counter-clockwise vertices
    const double limit = normal.dot(a);
    double least = std::numeric_limits<double>::infinity();
    for (const Vec2& c : corners) least = std::min(least, normal.dot(c));
    if (least >= limit - kEps * normal.norm()) return false;
  }
  return true;
}

void Grow(CellBox* box, int ix, int iy) {
  if (box->empty()) {
    *box = {ix, iy, ix, iy};
    return;
  }
  box->x0 = std::min(box->x0, ix);
  box->y0 = std::min(box->y0, iy);
  box->x1 = std::max(box->x1, ix);
  box->y1 = std::max(box->y1, iy);
}

}  // namespace

DistanceGrid::DistanceGrid(Vec2 origin, double resolution, int size_x, int size_y,
                           double max_distance)
    : origin_(origin),
      resolution_(resolution),
      size_x_(size_x),
      size_y_(size_y),
      max_distance_(max_distance) {
  if (!(resolution > 0.0) || !std::isfinite(resolution)) {
    throw std::invalid_argument("DistanceGrid: resolution must be positive, got " +
                                controller::FormatFixed(resolution, 6));
  }
  if (size_x <= 0 || size_y <= 0 || static_cast<long long>(size_x) * size_y > (1LL << 28)) {
    throw std::invalid_argument("DistanceGrid: size " + std::to_string(size_x) + " x " +
                                std::to_string(size_y) + " cells is empty or too large");
  }
  if (!(max_distance > 0.0) || !std::isfinite(max_distance)) {
    throw std::invalid_argument("DistanceGrid: max_distance must be positive, got " +
                                controller::FormatFixed(max_distance, 6));
  }
  if (!origin.allFinite()) throw std::invalid_argument("DistanceGrid: origin is not finite");
  const std::size_t cells = static_cast<std::size_t>(size_x) * static_cast<std::size_t>(size_y);
  static_.assign(cells, 0);
  observed_.assign(cells, 0);
  blocks_x_ = (size_x + kObservedBlock - 1) / kObservedBlock;
  observed_blocks_.assign(
      static_cast<std::size_t>(blocks_x_) * ((size_y + kObservedBlock - 1) / kObservedBlock), 0);
  distance_.assign(cells, static_cast<float>(max_distance));
}

void DistanceGrid::CellOf(const Vec2& p, int* ix, int* iy) const {
  const Vec2 u = (p - origin_) / resolution_;
  // Clamp before converting so that far-away or non-finite points give out-of-bounds indices
  // rather than undefined conversions.
  const auto to_index = [](double v) {
    if (!(v > -1e9)) return -1000000000;
    if (v > 1e9) return 1000000000;
    return static_cast<int>(std::floor(v));
  };
  *ix = to_index(u.x());
  *iy = to_index(u.y());
}

Vec2 DistanceGrid::CellCentre(int ix, int iy) const {
  return origin_ + resolution_ * Vec2(ix + 0.5, iy + 0.5);
}

void DistanceGrid::AddStatic(const ConvexPolygon& piece) {
  const Box bounds = BoundsOf(piece);
  int x0, y0, x1, y1;
  CellOf(bounds.min(), &x0, &y0);
  CellOf(bounds.max(), &x1, &y1);
  x0 = std::max(x0, 0);
  y0 = std::max(y0, 0);
  x1 = std::min(x1, size_x_ - 1);
  y1 = std::min(y1, size_y_ - 1);
  for (int iy = y0; iy <= y1; ++iy) {
    for (int ix = x0; ix <= x1; ++ix) {
      const std::size_t i = static_cast<std::size_t>(iy) * size_x_ + ix;
      if (static_[i]) continue;
      const Vec2 lo = origin_ + resolution_ * Vec2(ix, iy);
      if (!SquareOverlapsPolygon(lo, resolution_, piece, bounds)) continue;
      static_[i] = 1;
      if (!observed_[i]) Grow(&dirty_, ix, iy);
    }
  }
}

void DistanceGrid::SetObserved(int ix, int iy, bool occupied) {
  if (!InBounds(ix, iy)) return;
  const std::size_t i = static_cast<std::size_t>(iy) * size_x_ + ix;
  const std::uint8_t value = occupied ? 1 : 0;
  if (observed_[i] == value) return;
  observed_[i] = value;
  std::uint32_t& block =
      observed_blocks_[static_cast<std::size_t>(iy / kObservedBlock) * blocks_x_ +
                       ix / kObservedBlock];
  block = occupied ? block + 1 : block - 1;
  if (!static_[i]) Grow(&dirty_, ix, iy);
}

bool DistanceGrid::AnyObservedIn(int x0, int y0, int x1, int y1) const {
  x0 = std::max(x0, 0);
  y0 = std::max(y0, 0);
  x1 = std::min(x1, size_x_ - 1);
  y1 = std::min(y1, size_y_ - 1);
  for (int by = y0 / kObservedBlock; by <= y1 / kObservedBlock && y0 <= y1; ++by) {
    for (int bx = x0 / kObservedBlock; bx <= x1 / kObservedBlock && x0 <= x1; ++bx) {
      if (observed_blocks_[static_cast<std::size_t>(by) * blocks_x_ + bx] == 0) continue;
      // The block holds some: look at its cells inside the box.
      const int cx1 = std::min(x1, (bx + 1) * kObservedBlock - 1);
      const int cy1 = std::min(y1, (by + 1) * kObservedBlock - 1);
      for (int iy = std::max(y0, by * kObservedBlock); iy <= cy1; ++iy) {
        for (int ix = std::max(x0, bx * kObservedBlock); ix <= cx1; ++ix) {
          if (observed_[static_cast<std::size_t>(iy) * size_x_ + ix]) return true;
        }
      }
    }
  }
  return false;
}

bool DistanceGrid::Occupied(int ix, int iy) const {
  if (!InBounds(ix, iy)) return true;
  const std::size_t i = static_cast<std::size_t>(iy) * size_x_ + ix;
  return static_[i] || observed_[i];
}

bool DistanceGrid::StaticOccupied(int ix, int iy) const {
  return InBounds(ix, iy) && static_[static_cast<std::size_t>(iy) * size_x_ + ix];
}

bool DistanceGrid::ObservedOccupied(int ix, int iy) const {
  return InBounds(ix, iy) && observed_[static_cast<std::size_t>(iy) * size_x_ + ix];
}

CellBox DistanceGrid::Update() {
  if (dirty_.empty()) return {};
  const int reach = static_cast<int>(std::ceil(max_distance_ / resolution_)) + 1;
  // Cells whose truncated distance may have changed, and the cells whose occupancy they depend on.
  const CellBox region{std::max(dirty_.x0 - reach, 0), std::max(dirty_.y0 - reach, 0),
                       std::min(dirty_.x1 + reach, size_x_ - 1),
                       std::min(dirty_.y1 + reach, size_y_ - 1)};
  const CellBox source{std::max(region.x0 - reach, 0), std::max(region.y0 - reach, 0),
                       std::min(region.x1 + reach, size_x_ - 1),
                       std::min(region.y1 + reach, size_y_ - 1)};
  const int w = source.x1 - source.x0 + 1;
  const int h = source.y1 - source.y0 + 1;
  std::vector<float> f(static_cast<std::size_t>(w) * h);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      f[static_cast<std::size_t>(y) * w + x] = Occupied(source.x0 + x, source.y0 + y) ? 0.0f : kFar;
    }
  }
  const int n = std::max(w, h);
  std::vector<float> line(n), out(n), z(n + 1);
  std::vector<int> v(n);
  // Columns, then rows (the transform is separable).
  for (int x = 0; x < w; ++x) {
    for (int y = 0; y < h; ++y) line[y] = f[static_cast<std::size_t>(y) * w + x];
    DistanceTransform1d(line.data(), h, out.data(), v.data(), z.data());
    for (int y = 0; y < h; ++y) f[static_cast<std::size_t>(y) * w + x] = out[y];
  }
  for (int y = 0; y < h; ++y) {
    float* row = &f[static_cast<std::size_t>(y) * w];
    DistanceTransform1d(row, w, out.data(), v.data(), z.data());
    std::copy(out.begin(), out.begin() + w, row);
  }
  const float half = static_cast<float>(resolution_ / 2.0);
  const float cap = static_cast<float>(max_distance_);
  for (int iy = region.y0; iy <= region.y1; ++iy) {
    for (int ix = region.x0; ix <= region.x1; ++ix) {
      const float d2 = f[static_cast<std::size_t>(iy - source.y0) * w + (ix - source.x0)];
      float d;
      if (d2 <= 0.0f) {
        d = -half;  // occupied: -res/2 so that interpolation reaches 0 on the cell's boundary
      } else if (d2 >= kFar) {
        d = cap;
      } else {
        d = std::min(std::sqrt(d2) * static_cast<float>(resolution_) - half, cap);
      }
      distance_[static_cast<std::size_t>(iy) * size_x_ + ix] = d;
    }
  }
  dirty_ = {};
  ++revision_;
  return region;
}

float DistanceGrid::CellDistance(int ix, int iy) const {
  if (!InBounds(ix, iy)) return 0.0f;
  return std::max(distance_[static_cast<std::size_t>(iy) * size_x_ + ix], 0.0f);
}

double DistanceGrid::Distance(const Vec2& p) const {
  const Vec2 u = (p - origin_) / resolution_ - Vec2(0.5, 0.5);
  if (!(u.x() >= 0.0 && u.y() >= 0.0 && u.x() <= size_x_ - 1 && u.y() <= size_y_ - 1)) {
    return 0.0;
  }
  const int x0 = std::min(static_cast<int>(u.x()), size_x_ - 2 < 0 ? 0 : size_x_ - 2);
  const int y0 = std::min(static_cast<int>(u.y()), size_y_ - 2 < 0 ? 0 : size_y_ - 2);
  const int x1 = std::min(x0 + 1, size_x_ - 1);
  const int y1 = std::min(y0 + 1, size_y_ - 1);
  const double tx = u.x() - x0;
  const double ty = u.y() - y0;
  const auto at = [&](int x, int y) {
    return static_cast<double>(distance_[static_cast<std::size_t>(y) * size_x_ + x]);
  };
  const double d = (1.0 - ty) * ((1.0 - tx) * at(x0, y0) + tx * at(x1, y0)) +
                   ty * ((1.0 - tx) * at(x0, y1) + tx * at(x1, y1));
  return std::max(d, 0.0);
}

namespace {

// Calls visit(point) for points along the rectangle's boundary no farther apart than `spacing`;
// stops early when visit returns false. Returns false when stopped early.
template <typename Visit>
bool VisitBoundary(const Pose2& pose, double length, double width, double spacing, Visit&& visit) {
  const Vec2 c(pose.x, pose.y);
  const Vec2 ax(std::cos(pose.heading), std::sin(pose.heading));
  const Vec2 ay(-ax.y(), ax.x());
  const Vec2 corners[4] = {
      c + 0.5 * length * ax + 0.5 * width * ay, c - 0.5 * length * ax + 0.5 * width * ay,
      c - 0.5 * length * ax - 0.5 * width * ay, c + 0.5 * length * ax - 0.5 * width * ay};
  for (int side = 0; side < 4; ++side) {
    const Vec2& a = corners[side];
    const Vec2& b = corners[(side + 1) % 4];
    const int steps = std::max(1, static_cast<int>(std::ceil((b - a).norm() / spacing)));
    for (int k = 0; k < steps; ++k) {
      if (!visit(a + (b - a) * (static_cast<double>(k) / steps))) return false;
    }
  }
  return true;
}

}  // namespace

// Why the boundary and then (sometimes) the interior: for an obstacle outside the rectangle, the
// nearest point of the rectangle lies on its boundary, so the least distance over the boundary is
// the clearance. An obstacle wholly inside has every boundary point within width/2 of it, so the
// interior needs looking at only when the boundary's least distance is at most width/2.
double DistanceGrid::FootprintClearance(const Pose2& pose, double length, double width) const {
  double least = max_distance_;
  VisitBoundary(pose, length, width, resolution_, [&](const Vec2& p) {
    least = std::min(least, Distance(p));
    return least > 0.0;
  });
  if (least <= 0.0) return 0.0;
  if (least <= 0.5 * width + resolution_ && SomethingInside(pose, length, width, least)) return 0.0;
  return least;
}

// Whether an occupied cell lies inside the rectangle, given that its boundary is at least
// `boundary_clearance` from everything occupied. A lattice of nx x ny points at the centres of
// cells of size sx x sy tiling the rectangle: anything inside is within half a cell's diagonal hd
// of one of them, and anything outside is at least boundary_clearance + min(sx, sy)/2 from all of
// them. So when that exceeds hd (plus a cell of slack for the grid) and no lattice point reads
// within hd, nothing is inside; otherwise look at the cells whose centres lie inside.
bool DistanceGrid::SomethingInside(const Pose2& pose, double length, double width,
                                   double boundary_clearance) const {
  const Vec2 c(pose.x, pose.y);
  const Vec2 ax(std::cos(pose.heading), std::sin(pose.heading));
  const Vec2 ay(-ax.y(), ax.x());
  constexpr double kSpacing = 0.4;
  const int nx = std::max(1, static_cast<int>(std::ceil(length / kSpacing)));
  const int ny = std::max(1, static_cast<int>(std::ceil(width / kSpacing)));
  const double sx = length / nx, sy = width / ny;
  const double hd = 0.5 * std::hypot(sx, sy);
  if (boundary_clearance + 0.5 * std::min(sx, sy) > hd + resolution_) {
    bool clear = true;
    for (int i = 0; i < nx && clear; ++i) {
      for (int j = 0; j < ny && clear; ++j) {
        const Vec2 p =
            c + (-0.5 * length + (i + 0.5) * sx) * ax + (-0.5 * width + (j + 0.5) * sy) * ay;
        clear = Distance(p) > hd + resolution_;
      }
    }
    if (clear) return false;
  }
  const double r = 0.5 * std::hypot(length, width);
  int x0, y0, x1, y1;
  CellOf(c - Vec2(r, r), &x0, &y0);
  CellOf(c + Vec2(r, r), &x1, &y1);
  for (int iy = y0; iy <= y1; ++iy) {
    for (int ix = x0; ix <= x1; ++ix) {
      const Vec2 d = CellCentre(ix, iy) - c;
      if (std::abs(d.dot(ax)) > 0.5 * length || std::abs(d.dot(ay)) > 0.5 * width) continue;
      if (Occupied(ix, iy)) return true;
    }
  }
  return false;
}

bool DistanceGrid::FootprintFree(const Pose2& pose, double length, double width,
                                 double margin) const {
  const Vec2 c(pose.x, pose.y);
  const double circumradius = 0.5 * std::hypot(length, width);
  // Every point of the rectangle is within the circumradius of its centre. (A truncated distance
  // is still a lower bound.)
  if (Distance(c) - circumradius >= margin) return true;
  const Vec2 ax(std::cos(pose.heading), std::sin(pose.heading));
  const Vec2 ay(-ax.y(), ax.x());
  const Vec2 corners[4] = {
      c + 0.5 * length * ax + 0.5 * width * ay, c - 0.5 * length * ax + 0.5 * width * ay,
      c - 0.5 * length * ax - 0.5 * width * ay, c + 0.5 * length * ax - 0.5 * width * ay};
  for (int side = 0; side < 4; ++side) {
    if (!SegmentClear(corners[side], corners[(side + 1) % 4], margin)) return false;
  }
  if (margin > 0.5 * width + resolution_) return true;  // nothing can hide inside
  return !SomethingInside(pose, length, width, margin);
}

// Whether Distance() >= threshold along the segment, at least every resolution_. Where the
// distance is well above the threshold the walk strides: the interpolated field changes by at most
// sqrt(2) per metre (each bilinear gradient component is at most 1), so nothing closer than
// (d - threshold) / sqrt(2) along the way can bring it under.
bool DistanceGrid::SegmentClear(const Vec2& a, const Vec2& b, double threshold) const {
  const double length = (b - a).norm();
  const Vec2 u = length > 0.0 ? Vec2((b - a) / length) : Vec2(1.0, 0.0);
  double t = 0.0;
  while (true) {
    const double d = Distance(a + std::min(t, length) * u);
    if (d < threshold) return false;
    if (t >= length) return true;
    t += std::max((d - threshold) / std::numbers::sqrt2, resolution_);
  }
}

std::size_t DistanceGrid::MemoryBytes() const {
  return sizeof(*this) + static_.capacity() + observed_.capacity() +
         distance_.capacity() * sizeof(float);
}

}  // namespace wardfleet::map
