#include "wardfleet/sim/people.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "wardfleet/map/grid.hpp"

namespace wardfleet::sim {

namespace {

using controller::Vec2;

constexpr double kResolution = 0.05;  // m, the grid the clearances are read from
constexpr double kDoorOffset = 1.0;   // m, waypoints either side of a door
constexpr double kMinSpacing = 0.5;   // m, waypoints closer than this are one

map::DistanceGrid SolidGrid(const map::Facility& facility, double max_distance) {
  Vec2 lo = Vec2::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  for (const Vec2& p : facility.outline) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  lo -= Vec2::Constant(1.0);
  hi += Vec2::Constant(1.0);
  const Vec2 size = (hi - lo) / kResolution;
  map::DistanceGrid grid(lo, kResolution, static_cast<int>(std::ceil(size.x())),
                         static_cast<int>(std::ceil(size.y())), max_distance);
  for (const controller::ConvexPolygon& piece : facility.SolidPieces()) grid.AddStatic(piece);
  grid.Update();
  return grid;
}

bool InAnyRoom(const map::Facility& facility, const Vec2& p) {
  return std::any_of(facility.rooms.begin(), facility.rooms.end(),
                     [&](const map::Area& room) { return map::PolygonContains(room.polygon, p); });
}

}  // namespace

Walkways::Walkways(const map::Facility& facility, double clearance) {
  if (!(clearance > 0.0 && clearance <= 2.0)) {
    throw std::invalid_argument("Walkways: clearance " + std::to_string(clearance) +
                                " is outside (0, 2]");
  }
  const map::DistanceGrid grid = SolidGrid(facility, 2.0);
  const auto usable = [&](const Vec2& p) {
    return map::PolygonContains(facility.outline, p) && !InAnyRoom(facility, p) &&
           grid.Distance(p) >= clearance;
  };
  std::vector<Vec2> candidates;
  for (const map::Place& place : facility.places) {
    if (place.room.empty()) candidates.emplace_back(place.pose.x, place.pose.y);
  }
  for (const map::Door& door : facility.doors) {
    if (!door.open) continue;
    const Vec2 axis = facility.DoorAxis(door);
    const Vec2 normal(-axis.y(), axis.x());
    candidates.push_back(door.position + kDoorOffset * normal);
    candidates.push_back(door.position - kDoorOffset * normal);
  }
  for (const Vec2& c : candidates) {
    if (!usable(c)) continue;
    const bool near_one = std::any_of(points_.begin(), points_.end(),
                                      [&](const Vec2& p) { return (p - c).norm() < kMinSpacing; });
    if (!near_one) points_.push_back(c);
  }
  links_.resize(points_.size());
  for (std::size_t i = 0; i < points_.size(); ++i) {
    for (std::size_t j = i + 1; j < points_.size(); ++j) {
      const Vec2 d = points_[j] - points_[i];
      const int samples = static_cast<int>(std::ceil(d.norm() / 0.05));
      bool clear = true;
      for (int k = 1; k < samples && clear; ++k)
        clear = usable(points_[i] + d * (k / double(samples)));
      if (!clear) continue;
      links_[i].push_back(static_cast<int>(j));
      links_[j].push_back(static_cast<int>(i));
    }
  }
  for (std::size_t i = 0; i < points_.size(); ++i) {
    if (!links_[i].empty()) connected_.push_back(static_cast<int>(i));
  }
}

Person::Person(const Walkways& walkways, std::uint64_t seed, double min_speed, double max_speed)
    : walkways_(&walkways), rng_(seed), min_speed_(min_speed), max_speed_(max_speed) {
  if (walkways.connected().empty()) {
    throw std::invalid_argument("Person: the facility has no corridor leg to walk");
  }
  if (!(min_speed > 0.0 && min_speed <= max_speed && std::isfinite(max_speed))) {
    throw std::invalid_argument("Person: speeds [" + std::to_string(min_speed) + ", " +
                                std::to_string(max_speed) + "] are not 0 < min <= max");
  }
  const auto connected = walkways.connected();
  std::uniform_int_distribution<std::size_t> pick(0, connected.size() - 1);
  to_ = connected[pick(rng_)];
  position_ = walkways.waypoints()[static_cast<std::size_t>(to_)];
  NextLeg();
}

void Person::NextLeg() {
  const auto options = walkways_->neighbours(to_);
  std::vector<int> choices;
  for (int n : options) {
    if (n != from_ || options.size() == 1) choices.push_back(n);
  }
  std::uniform_int_distribution<std::size_t> pick(0, choices.size() - 1);
  from_ = to_;
  to_ = choices[pick(rng_)];
  speed_ = std::uniform_real_distribution<double>(min_speed_, max_speed_)(rng_);
  const Vec2 d = walkways_->waypoints()[static_cast<std::size_t>(to_)] - position_;
  heading_ = std::atan2(d.y(), d.x());
}

bool Person::WouldWalkInto(std::span<const controller::ConvexPolygon> outlines, double look_ahead,
                           double clearance) const {
  const Vec2 ahead = position_ + look_ahead * Vec2(std::cos(heading_), std::sin(heading_));
  const controller::ConvexPolygon square = controller::ConvexPolygon::Rectangle(
      controller::Pose2{ahead.x(), ahead.y(), heading_}, kSize, kSize);
  for (const controller::ConvexPolygon& o : outlines) {
    if (controller::Distance(square, o).distance <= clearance) return true;
  }
  return false;
}

bool Person::WalkOn(double dt, std::span<const controller::ConvexPolygon> robots,
                    double max_wait) {
  if (!WouldWalkInto(robots)) {
    waited_ = 0.0;
    Advance(dt);
    return false;
  }
  if (waited_ < max_wait - 1e-9) {
    waited_ += dt;
    return true;
  }
  // Waited long enough: back the way it came (to the waypoint it last left).
  waited_ = 0.0;
  std::swap(from_, to_);
  const Vec2 d = walkways_->waypoints()[static_cast<std::size_t>(to_)] - position_;
  if (d.norm() > 1e-9) heading_ = std::atan2(d.y(), d.x());
  ++turned_back_;
  return true;
}

void Person::Advance(double dt) {
  double left = speed_ * dt;
  for (int legs = 0; left > 0.0 && legs < 100; ++legs) {
    const Vec2 target = walkways_->waypoints()[static_cast<std::size_t>(to_)];
    const Vec2 d = target - position_;
    const double remaining = d.norm();
    if (remaining > left) {
      position_ += d * (left / remaining);
      return;
    }
    position_ = target;
    left -= remaining;
    NextLeg();
  }
}

}  // namespace wardfleet::sim
