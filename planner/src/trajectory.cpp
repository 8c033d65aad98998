#include "wardfleet/planner/trajectory.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>

namespace wardfleet::planner {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

using controller::WrapAngle;

// Signed wheel speed for a wheel whose velocity is v (body frame): positive rolling forward, the
// steering angle then within [-pi/2, pi/2] as the drive allows (Eq. 24).
double WheelSpeed(const Vec2& v) { return v.x() < 0.0 ? -v.norm() : v.norm(); }

// Folds an angle into (-pi/2, pi/2]: a wheel steered at a rolls backward what it rolls forward
// at a + pi.
double FoldHalfTurn(double a) {
  a = std::remainder(a, std::numbers::pi);
  return a <= -0.5 * std::numbers::pi ? a + std::numbers::pi : a;
}

// The nodes of `p` (indices 1 .. n-2) where the direction the C.G. moves in, in the body frame
// (folded: ahead and back are one steering), changes by more than `angle` within `window` of
// footprint motion on either side: one node per such stretch, the one with the largest change
// from the step before it to the step after it. Only steps that are mostly translation count
// (in a turn in place the wheels' steering is controller::TurnInPlace's business, and where the
// robot turns while it drives the MPC steers).
std::vector<std::size_t> SteeringStops(const std::vector<Pose2>& p, double radius, double angle,
                                       double window) {
  std::vector<std::size_t> stops;
  const std::size_t n = p.size();
  if (angle <= 0.0 || n < 3) return stops;
  std::vector<double> du(n - 1);
  std::vector<std::array<double, 1>> steer(n - 1);
  for (std::size_t i = 0; i + 1 < n; ++i) {
    const double dx = p[i + 1].x - p[i].x, dy = p[i + 1].y - p[i].y;
    const double ds = std::hypot(dx, dy);
    const double turn = WrapAngle(p[i + 1].heading - p[i].heading);
    du[i] = ds + radius * std::abs(turn);
    const double c = std::cos(p[i].heading), s = std::sin(p[i].heading);
    steer[i][0] = ds > 1e-6 && ds >= 0.5 * du[i]
                      ? FoldHalfTurn(std::atan2(-s * dx + c * dy, c * dx + s * dy))
                      : std::numeric_limits<double>::quiet_NaN();
  }
  const auto change = [&](std::size_t a, std::size_t b) {  // steps a, b
    double most = 0.0;
    for (int w = 0; w < 1; ++w) {
      if (std::isnan(steer[a][w]) || std::isnan(steer[b][w])) continue;
      most = std::max(most, std::abs(FoldHalfTurn(steer[b][w] - steer[a][w])));
    }
    return most;
  };
  std::size_t best = 0;
  double best_step = -1.0;
  for (std::size_t node = 1; node + 1 < n; ++node) {
    // The steps before the node (node-1, node-2, ...) and after it (node, node+1, ...) within
    // the window.
    double most = 0.0, back = 0.0;
    for (std::size_t j = node; j-- > 0 && back <= window;) {
      back += du[j];
      double ahead = 0.0;
      for (std::size_t l = node; l + 1 < n && ahead <= window; ++l) {
        ahead += du[l];
        most = std::max(most, change(j, l));
      }
    }
    if (most > angle) {
      const double here = change(node - 1, node);
      if (here > best_step) {
        best_step = here;
        best = node;
      }
    } else if (best_step >= 0.0) {
      stops.push_back(best);
      best_step = -1.0;
    }
  }
  if (best_step >= 0.0) stops.push_back(best);
  return stops;
}

}  // namespace

void SpeedSettings::Validate() const {
  const auto positive = [](const char* name, double v) {
    if (!(v > 0.0) || !std::isfinite(v)) {
      throw std::invalid_argument(std::string("SpeedSettings.") + name +
                                  " must be positive and finite, got " + std::to_string(v));
    }
  };
  positive("cruise_speed", cruise_speed);
  positive("acceleration", acceleration);
  positive("lateral_acceleration", lateral_acceleration);
  positive("turn_rate", turn_rate);
  positive("door_speed", door_speed);
  positive("reverse_speed", reverse_speed);
  positive("sample_time", sample_time);
  if (!(steering_stop_angle >= 0.0 && steering_stop_angle <= 0.5 * std::numbers::pi)) {
    throw std::invalid_argument(
        "SpeedSettings.steering_stop_angle = " + std::to_string(steering_stop_angle) +
        " is out of range: expected [0, pi/2] rad");
  }
  if (!(steering_stop_window > 0.0 && steering_stop_window <= 5.0)) {
    throw std::invalid_argument(
        "SpeedSettings.steering_stop_window = " + std::to_string(steering_stop_window) +
        " is out of range: expected (0, 5] m");
  }
  if (!(steering_stop_dwell >= 0.0 && steering_stop_dwell <= 10.0)) {
    throw std::invalid_argument(
        "SpeedSettings.steering_stop_dwell = " + std::to_string(steering_stop_dwell) +
        " is out of range: expected [0, 10] s");
  }
  if (!(door_distance >= 0.0) || !std::isfinite(door_distance)) {
    throw std::invalid_argument("SpeedSettings.door_distance must be non-negative, got " +
                                std::to_string(door_distance));
  }
}

