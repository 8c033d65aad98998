#include "wardfleet/controller/candidates.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "wardfleet/controller/apf.hpp"

namespace wardfleet::controller {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// Shifts closer together than this are the same candidate.
constexpr double kSameShift = 0.05;
// m; the farthest an obstacle or wall counts in a candidate's score.
constexpr double kScoreCutoff = 2.5;

ConvexPolygon FootprintAt(const VehicleGeometry& g, double x, double y, double heading) {
  return ConvexPolygon::Rectangle(Pose2{x, y, heading}, g.length, g.width);
}

}  // namespace

CandidateScorer::CandidateScorer(const VehicleGeometry& geometry, const MpcSettings& settings)
    : geometry_(geometry),
      settings_(settings),
      robot_radius_(0.5 * std::hypot(geometry.length, geometry.width)) {
  const std::size_t n = static_cast<std::size_t>(settings.horizon_steps + settings.lookahead_steps);
  for (auto& r : references_) r.reserve(n);
  tangent_.reserve(n);
  normal_.reserve(n);
  station_.reserve(n);
  forbidden_.reserve(64);
  extent_.reserve(64);
  work_.reserve(64);
  free_min_.reserve(64);
  free_pass_.reserve(64);
}

void CandidateScorer::Prepare(const State& state, std::span<const ReferencePoint> reference,
                              std::span<const Obstacle> obstacles, std::span<const Segment> walls,
                              bool predict, bool generate) {
  predict_ = predict;
  obstacles_ = obstacles;
  walls_ = walls;
  references_[0].assign(reference.begin(), reference.end());
  shifts_[0] = 0.0;
  count_ = 1;
  extent_.clear();
  for (const Obstacle& o : obstacles)
    extent_.push_back(o.shape.BoundingRadius() + o.shape.Centroid().norm());
  if (!generate || obstacles.empty()) return;

  // Path frame at every reference point: tangent from the neighbours (the heading where the
  // reference does not move), normal to its left, and the distance travelled along it.
  const int n = static_cast<int>(reference.size());
  tangent_.resize(n);
  normal_.resize(n);
  station_.resize(n);
  for (int j = 0; j < n; ++j) {
    const ReferencePoint& a = reference[std::max(j - 1, 0)];
    const ReferencePoint& b = reference[std::min(j + 1, n - 1)];
    Vec2 t(b.x - a.x, b.y - a.y);
    if (t.norm() < 1e-6) t = Vec2(std::cos(reference[j].heading), std::sin(reference[j].heading));
    tangent_[j] = t.normalized();
    normal_[j] = Vec2(-tangent_[j].y(), tangent_[j].x());
    station_[j] = j == 0 ? 0.0
                         : station_[j - 1] + std::hypot(reference[j].x - reference[j - 1].x,
                                                        reference[j].y - reference[j - 1].y);
  }

  // The first stretch [j0, j1] where the footprint on the reference is blocked.
  int j0 = -1, j1 = -1;
  for (int j = 0; j < n; ++j) {
    const ReferencePoint& r = reference[j];
    const ConvexPolygon footprint = FootprintAt(geometry_, r.x, r.y, r.heading);
    bool blocked = false;
    for (std::size_t k = 0; k < obstacles.size(); ++k) {
      const Obstacle& o = obstacles[k];
      const Pose2 pose = PredictPose(o, TimeAt(j));
      const double reach = robot_radius_ + extent_[k] + settings_.blocking_clearance;
      if (std::hypot(pose.x - r.x, pose.y - r.y) > reach) continue;
      if (Distance(footprint, o.shape.Transformed(pose)).distance < settings_.blocking_clearance) {
        blocked = true;
        break;
      }
    }
    if (blocked) {
      if (j0 < 0) j0 = j;
      j1 = j;
    } else if (j0 >= 0) {
      break;
    }
  }
  if (j0 < 0) return;

  // Lateral intervals that the footprint's centre may not enter beside the stretch: the footprint
  // is taken as its bounding box in the path frame (exact when it is aligned with the path).
  forbidden_.clear();
  const double window = settings_.pass_clearance;
  for (int j = j0; j <= j1; ++j) {
    const ReferencePoint& r = reference[j];
    const Vec2 origin(r.x, r.y), heading(std::cos(r.heading), std::sin(r.heading));
    const Vec2 across(-heading.y(), heading.x());
    const double hl = 0.5 * geometry_.length, hw = 0.5 * geometry_.width;
    const double half_lat =
        std::abs(hl * heading.dot(normal_[j])) + std::abs(hw * across.dot(normal_[j]));
    const double half_lon =
        std::abs(hl * heading.dot(tangent_[j])) + std::abs(hw * across.dot(tangent_[j]));
    for (const Obstacle& o : obstacles) {
      const ConvexPolygon shape = PredictShape(o, TimeAt(j));
      double lon_lo = kInf, lon_hi = -kInf, lat_lo = kInf, lat_hi = -kInf;
      for (const Vec2& v : shape.vertices()) {
        const Vec2 rel = v - origin;
        lon_lo = std::min(lon_lo, rel.dot(tangent_[j]));
        lon_hi = std::max(lon_hi, rel.dot(tangent_[j]));
        lat_lo = std::min(lat_lo, rel.dot(normal_[j]));
        lat_hi = std::max(lat_hi, rel.dot(normal_[j]));
      }
      if (lon_hi < -half_lon - window || lon_lo > half_lon + window) continue;
      if (lat_hi + half_lat < -kMaxShift - window || lat_lo - half_lat > kMaxShift + window)
        continue;
      forbidden_.emplace_back(lat_lo - half_lat, lat_hi + half_lat);
    }
    for (const Segment& w : walls) {
      // Clip the wall to the footprint's longitudinal window, then block everything beyond it.
      const Vec2 a = w.a - origin, b = w.b - origin;
      const double la = a.dot(tangent_[j]), lb = b.dot(tangent_[j]);
      const double lo = -half_lon - window, hi = half_lon + window;
      double t0 = 0.0, t1 = 1.0;
      if (std::abs(lb - la) < 1e-12) {
        if (la < lo || la > hi) continue;
      } else {
        double ta = (lo - la) / (lb - la), tb = (hi - la) / (lb - la);
        if (ta > tb) std::swap(ta, tb);
        t0 = std::max(t0, ta);
        t1 = std::min(t1, tb);
        if (t0 > t1) continue;
      }
      const double na = (a + t0 * (b - a)).dot(normal_[j]), nb = (a + t1 * (b - a)).dot(normal_[j]);
      const double wl = std::min(na, nb), wh = std::max(na, nb);
      if (wl > 0.0) {
        forbidden_.emplace_back(wl - half_lat, kInf);
      } else if (wh < 0.0) {
        forbidden_.emplace_back(-kInf, wh + half_lat);
      } else {
        forbidden_.emplace_back(-kInf, kInf);
      }
    }
  }
  FreeIntervals(settings_.min_gap_clearance, &free_min_);
  FreeIntervals(settings_.pass_clearance, &free_pass_);

  // The gap nearest the reference on each side; within it the point nearest the reference that
  // keeps pass_clearance, or the middle of the gap when it is narrower than that.
  auto pick = [&](int side) -> double {
    double best = kInf;
    for (const auto& [lo, hi] : free_pass_) {
      const double x = side > 0 ? std::max(lo, 0.0) : std::min(hi, 0.0);
      if (x >= lo && x <= hi && std::abs(x) < std::abs(best)) best = x;
    }
    if (std::isfinite(best)) return best;
    for (const auto& [lo, hi] : free_min_) {
      const double mid = 0.5 * (lo + hi);
      if ((side > 0 ? hi > 0.0 : lo < 0.0) && std::abs(mid) < std::abs(best)) best = mid;
    }
    return best;
  };
  const ReferencePoint& r0 = reference[0];
  const double lateral_now = (Vec2(state[kX], state[kY]) - Vec2(r0.x, r0.y)).dot(normal_[0]);
  for (int side : {+1, -1}) {
    const double shift = pick(side);
    if (!std::isfinite(shift) || std::abs(shift) < kSameShift || shift * side < 0.0) continue;
    bool duplicate = false;
    for (int c = 1; c < count_; ++c) duplicate |= std::abs(shifts_[c] - shift) < kSameShift;
    if (duplicate) continue;
    BuildShifted(count_, shift, lateral_now, j0, j1);
    ++count_;
  }
}

