#pragma once
// Internal to the job manager's three sources (job_manager.cpp: the robot lifecycle;
// section_traffic.cpp: the traffic rules, SectionTraffic; pairwise_deadlock.cpp: the deadlock
// resolution): the small helpers they share. Not installed.
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "wardfleet/controller/checks.hpp"
#include "wardfleet/fleet/job_manager.hpp"

namespace wardfleet::fleet::job_detail {

using controller::FormatFixed;

inline constexpr double kInf = std::numeric_limits<double>::infinity();

inline const Actor kSystem{ActorKind::kSystem, "wardfleet"};

inline double Distance(const controller::Pose2& a, const controller::Pose2& b) {
  return std::hypot(a.x - b.x, a.y - b.y);
}

// The pose `s` m along a route whose arc length at each pose is `arc`: linear in (x, y), the
// shortest rotation in heading, as the planner validated it.
inline controller::Pose2 PoseAlong(const std::vector<controller::Pose2>& route,
                                   const std::vector<double>& arc, double s) {
  if (s <= 0.0 || route.size() < 2) return route.front();
  for (std::size_t i = 0; i + 1 < route.size(); ++i) {
    if (s > arc[i + 1]) continue;
    const double len = arc[i + 1] - arc[i];
    const double t = len > 1e-9 ? (s - arc[i]) / len : 0.0;
    const controller::Pose2& a = route[i];
    const controller::Pose2& b = route[i + 1];
    return {a.x + t * (b.x - a.x), a.y + t * (b.y - a.y),
            controller::WrapAngle(a.heading + t * controller::WrapAngle(b.heading - a.heading))};
  }
  return route.back();
}

// The sections' names of passages, in order (an event's `sections`).
inline std::vector<std::string> SectionsOf(const std::vector<Passage>& passages) {
  std::vector<std::string> out;
  out.reserve(passages.size());
  for (const Passage& p : passages) out.push_back(p.section);
  return out;
}

// Rank of a robot already inside a section it asks for: ahead of every waiting robot.
inline constexpr double kInsideRank = -1e300;

// The area a robot waiting for `section` keeps out of (a corridor's polygon lengthened by
// `mouth_depth` at both ends along its axis; a door's or a junction's polygon as it is).
inline controller::ConvexPolygon KeepOutArea(const NarrowSection& section, double mouth_depth) {
  std::vector<controller::Vec2> v = section.polygon;
  if (!section.door && !section.junction) {
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (const controller::Vec2& p : v) {
      lo = std::min(lo, section.axis.dot(p));
      hi = std::max(hi, section.axis.dot(p));
    }
    for (controller::Vec2& p : v) {
      const double a = section.axis.dot(p);
      if (a < 0.5 * (lo + hi))
        p -= mouth_depth * section.axis;
      else
        p += mouth_depth * section.axis;
    }
  }
  return controller::ConvexPolygon::FromVertices(v);
}

// How far (m) `footprint` keeps from the nearest of `sweep`, at most `cap` (0 where they overlap).
inline double ClearanceTo(const controller::ConvexPolygon& footprint,
                          const std::vector<controller::ConvexPolygon>& sweep, double cap) {
  double c = cap;
  for (const controller::ConvexPolygon& o : sweep) {
    const controller::DistanceResult d = controller::Distance(footprint, o);
    c = std::min(c, d.overlap ? 0.0 : d.distance);
  }
  return c;
}

}  // namespace wardfleet::fleet::job_detail