SpeedLimit FacilitySpeedLimit(const map::Facility& facility, const SpeedSettings& settings) {
  std::vector<Vec2> doors;
  for (const map::Door& door : facility.doors) {
    if (door.open) doors.push_back(door.position);
  }
  std::vector<std::pair<std::vector<Vec2>, double>> zones;
  for (const map::Area& zone : facility.zones) {
    if (zone.speed_limit) zones.emplace_back(zone.polygon, *zone.speed_limit);
  }
  return [doors, zones, door_speed = settings.door_speed,
          door_distance = settings.door_distance](const Vec2& p) {
    double limit = kInf;
    for (const Vec2& d : doors) {
      if ((p - d).norm() <= door_distance) limit = std::min(limit, door_speed);
    }
    for (const auto& [polygon, speed] : zones) {
      if (speed < limit && map::PolygonContains(polygon, p)) limit = speed;
    }
    return limit;
  };
}

// The route is walked in steps of footprint motion u (distance in the plane plus heading change
// times the circumradius, the metric the route was checked in), with the speed w = du/dt limited
// at each step by the limits in the plane, on the turn rate and in curves; then the classical
// forward-backward pass bounds the change of w by the acceleration, starting and ending at rest.
Trajectory TimeParameterise(const std::vector<Pose2>& poses,
                            const controller::VehicleGeometry& geometry,
                            const SpeedSettings& settings, const SpeedLimit& limit) {
  settings.Validate();
  Trajectory trajectory;
  trajectory.sample_time = settings.sample_time;
  if (poses.empty()) return trajectory;
  const double radius = 0.5 * std::hypot(geometry.length, geometry.width);
  std::vector<Pose2> p = Densify(poses, 0.05, radius);
  // Where the wheels must re-steer far, the reference rests: the pose repeated, the step between
  // the two copies taking steering_stop_dwell.
  std::vector<bool> dwell(p.size(), false);  // per step
  {
    const std::vector<std::size_t> stops =
        SteeringStops(p, radius, settings.steering_stop_angle, settings.steering_stop_window);
    std::vector<Pose2> with;
    std::vector<bool> flags;
    std::size_t next = 0;
    for (std::size_t i = 0; i < p.size(); ++i) {
      with.push_back(p[i]);
      flags.push_back(false);
      if (next < stops.size() && stops[next] == i) {
        ++next;
        with.push_back(p[i]);
        flags.back() = true;  // the step from this copy to the next
        flags.push_back(false);
      }
    }
    p = std::move(with);
    dwell = std::move(flags);
  }
  const std::size_t n = p.size();
  const auto at_rest = [](const Pose2& q) { return ReferencePoint{q.x, q.y, q.heading, 0.0, 0.0}; };
  if (n < 2) {
    trajectory.points.push_back(at_rest(p.front()));
    return trajectory;
  }

  // Per step i (p[i] -> p[i+1]).
  std::vector<double> du(n - 1), ds(n - 1), dtheta(n - 1), direction(n - 1), cap(n - 1);
  for (std::size_t i = 0; i + 1 < n; ++i) {
    ds[i] = std::hypot(p[i + 1].x - p[i].x, p[i + 1].y - p[i].y);
    dtheta[i] = WrapAngle(p[i + 1].heading - p[i].heading);
    du[i] = ds[i] + radius * std::abs(dtheta[i]);
    direction[i] = std::atan2(p[i + 1].y - p[i].y, p[i + 1].x - p[i].x);
  }
  // Curvature of the path in the plane over a 0.4 m stencil (the densified polyline's own corners
  // would read as infinite curvature).
  const auto curvature = [&](std::size_t i) {
    constexpr std::size_t kHalf = 4;
    const std::size_t lo = i >= kHalf ? i - kHalf : 0;
    const std::size_t hi = std::min(n - 1, i + kHalf);
    const Vec2 a(p[i].x - p[lo].x, p[i].y - p[lo].y);
    const Vec2 b(p[hi].x - p[i].x, p[hi].y - p[i].y);
    if (a.norm() < 1e-3 || b.norm() < 1e-3) return 0.0;
    const double turn = std::abs(WrapAngle(std::atan2(b.y(), b.x()) - std::atan2(a.y(), a.x())));
    return turn / (0.5 * (a.norm() + b.norm()));
  };
  for (std::size_t i = 0; i + 1 < n; ++i) {
    if (du[i] <= 1e-12) {
      cap[i] = kInf;
      continue;
    }
    double v_limit = settings.cruise_speed;
    const Vec2 mid(0.5 * (p[i].x + p[i + 1].x), 0.5 * (p[i].y + p[i + 1].y));
    if (limit) v_limit = std::min(v_limit, limit(mid));
    if (ds[i] > 1e-9 && std::cos(direction[i] - p[i].heading) < -0.05) {
      v_limit = std::min(v_limit, settings.reverse_speed);
    }
    const double kappa = curvature(i);
    if (kappa > 1e-9) v_limit = std::min(v_limit, std::sqrt(settings.lateral_acceleration / kappa));
    double w = kInf;
    if (ds[i] > 1e-12) w = std::min(w, v_limit * du[i] / ds[i]);
    if (std::abs(dtheta[i]) > 1e-12)
      w = std::min(w, settings.turn_rate * du[i] / std::abs(dtheta[i]));
    cap[i] = w;
  }
  std::vector<double> w(n, 0.0);
  for (std::size_t i = 1; i + 1 < n; ++i) w[i] = std::min(cap[i - 1], cap[i]);
  w.front() = 0.0;
  w.back() = 0.0;
  for (std::size_t i = 0; i + 1 < n; ++i) {
    if (dwell[i]) w[i] = w[i + 1] = 0.0;
  }
  for (std::size_t i = 1; i < n; ++i) {
    w[i] = std::min(w[i], std::sqrt(w[i - 1] * w[i - 1] + 2.0 * settings.acceleration * du[i - 1]));
  }
  for (std::size_t i = n - 1; i-- > 0;) {
    w[i] = std::min(w[i], std::sqrt(w[i + 1] * w[i + 1] + 2.0 * settings.acceleration * du[i]));
  }
  // Times of the samples: constant acceleration in u over each step. A step at rest at both ends
  // (between two steering stops, or a route of one short step that begins with one) accelerates
  // over its first half and brakes over its second: 2 sqrt(du / a), or slower under the step's
  // speed limit. As du / mean it took
  // du / 1e-6 s: a bed 3.5 cm beside its bay was given a reference 35 000 s long, and the
  // turn-in-place checks that scan it took most of a simulation's time.
  std::vector<double> t(n, 0.0);
  std::vector<bool> rest_to_rest(n - 1, false);
  for (std::size_t i = 0; i + 1 < n; ++i) {
    const double mean = 0.5 * (w[i] + w[i + 1]);
    rest_to_rest[i] = !dwell[i] && du[i] > 1e-12 && mean < 1e-9;
    t[i + 1] = t[i] + (dwell[i]          ? settings.steering_stop_dwell
                       : du[i] <= 1e-12  ? 0.0
                       : rest_to_rest[i] ? std::max(2.0 * std::sqrt(du[i] / settings.acceleration),
                                                    2.0 * du[i] / std::max(cap[i], 1e-6))
                                         : du[i] / mean);
  }

  const double ts = settings.sample_time;
  const int samples = static_cast<int>(std::floor(t.back() / ts)) + 1;
  trajectory.points.reserve(static_cast<std::size_t>(samples) + 1);
  std::size_t i = 0;
  for (int k = 0; k < samples; ++k) {
    const double tk = k * ts;
    while (i + 2 < n && t[i + 1] <= tk) ++i;
    const double span = t[i + 1] - t[i];
    const double tau = span > 1e-12 ? std::clamp((tk - t[i]) / span, 0.0, 1.0) : 1.0;
    double speed = w[i] + tau * (w[i + 1] - w[i]);  // du/dt
    // Position along the step under constant acceleration in u.
    const double travelled = (w[i] * tau * span + 0.5 * (w[i + 1] - w[i]) * tau * tau * span);
    double f = du[i] > 1e-12 ? std::clamp(travelled / du[i], 0.0, 1.0) : 1.0;
    if (rest_to_rest[i]) {
      // Accelerating over the first half, braking over the second (at most settings.acceleration,
      // the peak at most the step's speed limit).
      f = tau <= 0.5 ? 2.0 * tau * tau : 1.0 - 2.0 * (1.0 - tau) * (1.0 - tau);
      speed = 4.0 * du[i] / span * (tau <= 0.5 ? tau : 1.0 - tau);
    }
    ReferencePoint r;
    r.x = p[i].x + f * (p[i + 1].x - p[i].x);
    r.y = p[i].y + f * (p[i + 1].y - p[i].y);
    r.heading = WrapAngle(p[i].heading + f * dtheta[i]);
    if (du[i] > 1e-12) {
      const Vec2 v_world = speed / du[i] * Vec2(p[i + 1].x - p[i].x, p[i + 1].y - p[i].y);
      const double omega = speed / du[i] * dtheta[i];
      const double c = std::cos(r.heading), s = std::sin(r.heading);
      const Vec2 v_body(c * v_world.x() + s * v_world.y(), -s * v_world.x() + c * v_world.y());
      r.v_f = WheelSpeed(v_body + Vec2(0.0, omega * geometry.l_f));
      r.v_r = WheelSpeed(v_body - Vec2(0.0, omega * geometry.l_r));
    }
    trajectory.points.push_back(r);
  }
  trajectory.points.push_back(at_rest(p.back()));
  return trajectory;
}

