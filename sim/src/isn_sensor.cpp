#include "wardfleet/sim/isn_sensor.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "wardfleet/controller/checks.hpp"

namespace wardfleet::sim {

namespace {

// First entry of the ray o + t d (t in [0, t_best)) into the prism base x [0, height]
// (Cyrus-Beck); updates t_best when it hits nearer.
void CastPrism(const Eigen::Vector3d& o, const Eigen::Vector3d& d,
               const controller::ConvexPolygon& base, double height, double* t_best) {
  double t_in = 0.0, t_out = *t_best;
  // z slab [0, height]
  if (d.z() == 0.0) {
    if (o.z() < 0.0 || o.z() > height) return;
  } else {
    double ta = (0.0 - o.z()) / d.z(), tb = (height - o.z()) / d.z();
    if (ta > tb) std::swap(ta, tb);
    t_in = std::max(t_in, ta);
    t_out = std::min(t_out, tb);
  }
  const int n = base.size();
  for (int i = 0; i < n && t_in <= t_out; ++i) {
    const controller::Vec2& a = base.vertex(i);
    const controller::Vec2& b = base.vertex((i + 1) % n);
    const controller::Vec2 normal(b.y() - a.y(), a.x() - b.x());  // outward (counter-clockwise)
    const double num = normal.x() * (o.x() - a.x()) + normal.y() * (o.y() - a.y());
    const double den = normal.x() * d.x() + normal.y() * d.y();
    if (den == 0.0) {
      if (num > 0.0) return;
      continue;
    }
    const double t = -num / den;
    if (den < 0.0) {
      t_in = std::max(t_in, t);
    } else {
      t_out = std::min(t_out, t);
    }
  }
  if (t_in <= t_out && t_in > 0.0 && t_in < *t_best) *t_best = t_in;
}

void Bounds(const controller::ConvexPolygon& p, Eigen::Vector2d* lo, Eigen::Vector2d* hi) {
  *lo = Eigen::Vector2d::Constant(std::numeric_limits<double>::infinity());
  *hi = -*lo;
  for (const controller::Vec2& v : p.vertices()) {
    *lo = lo->cwiseMin(v);
    *hi = hi->cwiseMax(v);
  }
}

bool BoxesMeet(const Eigen::Vector2d& lo_a, const Eigen::Vector2d& hi_a,
               const Eigen::Vector2d& lo_b, const Eigen::Vector2d& hi_b) {
  return lo_a.x() <= hi_b.x() && lo_b.x() <= hi_a.x() && lo_a.y() <= hi_b.y() &&
         lo_b.y() <= hi_a.y();
}

}  // namespace

void IsnSensorSettings::Validate() const {
  auto bad = [](const std::string& field, double value, const std::string& want) {
    throw std::invalid_argument("IsnSensorSettings: " + field + " = " +
                                controller::FormatNumber(value) + ": " + want);
  };
  if (pixels_x < 1 || pixels_x > 2000) bad("pixels_x", pixels_x, "must be in [1, 2000]");
  if (pixels_y < 1 || pixels_y > 2000) bad("pixels_y", pixels_y, "must be in [1, 2000]");
  if (!(wall_height > 0.0) || !std::isfinite(wall_height))
    bad("wall_height", wall_height, "must be positive m");
  if (!(range_noise >= 0.0) || !std::isfinite(range_noise))
    bad("range_noise", range_noise, "must be >= 0 m");
  if (!(voxel_size > 0.0) || !std::isfinite(voxel_size))
    bad("voxel_size", voxel_size, "must be positive m");
}

std::vector<Eigen::Vector3f> ReduceCloud(std::span<const Eigen::Vector3f> raw, double band_min,
                                         double band_max, double voxel_size) {
  // Sort by voxel key, then average runs. Key: column (x, y) and layer, the floor class below
  // every layer. 21 bits per coordinate: +-104 km at 0.10 m.
  const double inv = 1.0 / voxel_size;
  constexpr std::int64_t kOffset = 1 << 20;
  std::vector<std::pair<std::uint64_t, std::uint32_t>> keyed;
  keyed.reserve(raw.size());
  for (std::size_t i = 0; i < raw.size(); ++i) {
    const Eigen::Vector3f& p = raw[i];
    if (!p.allFinite() || p.z() > band_max) continue;
    const std::int64_t kx = static_cast<std::int64_t>(std::floor(p.x() * inv)) + kOffset;
    const std::int64_t ky = static_cast<std::int64_t>(std::floor(p.y() * inv)) + kOffset;
    const std::int64_t kz =
        p.z() < band_min ? 0 : static_cast<std::int64_t>(std::floor(p.z() * inv)) + kOffset + 1;
    if (kx < 0 || ky < 0 || kz < 0 || kx >= 2 * kOffset || ky >= 2 * kOffset || kz >= 2 * kOffset)
      continue;
    const std::uint64_t key = (static_cast<std::uint64_t>(kx) << 42) |
                              (static_cast<std::uint64_t>(ky) << 21) |
                              static_cast<std::uint64_t>(kz);
    keyed.emplace_back(key, static_cast<std::uint32_t>(i));
  }
  std::sort(keyed.begin(), keyed.end());
  std::vector<Eigen::Vector3f> out;
  for (std::size_t i = 0; i < keyed.size();) {
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    std::size_t j = i;
    for (; j < keyed.size() && keyed[j].first == keyed[i].first; ++j) {
      sum += raw[keyed[j].second].cast<double>();
    }
    out.push_back((sum / static_cast<double>(j - i)).cast<float>());
    i = j;
  }
  return out;
}

IsnSensor::IsnSensor(const map::Facility& facility, const map::IsnMount& mount,
                     IsnSensorSettings settings, std::uint64_t seed)
    : mount_(mount),
      settings_(settings),
      band_min_(facility.band_min),
      band_max_(facility.band_max),
      rng_(seed),
      noise_(0.0, 1.0) {
  settings_.Validate();
  if (!mount_.position.allFinite() || !std::isfinite(mount_.yaw) || !std::isfinite(mount_.range)) {
    throw std::invalid_argument("IsnSensor: ISN '" + mount_.id +
                                "' has a non-finite pose or range");
  }
  for (const double fov : {mount_.fov_x, mount_.fov_y}) {
    if (!(fov > 0.0 && fov < M_PI)) {
      throw std::invalid_argument("IsnSensor: ISN '" + mount_.id + "' field of view " +
                                  controller::FormatNumber(fov) + " rad is outside (0, pi)");
    }
  }
  const double tx = std::tan(0.5 * mount_.fov_x), ty = std::tan(0.5 * mount_.fov_y);
  const double c = std::cos(mount_.yaw), s = std::sin(mount_.yaw);
  rays_.reserve(static_cast<std::size_t>(settings_.pixels_x) * settings_.pixels_y);
  for (int v = 0; v < settings_.pixels_y; ++v) {
    for (int u = 0; u < settings_.pixels_x; ++u) {
      const double lx = (2.0 * (u + 0.5) / settings_.pixels_x - 1.0) * tx;
      const double ly = (2.0 * (v + 0.5) / settings_.pixels_y - 1.0) * ty;
      rays_.push_back(Eigen::Vector3d(c * lx - s * ly, s * lx + c * ly, -1.0).normalized());
    }
  }
  // What the pyramid can reach: its footprint on the floor (it widens downwards), cut by range.
  const double h = std::max(0.0, mount_.position.z());
  const double r = std::min(h * std::hypot(tx, ty), mount_.range);
  view_lo_ = mount_.position.head<2>() - Eigen::Vector2d(r, r);
  view_hi_ = mount_.position.head<2>() + Eigen::Vector2d(r, r);
  for (const controller::ConvexPolygon& piece : facility.SolidPieces()) {
    Eigen::Vector2d lo, hi;
    Bounds(piece, &lo, &hi);
    if (BoxesMeet(lo, hi, view_lo_, view_hi_)) pieces_.push_back({piece, settings_.wall_height});
  }
}

std::vector<Eigen::Vector3f> IsnSensor::RawScan(std::span<const BoxObject> objects) {
  std::vector<Prism> prisms = pieces_;
  for (const BoxObject& b : objects) {
    const controller::ConvexPolygon base =
        controller::ConvexPolygon::Rectangle(b.pose, b.length, b.width);
    Eigen::Vector2d lo, hi;
    Bounds(base, &lo, &hi);
    if (b.height > 0.0 && BoxesMeet(lo, hi, view_lo_, view_hi_)) prisms.push_back({base, b.height});
  }
  const Eigen::Vector3d o = mount_.position;
  std::vector<Eigen::Vector3f> out;
  out.reserve(rays_.size());
  for (const Eigen::Vector3d& d : rays_) {
    double t = std::numeric_limits<double>::infinity();
    if (d.z() < 0.0 && o.z() > 0.0) t = o.z() / -d.z();  // the floor
    for (const Prism& p : prisms) CastPrism(o, d, p.base, p.height, &t);
    if (!(t <= mount_.range)) continue;
    if (settings_.range_noise > 0.0) t += settings_.range_noise * noise_(rng_);
    out.push_back((o + t * d).cast<float>());
  }
  return out;
}

map::PointCloud IsnSensor::Capture(double stamp, std::span<const BoxObject> objects) {
  const std::vector<Eigen::Vector3f> raw = RawScan(objects);
  map::PointCloud cloud;
  cloud.isn_id = mount_.id;
  cloud.stamp = stamp;
  cloud.origin = mount_.position;
  cloud.points = ReduceCloud(raw, band_min_, band_max_, settings_.voxel_size);
  return cloud;
}

}  // namespace wardfleet::sim
