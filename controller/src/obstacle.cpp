#include "wardfleet/controller/obstacle.hpp"

#include <cmath>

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

Pose2 PredictPose(const Obstacle& o, double dt) {
  const double w = o.turn_rate;
  Vec2 displacement;
  if (std::abs(w * dt) < 1e-9) {
    displacement = o.velocity * dt;
  } else {
    // Integral of R(w t) v over [0, dt].
    const double s = std::sin(w * dt) / w, c = (1.0 - std::cos(w * dt)) / w;
    displacement =
        Vec2(s * o.velocity.x() - c * o.velocity.y(), c * o.velocity.x() + s * o.velocity.y());
  }
  return Pose2{o.pose.x + displacement.x(), o.pose.y + displacement.y(), o.pose.heading + w * dt};
}

Vec2 PredictVelocity(const Obstacle& o, double dt) {
  const double a = o.turn_rate * dt, c = std::cos(a), s = std::sin(a);
  return Vec2(c * o.velocity.x() - s * o.velocity.y(), s * o.velocity.x() + c * o.velocity.y());
}

ConvexPolygon PredictShape(const Obstacle& o, double dt) {
  return o.shape.Transformed(PredictPose(o, dt));
}

}  // namespace wardfleet::controller