// ------------------------------------------------------------------------------------------------

RouteFollower::RouteFollower(Trajectory trajectory, double turn_radius)
    : trajectory_(std::move(trajectory)), turn_radius_(turn_radius) {
  if (trajectory_.points.empty()) {
    throw std::invalid_argument("RouteFollower: the trajectory has no points");
  }
}

std::vector<ReferencePoint> RouteFollower::Window(const Pose2& robot, int steps) {
  const auto& pts = trajectory_.points;
  // Search ahead only, over what the robot could cover in a few seconds at most.
  const std::size_t horizon = std::min(pts.size(), progress_ + 60);
  double best = kInf;
  std::size_t best_index = progress_;
  for (std::size_t k = progress_; k < horizon; ++k) {
    const double dx = pts[k].x - robot.x, dy = pts[k].y - robot.y;
    const double dh = turn_radius_ * WrapAngle(pts[k].heading - robot.heading);
    const double d = dx * dx + dy * dy + dh * dh;
    if (d < best) {
      best = d;
      best_index = k;
    }
  }
  progress_ = best_index;
  std::vector<ReferencePoint> window(static_cast<std::size_t>(std::max(steps, 0)));
  for (int j = 0; j < steps; ++j) {
    const std::size_t k = progress_ + 1 + static_cast<std::size_t>(j);
    window[static_cast<std::size_t>(j)] = k < pts.size() ? pts[k] : pts.back();
  }
  return window;
}