void CandidateScorer::FreeIntervals(double clearance, std::vector<std::pair<double, double>>* out) {
  std::vector<std::pair<double, double>>& merged = work_;
  merged.clear();
  for (const auto& [lo, hi] : forbidden_) merged.emplace_back(lo - clearance, hi + clearance);
  std::sort(merged.begin(), merged.end());
  out->clear();
  double cursor = -kMaxShift;
  for (const auto& [lo, hi] : merged) {
    if (lo > cursor) out->emplace_back(cursor, std::min(lo, kMaxShift));
    cursor = std::max(cursor, hi);
    if (cursor >= kMaxShift) break;
  }
  if (cursor < kMaxShift) out->emplace_back(cursor, kMaxShift);
  std::erase_if(*out, [](const auto& iv) { return !(iv.second > iv.first); });
}

void CandidateScorer::BuildShifted(int c, double shift, double lateral_now, int j0, int j1) {
  const std::vector<ReferencePoint>& base = references_[0];
  std::vector<ReferencePoint>& out = references_[c];
  out = base;
  shifts_[c] = shift;
  // Start from where the robot already is when that is on the passing side (it need not come back
  // to the reference first), ramp to the full shift before the stretch, ramp back after it.
  const double start = lateral_now * shift > 0.0
                           ? std::copysign(std::min(std::abs(lateral_now), std::abs(shift)), shift)
                           : 0.0;
  const double ramp = settings_.shift_ramp_length;
  const double s0 = station_[j0], s1 = station_[j1];
  const double ramp_in_start = std::max(s0 - ramp, 0.0);
  for (std::size_t j = 0; j < out.size(); ++j) {
    const double s = station_[j];
    double offset;
    if (s < ramp_in_start) {
      offset = start;
    } else if (s < s0) {
      offset = start + (shift - start) * (s - ramp_in_start) / std::max(s0 - ramp_in_start, 1e-9);
    } else if (s <= s1) {
      offset = shift;
    } else {
      offset = shift * std::max(0.0, 1.0 - (s - s1) / ramp);
    }
    out[j].x += offset * normal_[j].x();
    out[j].y += offset * normal_[j].y();
  }
}

