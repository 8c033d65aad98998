#include "wardfleet/controller/obstacle.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

#include "wardfleet/controller/types.hpp"

namespace wardfleet::controller {

Obstacle Obstacle::Box(int id, const Pose2& pose, double length, double width, const Vec2& velocity,
                       double turn_rate) {
  Obstacle o;
  o.id = id;
  o.shape = ConvexPolygon::Rectangle(Pose2{}, length, width);
  o.pose = pose;
  o.velocity = velocity;
  o.turn_rate = turn_rate;
  return o;
}

namespace {

Pose2 PredictCvtr(const Pose2& pose, const Vec2& velocity, double w, double dt) {
  Vec2 displacement;
  if (std::abs(w * dt) < 1e-9) {
    displacement = velocity * dt;
  } else {
    // Integral of R(w t) v over [0, dt].
    const double s = std::sin(w * dt) / w, c = (1.0 - std::cos(w * dt)) / w;
    displacement =
        Vec2(s * velocity.x() - c * velocity.y(), c * velocity.x() + s * velocity.y());
  }
  return Pose2{pose.x + displacement.x(), pose.y + displacement.y(), pose.heading + w * dt};
}

Vec2 RotateVelocity(const Vec2& velocity, double angle) {
  const double c = std::cos(angle), s = std::sin(angle);
  return Vec2(c * velocity.x() - s * velocity.y(), s * velocity.x() + c * velocity.y());
}

// Sample i of the path, with sample 0 the obstacle's pose now.
const Pose2& PathPose(const Obstacle& o, std::size_t i) { return i == 0 ? o.pose : o.path[i - 1]; }

// The velocity and turn rate over the path's interval [i, i + 1].
std::pair<Vec2, double> PathRates(const Obstacle& o, std::size_t i) {
  const Pose2& a = PathPose(o, i);
  const Pose2& b = PathPose(o, i + 1);
  return {Vec2(b.x - a.x, b.y - a.y) / o.path_dt, WrapAngle(b.heading - a.heading) / o.path_dt};
}

}  // namespace

Pose2 PredictPose(const Obstacle& o, double dt) {
  if (o.path.empty() || !(o.path_dt > 0.0)) return PredictCvtr(o.pose, o.velocity, o.turn_rate, dt);
  const double u = std::max(dt, 0.0) / o.path_dt;
  const std::size_t n = o.path.size();  // intervals
  if (u >= static_cast<double>(n)) {
    const auto [v, w] = PathRates(o, n - 1);
    return PredictCvtr(o.path.back(), v, w, dt - n * o.path_dt);
  }
  const std::size_t i = static_cast<std::size_t>(u);
  const double f = u - static_cast<double>(i);
  const Pose2& a = PathPose(o, i);
  const Pose2& b = PathPose(o, i + 1);
  return Pose2{a.x + f * (b.x - a.x), a.y + f * (b.y - a.y),
               a.heading + f * WrapAngle(b.heading - a.heading)};
}

Vec2 PredictVelocity(const Obstacle& o, double dt) {
  if (o.path.empty() || !(o.path_dt > 0.0)) return RotateVelocity(o.velocity, o.turn_rate * dt);
  const double u = std::max(dt, 0.0) / o.path_dt;
  const std::size_t n = o.path.size();
  if (u >= static_cast<double>(n)) {
    const auto [v, w] = PathRates(o, n - 1);
    return RotateVelocity(v, w * (dt - n * o.path_dt));
  }
  return PathRates(o, static_cast<std::size_t>(u)).first;
}

ConvexPolygon PredictShape(const Obstacle& o, double dt) {
  return o.shape.Transformed(PredictPose(o, dt));
}

}  // namespace wardfleet::controller