bool RouteFollower::Finished(const Pose2& robot, double position_tolerance,
                             double heading_tolerance) const {
  const ReferencePoint& end = trajectory_.points.back();
  return progress_ + 1 >= trajectory_.points.size() &&
         std::hypot(end.x - robot.x, end.y - robot.y) <= position_tolerance &&
         std::abs(WrapAngle(end.heading - robot.heading)) <= heading_tolerance;
}

RouteFollower::Replan RouteFollower::NeedsReplan(const Pose2& robot, const RoutePlanner& planner,
                                                 const map::DistanceGrid& grid, double max_offset) {
  const ReferencePoint& here = trajectory_.points[progress_];
  if (std::hypot(here.x - robot.x, here.y - robot.y) > max_offset) return Replan::kStrayed;
  if (checked_ && grid.revision() == checked_revision_) return Replan::kNo;
  checked_ = true;
  checked_revision_ = grid.revision();
  std::vector<Pose2> rest;
  rest.reserve(trajectory_.points.size() - progress_);
  for (std::size_t k = progress_; k < trajectory_.points.size(); ++k) {
    const ReferencePoint& r = trajectory_.points[k];
    rest.push_back({r.x, r.y, r.heading});
  }
  // The part just around the robot is the controller's business (it may be dodging there).
  if (rest.size() > 5) rest.erase(rest.begin(), rest.begin() + 5);
  // Nor the start of the route while the robot is near it: a route that leaves a start inside
  // the margin (PlannerSettings::start_recovery, at most 0.4 m) keeps less than the margin there
  // from the start, which is no news.
  const ReferencePoint& first = trajectory_.points.front();
  std::size_t skip = 0;
  while (skip < rest.size() && std::hypot(rest[skip].x - first.x, rest[skip].y - first.y) <
                                   planner.settings().start_recovery + 0.05) {
    ++skip;
  }
  rest.erase(rest.begin(), rest.begin() + static_cast<std::ptrdiff_t>(skip));
  if (rest.empty()) return Replan::kNo;
  return planner.RouteClearance(rest) < planner.settings().margin ? Replan::kBlocked : Replan::kNo;
}

}  // namespace wardfleet::planner
