#include "wardfleet/runs/reference_path.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace wardfleet::runs {

namespace {
constexpr double kArcStep = 0.02;  // m between samples on a fillet
}

std::vector<Vec2> FilletPolyline(const std::vector<Vec2>& polyline, double radius) {
  std::vector<Vec2> pts;
  for (const Vec2& p : polyline) {
    if (pts.empty() || (p - pts.back()).norm() > 1e-9) pts.push_back(p);
  }
  if (pts.size() < 2) {
    throw std::invalid_argument("reference needs at least 2 distinct points");
  }
  if (radius <= 0.0 || pts.size() == 2) return pts;
  // Each corner takes r tan(turn/2) of both its legs; on every leg the two ends' shares must fit
  // (the rule of docs/scenario-format.md).
  const std::size_t n = pts.size();
  std::vector<double> tangent(n, 0.0), turn(n, 0.0);
  for (std::size_t i = 1; i + 1 < n; ++i) {
    const Vec2 d0 = (pts[i] - pts[i - 1]).normalized(), d1 = (pts[i + 1] - pts[i]).normalized();
    turn[i] = std::atan2(d0.x() * d1.y() - d0.y() * d1.x(), d0.dot(d1));
    tangent[i] = radius * std::tan(0.5 * std::abs(turn[i]));
  }
  for (std::size_t i = 1; i + 1 < n; ++i) {
    const double leg_in = (pts[i] - pts[i - 1]).norm(), leg_out = (pts[i + 1] - pts[i]).norm();
    if (tangent[i] + tangent[i - 1] > leg_in + 1e-9 ||
        tangent[i] + tangent[i + 1] > leg_out + 1e-9) {
      std::ostringstream os;
      os << "fillet radius " << radius << " m does not fit the corner at (" << pts[i].x() << ", "
         << pts[i].y() << "): it needs " << tangent[i] << " m of each leg";
      throw std::invalid_argument(os.str());
    }
  }
  std::vector<Vec2> out{pts.front()};
  for (std::size_t i = 1; i + 1 < n; ++i) {
    if (std::abs(turn[i]) < 1e-9) {
      out.push_back(pts[i]);
      continue;
    }
    const Vec2 d0 = (pts[i] - pts[i - 1]).normalized();
    const Vec2 a = pts[i] - tangent[i] * d0;
    const Vec2 left(-d0.y(), d0.x());
    const Vec2 centre = a + (turn[i] > 0.0 ? 1.0 : -1.0) * radius * left;
    const double start = std::atan2(a.y() - centre.y(), a.x() - centre.x());
    const int steps =
        std::max(2, static_cast<int>(std::ceil(radius * std::abs(turn[i]) / kArcStep)));
    for (int k = 0; k <= steps; ++k) {
      const double ang = start + turn[i] * k / steps;
      out.emplace_back(centre.x() + radius * std::cos(ang), centre.y() + radius * std::sin(ang));
    }
  }
  out.push_back(pts.back());
  return out;
}

ReferencePath::ReferencePath(const ReferenceSpec& spec)
    : spec_(spec), points_(FilletPolyline(spec.polyline, spec.fillet_radius)) {
  stations_.resize(points_.size());
  stations_[0] = 0.0;
  for (std::size_t i = 1; i < points_.size(); ++i) {
    stations_[i] = stations_[i - 1] + (points_[i] - points_[i - 1]).norm();
  }
}

Vec2 ReferencePath::PointAt(double s) const {
  if (s <= 0.0) {
    const Vec2 d = (points_[1] - points_[0]).normalized();
    return points_[0] + s * d;
  }
  if (s >= length()) {
    const std::size_t n = points_.size();
    const Vec2 d = (points_[n - 1] - points_[n - 2]).normalized();
    return points_[n - 1] + (s - length()) * d;
  }
  const auto it = std::upper_bound(stations_.begin(), stations_.end(), s);
  const std::size_t i = static_cast<std::size_t>(it - stations_.begin());  // s in [st[i-1], st[i])
  const double seg = stations_[i] - stations_[i - 1];
  const double t = seg > 0.0 ? (s - stations_[i - 1]) / seg : 0.0;
  return points_[i - 1] + t * (points_[i] - points_[i - 1]);
}

double ReferencePath::TangentAt(double s) const {
  std::size_t i;
  if (s <= 0.0) {
    i = 1;
  } else if (s >= length()) {
    i = points_.size() - 1;
  } else {
    i = static_cast<std::size_t>(std::upper_bound(stations_.begin(), stations_.end(), s) -
                                 stations_.begin());
  }
  const Vec2 d = points_[i] - points_[i - 1];
  return std::atan2(d.y(), d.x());
}

double ReferencePath::Project(const Vec2& p, double s_from, double search_window) const {
  // Walk the segments overlapping [s_from, s_from + window], plus the straight extension.
  double best_s = s_from, best_d2 = (PointAt(s_from) - p).squaredNorm();
  const double s_to = s_from + search_window;
  // The nearest point of each segment within the window (the segment clipped to it).
  auto consider = [&](const Vec2& a, const Vec2& b, double sa) {
    const Vec2 ab = b - a;
    const double len = ab.norm();
    if (len <= 0.0) return;
    const double t_lo = std::clamp((s_from - sa) / len, 0.0, 1.0);
    const double t_hi = std::clamp((s_to - sa) / len, 0.0, 1.0);
    if (t_lo > t_hi) return;
    const double t = std::clamp((p - a).dot(ab) / (len * len), t_lo, t_hi);
    const double d2 = (a + t * ab - p).squaredNorm();
    if (d2 < best_d2) {
      best_d2 = d2;
      best_s = sa + t * len;
    }
  };
  std::size_t i = static_cast<std::size_t>(
      std::upper_bound(stations_.begin(), stations_.end(), s_from) - stations_.begin());
  if (i > 0) --i;
  for (; i + 1 < points_.size() && stations_[i] <= s_to; ++i) {
    consider(points_[i], points_[i + 1], stations_[i]);
  }
  if (s_to > length()) consider(PointAt(length()), PointAt(s_to), length());
  return std::max(best_s, s_from);
}

double ReferencePath::LateralOffset(const Vec2& p, double s) const {
  const double h = TangentAt(s);
  const Vec2 rel = p - PointAt(s);
  return -std::sin(h) * rel.x() + std::cos(h) * rel.y();
}

void ReferencePath::Window(double s, double dt, std::span<controller::ReferencePoint> out) const {
  for (std::size_t j = 0; j < out.size(); ++j) {
    const double sj = s + static_cast<double>(j + 1) * spec_.speed * dt;
    const Vec2 p = PointAt(sj);
    out[j].x = p.x();
    out[j].y = p.y();
    out[j].heading = spec_.heading_mode == ReferenceSpec::HeadingMode::kFixed ? spec_.fixed_heading
                                                                              : TangentAt(sj);
    out[j].v_f = spec_.speed;
    out[j].v_r = spec_.speed;
  }
}

}  // namespace wardfleet::runs
