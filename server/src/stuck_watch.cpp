#include "wardfleet/server/stuck_watch.hpp"

#include <array>
#include <cmath>
#include <stdexcept>

#include "wardfleet/controller/checks.hpp"
#include "wardfleet/controller/types.hpp"

namespace wardfleet::server {

using controller::Require;
namespace {

double Distance(const Pose2& a, const Pose2& b) { return std::hypot(a.x - b.x, a.y - b.y); }

}  // namespace

void StuckWatchSettings::Validate() const {
  constexpr const char* kOwner = "StuckWatchSettings";
  Require(stuck_time > 0 && std::isfinite(stuck_time), kOwner, "stuck_time", stuck_time,
          "expected > 0 s");
  Require(stuck_distance > 0 && std::isfinite(stuck_distance), kOwner, "stuck_distance",
          stuck_distance, "expected > 0 m");
  Require(stuck_turn > 0 && std::isfinite(stuck_turn), kOwner, "stuck_turn", stuck_turn,
          "expected > 0 rad");
  Require(range >= 0 && std::isfinite(range), kOwner, "range", range, "expected >= 0 m");
  Require(make_way_distance > 0 && make_way_distance <= 10, kOwner, "make_way_distance",
          make_way_distance, "expected (0, 10] m");
  Require(robot_clearance >= 0 && std::isfinite(robot_clearance), kOwner, "robot_clearance",
          robot_clearance, "expected >= 0 m");
  Require(other_moved >= 0 && std::isfinite(other_moved), kOwner, "other_moved", other_moved,
          "expected >= 0 m");
  Require(make_way_wait > 0 && std::isfinite(make_way_wait), kOwner, "make_way_wait", make_way_wait,
          "expected > 0 s");
}

const char* ToString(StuckAction::Kind kind) {
  switch (kind) {
    case StuckAction::Kind::kReplan:
      return "replan";
    case StuckAction::Kind::kMakeWay:
      return "make_way";
    case StuckAction::Kind::kResume:
      return "resume";
  }
  return "?";
}

StuckWatch::StuckWatch(StuckWatchSettings settings) : s_(settings) { s_.Validate(); }

int StuckWatch::times_stuck(const std::string& id) const {
  const auto it = progress_.find(id);
  return it == progress_.end() ? 0 : it->second.stuck;
}

void StuckWatch::Forget(const std::string& id) {
  way_.erase(id);
  if (auto it = progress_.find(id); it != progress_.end()) it->second.since = -1.0;
}

std::optional<Pose2> StuckWatch::MakeWayMove(const WatchedRobot& r, const WatchedRobot& other,
                                             std::span<const WatchedRobot> robots,
                                             const AreaClear& clear) const {
  const controller::Vec2 axis(std::cos(r.pose.heading), std::sin(r.pose.heading));
  const controller::Vec2 away(r.pose.x - other.pose.x, r.pose.y - other.pose.y);
  const double sign = axis.dot(away) >= 0.0 ? 1.0 : -1.0;
  for (const double f : {1.0, 0.75, 0.5}) {
    const double d = f * s_.make_way_distance;
    const Pose2 to{r.pose.x + sign * d * axis.x(), r.pose.y + sign * d * axis.y(), r.pose.heading};
    // The footprint swept from here to there.
    const Pose2 middle{0.5 * (r.pose.x + to.x), 0.5 * (r.pose.y + to.y), r.pose.heading};
    const controller::ConvexPolygon swept =
        controller::ConvexPolygon::Rectangle(middle, r.length + d, r.width);
    bool ok = clear(middle, r.length + d, r.width);
    for (const WatchedRobot& o : robots) {
      if (!ok) break;
      if (o.id == r.id) continue;
      ok = controller::Distance(swept,
                                controller::ConvexPolygon::Rectangle(o.pose, o.length, o.width))
               .distance >= s_.robot_clearance;
    }
    if (ok) return to;
  }
  return std::nullopt;
}

std::vector<StuckAction> StuckWatch::Update(double t, std::span<const WatchedRobot> robots,
                                            const AreaClear& clear) {
  std::vector<StuckAction> actions;
  const auto find = [&](const std::string& id) -> const WatchedRobot* {
    for (const WatchedRobot& r : robots) {
      if (r.id == id) return &r;
    }
    return nullptr;
  };
  for (const WatchedRobot& r : robots) {
    auto way = way_.find(r.id);
    if (way != way_.end()) {
      // Until the other has moved on (or time is up): then its own goal again, from there.
      const WatchedRobot* o = find(way->second.other);
      const bool moved_on =
          o == nullptr || Distance(o->pose, way->second.other_pose) > s_.other_moved;
      if ((r.arrived && moved_on) || t >= way->second.until) {
        actions.push_back({StuckAction::Kind::kResume, r.id, "", way->second.other, {}});
        way_.erase(way);
        progress_[r.id].pose = r.pose;
        progress_[r.id].since = t;
      }
      continue;
    }
    Progress& p = progress_[r.id];
    // One that another makes way for has its turn now (its clock starts again).
    bool made_way_for = false;
    for (const auto& [id, w] : way_) made_way_for = made_way_for || w.other == r.id;
    if (made_way_for || !r.on_its_way || p.since < 0.0 ||
        Distance(r.pose, p.pose) > s_.stuck_distance ||
        std::abs(controller::WrapAngle(r.pose.heading - p.pose.heading)) > s_.stuck_turn) {
      p.pose = r.pose;
      p.since = t;
      continue;
    }
    if (t - p.since < s_.stuck_time) continue;
    p.pose = r.pose;
    p.since = t;
    ++p.stuck;
    // What does it wait for? The nearest other robot within range.
    const WatchedRobot* other = nullptr;
    double nearest = s_.range;
    for (const WatchedRobot& o : robots) {
      if (o.id == r.id) continue;
      const double d = Distance(o.pose, r.pose);
      if (d < nearest) {
        nearest = d;
        other = &o;
      }
    }
    if (other == nullptr) {
      actions.push_back({StuckAction::Kind::kReplan, r.id, r.id, "", {}});
      continue;
    }
    // One of the two makes way: the cart for a bed, else the later id (the coordinator's right of
    // way lets the bed, then the smaller id, go first); the other one if that one cannot.
    const bool r_first =
        r.kind != other->kind ? r.kind == fleet::RobotKind::kCart : r.id > other->id;
    const std::array<const WatchedRobot*, 2> order =
        r_first ? std::array<const WatchedRobot*, 2>{&r, other}
                : std::array<const WatchedRobot*, 2>{other, &r};
    bool sent = false;
    for (const WatchedRobot* y : order) {
      if (!y->movable || making_way(y->id)) continue;
      const WatchedRobot& from = y == &r ? *other : r;
      if (const std::optional<Pose2> to = MakeWayMove(*y, from, robots, clear)) {
        actions.push_back({StuckAction::Kind::kMakeWay, y->id, r.id, from.id, *to});
        way_[y->id] = MakingWay{from.id, from.pose, t + s_.make_way_wait};
        sent = true;
        break;
      }
    }
    if (!sent) actions.push_back({StuckAction::Kind::kReplan, r.id, r.id, other->id, {}});
  }
  return actions;
}

}  // namespace wardfleet::server