double CandidateScorer::TrueApf(const ConvexPolygon& footprint, double t) const {
  const Vec2 centre = footprint.Centroid();
  // Scoring compares candidates whose costs differ by tens to thousands; terms beyond
  // kScoreCutoff (Eq. 15 below 0.12 at the defaults) do not change the ranking, and skipping them
  // halves the scoring's distance queries.
  const double cutoff = std::min(settings_.apf_cutoff_distance, kScoreCutoff);
  double value = 0.0;
  for (std::size_t k = 0; k < obstacles_.size(); ++k) {
    const Obstacle& o = obstacles_[k];
    const Pose2 pose = PredictPose(o, t);
    const double reach = robot_radius_ + extent_[k] + cutoff;
    if ((Vec2(pose.x, pose.y) - centre).squaredNorm() > reach * reach) continue;
    const DistanceResult d = Distance(footprint, o.shape.Transformed(pose));
    if (d.distance > cutoff) continue;
    value += ApfValue(d.distance, settings_.a_obs, settings_.b_obs, settings_.apf_min_distance);
    if (d.overlap) value += settings_.collision_penalty;
  }
  for (const Segment& w : walls_) {
    if (PointSegmentDistance(centre, w) > robot_radius_ + cutoff) continue;
    const DistanceResult d = Distance(footprint, w);
    if (d.distance > cutoff) continue;
    value += ApfValue(d.distance, settings_.a_boundary, settings_.b_boundary,
                      settings_.apf_min_distance);
    if (d.overlap) value += settings_.collision_penalty;
  }
  return value;
}

double CandidateScorer::Score(int c, std::span<const State> predicted,
                              const Eigen::VectorXd& z) const {
  const std::vector<ReferencePoint>& ref0 = references_[0];
  const std::vector<ReferencePoint>& refc = references_[c];
  const auto& q = settings_.q_diag;
  double score = 0.0;
  for (std::size_t i = 0; i < predicted.size(); ++i) {
    const State& x = predicted[i];
    const ReferencePoint& r = ref0[i];
    score += q[kX] * std::pow(x[kX] - r.x, 2) + q[kY] * std::pow(x[kY] - r.y, 2) +
             q[kTheta] * std::pow(WrapAngle(x[kTheta] - r.heading), 2) +
             q[kVf] * std::pow(x[kVf] - r.v_f, 2) + q[kVr] * std::pow(x[kVr] - r.v_r, 2);
    score += TrueApf(FootprintAt(geometry_, x[kX], x[kY], x[kTheta]), TimeAt(static_cast<int>(i)));
  }
  for (int j = 0; j < z.size(); ++j) {
    score += settings_.r_diag[j % kNumInputs] * z[j] * z[j];
  }
  for (std::size_t j = predicted.size(); j < refc.size(); ++j) {
    const ReferencePoint& p = refc[j];
    score += q[kX] * std::pow(p.x - ref0[j].x, 2) + q[kY] * std::pow(p.y - ref0[j].y, 2);
    score += TrueApf(FootprintAt(geometry_, p.x, p.y, p.heading), TimeAt(static_cast<int>(j)));
  }
  return score;
}

}  // namespace wardfleet::controller
