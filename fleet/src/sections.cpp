#include "wardfleet/fleet/sections.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace wardfleet::fleet {

using controller::Pose2;
using controller::Vec2;

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// A route densified to 0.25 m in the plane, with the arc length at each point.
struct DensePath {
  std::vector<Vec2> points;
  std::vector<double> arc;
};

DensePath Densified(const std::vector<Pose2>& route) {
  DensePath d;
  double s = 0.0;
  for (std::size_t i = 0; i < route.size(); ++i) {
    const Vec2 p(route[i].x, route[i].y);
    if (i == 0) {
      d.points.push_back(p);
      d.arc.push_back(0.0);
      continue;
    }
    const Vec2 q(route[i - 1].x, route[i - 1].y);
    const double len = (p - q).norm();
    const int steps = std::max(1, static_cast<int>(std::ceil(len / 0.25)));
    for (int k = 1; k <= steps; ++k) {
      d.points.push_back(q + (p - q) * (static_cast<double>(k) / steps));
      d.arc.push_back(s + len * k / steps);
    }
    s += len;
  }
  return d;
}

NarrowSection Section(std::string name, std::vector<Vec2> polygon, const Vec2& axis, double width) {
  NarrowSection n;
  n.name = std::move(name);
  n.polygon = std::move(polygon);
  n.axis = axis;
  n.width = width;
  return n;
}

// Whether the route between points first and last turns more than kTurnInside away from the
// section's axis while inside it (the way it moves, over 0.5 m steps).
bool TurnsInside(const NarrowSection& section, const std::vector<Vec2>& points, int first,
                 int last) {
  constexpr double kTurnInside = 0.6;  // rad, about 35 degrees
  const double cos_max = std::cos(kTurnInside);
  for (int i = first; i + 2 <= last; ++i) {
    const Vec2& a = points[static_cast<std::size_t>(i)];
    const Vec2& b = points[static_cast<std::size_t>(i + 2)];
    if (!map::PolygonContains(section.polygon, a) || !map::PolygonContains(section.polygon, b)) {
      continue;
    }
    const Vec2 d = b - a;
    if (d.norm() < 0.2) continue;  // a turn in place: no motion to judge by
    if (std::abs(section.axis.dot(d)) < cos_max * d.norm()) return true;
  }
  return false;
}

}  // namespace

std::vector<NarrowSection> NarrowSections(const map::Facility& facility, const SectionSettings& s) {
  const double passing = s.widest_pair + 3.0 * s.margin;
  std::vector<NarrowSection> out;
  for (const map::Area& zone : facility.zones) {
    if (zone.junction) {
      // Its axis along its longer extent (a direction through it means little where robots turn).
      double min_x = kInf, max_x = -kInf, min_y = kInf, max_y = -kInf;
      for (const Vec2& p : zone.polygon) {
        min_x = std::min(min_x, p.x());
        max_x = std::max(max_x, p.x());
        min_y = std::min(min_y, p.y());
        max_y = std::max(max_y, p.y());
      }
      const bool along_x = max_x - min_x >= max_y - min_y;
      NarrowSection n = Section(zone.name, zone.polygon, along_x ? Vec2::UnitX() : Vec2::UnitY(),
                                along_x ? max_y - min_y : max_x - min_x);
      n.junction = true;
      out.push_back(std::move(n));
      continue;
    }
    if (zone.polygon.size() != 4) continue;  // corridors are rectangles
    const Vec2 e0 = zone.polygon[1] - zone.polygon[0];
    const Vec2 e1 = zone.polygon[2] - zone.polygon[1];
    // A rectangle: adjacent edges perpendicular.
    if (std::abs(e0.dot(e1)) > 1e-6 * e0.norm() * e1.norm()) continue;
    const bool first_long = e0.norm() >= e1.norm();
    const double width = first_long ? e1.norm() : e0.norm();
    if (width >= passing && !zone.one_lane) continue;
    // The corner the rectangle starts at, its axis along the long side and across the short.
    const Vec2 origin = first_long ? zone.polygon[0] : zone.polygon[1];
    const Vec2 along = first_long ? e0 : e1;
    const Vec2 across = first_long ? e1 : -e0;
    const double length = along.norm();
    const int segments = s.segment_length > 0.0 && length > 1.5 * s.segment_length
                             ? static_cast<int>(std::lround(length / s.segment_length))
                             : 1;
    if (segments == 1) {
      NarrowSection n = Section(zone.name, zone.polygon, along.normalized(), width);
      n.one_lane = zone.one_lane;
      out.push_back(std::move(n));
      continue;
    }
    for (int k = 0; k < segments; ++k) {
      const Vec2 a = origin + along * (static_cast<double>(k) / segments);
      const Vec2 b = origin + along * (static_cast<double>(k + 1) / segments);
      std::vector<Vec2> polygon{a, b, b + across, a + across};
      if ((b - a).x() * across.y() - (b - a).y() * across.x() < 0.0) {
        std::reverse(polygon.begin(), polygon.end());  // counter-clockwise
      }
      NarrowSection n = Section(zone.name + "/" + std::to_string(k + 1), std::move(polygon),
                                along.normalized(), width);
      n.corridor = zone.name;
      n.segment = k + 1;
      n.one_lane = zone.one_lane;
      out.push_back(std::move(n));
    }
  }
  for (const map::Door& door : facility.doors) {
    if (!door.open || door.width >= passing) continue;
    const Vec2 along = facility.DoorAxis(door);
    const Vec2 normal(-along.y(), along.x());
    const Vec2 a = 0.5 * door.width * along;
    const Vec2 n = s.door_depth * normal;
    NarrowSection section = Section(door.name,
                                    {door.position - a - n, door.position + a - n,
                                     door.position + a + n, door.position - a + n},
                                    normal, door.width);
    section.door = true;
    section.center = door.position;
    out.push_back(std::move(section));
  }
  return out;
}

bool InAnySection(const std::vector<NarrowSection>& sections, const controller::Vec2& p) {
  return std::any_of(sections.begin(), sections.end(),
                     [&](const NarrowSection& n) { return map::PolygonContains(n.polygon, p); });
}

std::vector<Passage> Passages(const std::vector<NarrowSection>& sections,
                              const std::vector<Pose2>& route) {
  const DensePath dense = Densified(route);
  const std::vector<Vec2>& points = dense.points;
  const std::vector<double>& arc = dense.arc;
  std::vector<Passage> out;
  for (const NarrowSection& section : sections) {
    int first = -1;
    int last = -1;
    for (std::size_t i = 0; i < points.size(); ++i) {
      if (!map::PolygonContains(section.polygon, points[i])) continue;
      if (first < 0) first = static_cast<int>(i);
      last = static_cast<int>(i);
    }
    if (first < 0) continue;
    if (section.door) {
      // Through the opening: inside the section on both sides of the wall.
      bool before = false;
      bool after = false;
      for (int i = first; i <= last; ++i) {
        const controller::Vec2& q = points[static_cast<std::size_t>(i)];
        if (!map::PolygonContains(section.polygon, q)) continue;
        const double side = section.axis.dot(q - section.center);
        before = before || side < -0.3;
        after = after || side > 0.3;
      }
      if (!before || !after) continue;
    }
    const double along = section.axis.dot(points[static_cast<std::size_t>(last)] -
                                          points[static_cast<std::size_t>(first)]);
    Passage p;
    p.section = section.name;
    p.direction = along > 1.0 ? 1 : along < -1.0 ? -1 : 0;
    // A route that turns inside a corridor (out of a door into it, or from it into a door or a
    // crossing corridor) sweeps it across: no robot can follow it through there. A bed turning
    // into room_18 from the side corridor stood with a bed granted the corridor right behind it.
    // In a junction too: only a route straight through it (along its longer extent) has a
    // direction there that another may follow.
    if (!section.door && p.direction != 0 && TurnsInside(section, points, first, last)) {
      p.direction = 0;
    }
    // Nor one that ends inside: it stops there (at its goal, or at the approach it docks from),
    // and a robot let in behind it would stand behind it with no way on. In the end-to-end
    // crossing test a cart was granted the one-lane corridor behind a bed whose goal lay in it;
    // the bed, at its goal in the cart's way, could not get the segment back to make way.
    if (static_cast<std::size_t>(last) + 1 == points.size()) p.direction = 0;
    p.entry_s = arc[static_cast<std::size_t>(first)];
    p.exit_s = arc[static_cast<std::size_t>(last)];
    out.push_back(p);
  }
  std::sort(out.begin(), out.end(),
            [](const Passage& a, const Passage& b) { return a.entry_s < b.entry_s; });
  return out;
}

std::vector<SectionChain> Chains(const std::vector<NarrowSection>& sections,
                                 const std::vector<Pose2>& route,
                                 const std::vector<Passage>& passages, double length) {
  std::vector<SectionChain> out;
  if (passages.empty()) return out;
  const DensePath dense = Densified(route);
  const double reach = 0.5 * length + kSectionClearance;  // centre to a section, either way
  // Whether a robot could wait between `from` and `to` (m along the route) outside every section.
  auto room_to_wait = [&](double from, double to) {
    if (to - from < length + 2.0 * kSectionClearance) return false;
    for (std::size_t i = 0; i < dense.points.size(); ++i) {
      if (dense.arc[i] < from + reach || dense.arc[i] > to - reach) continue;
      if (!InAnySection(sections, dense.points[i])) return true;
    }
    return false;
  };
  for (const Passage& p : passages) {
    if (!out.empty() && !room_to_wait(out.back().exit_s, p.entry_s)) {
      SectionChain& c = out.back();
      c.passages.push_back(p);
      c.exit_s = std::max(c.exit_s, p.exit_s);
    } else {
      out.push_back({{p}, p.entry_s, p.exit_s});
    }
  }
  return out;
}

SectionReservations::SectionReservations(std::vector<NarrowSection> sections,
                                         SectionSettings settings)
    : sections_(std::move(sections)), s_(settings) {}

const NarrowSection* SectionReservations::Find(const std::string& name) const {
  for (const NarrowSection& s : sections_) {
    if (s.name == name) return &s;
  }
  return nullptr;
}

bool SectionReservations::CanPass(const NarrowSection* section, double a, double b,
                                  bool standing) const {
  if (section == nullptr) return false;
  // A standing obstacle is passed with the margins a robot keeps to anything that stands (the
  // MPC drives by it); robots meeting each other need the wider passing margins, and never meet
  // in a junction or a one-lane corridor.
  if (standing) return a + b + 3.0 * s_.margin <= section->width;
  return !section->junction && !section->one_lane &&
         a + b + 3.0 * s_.passing_margin <= section->width;
}

bool SectionReservations::Conflict(const Claim& a, const Claim& b) const {
  for (const Passage& pa : a.passages) {
    for (const Passage& pb : b.passages) {
      if (pa.section != pb.section) continue;
      const NarrowSection* section = Find(pa.section);
      // A junction: one robot at a time (they turn inside and cannot keep out of each other's
      // way), but for robots going straight through it the same way, which follow each other as
      // in a one-lane corridor.
      const bool follow = pa.direction != 0 && pa.direction == pb.direction;
      if (section != nullptr && section->junction && !follow) return true;
      if (!CanPass(section, a.width, b.width, false) && !follow) return true;
    }
  }
  return false;
}

bool SectionReservations::Request(const std::string& robot, double width, double rank,
                                  const std::vector<Passage>& passages) {
  claims_.erase(robot);
  if (passages.empty()) return true;
  Claim claim{width, rank, passages, false};
  claims_[robot] = claim;
  GrantWaiting();
  return Granted(robot);
}

bool SectionReservations::Granted(const std::string& robot) const {
  auto it = claims_.find(robot);
  return it == claims_.end() || it->second.granted;
}

std::vector<Passage> SectionReservations::Claimed(const std::string& robot) const {
  auto it = claims_.find(robot);
  return it == claims_.end() ? std::vector<Passage>{} : it->second.passages;
}

bool SectionReservations::Retain(const std::string& robot, const std::vector<Passage>& passages) {
  auto it = claims_.find(robot);
  if (it == claims_.end() || !it->second.granted || passages.empty()) return false;
  for (const Passage& p : passages) {
    const bool held = std::any_of(it->second.passages.begin(), it->second.passages.end(),
                                  [&](const Passage& h) { return h.section == p.section; });
    if (!held) return false;
  }
  Claim next = it->second;
  next.passages = passages;
  for (const auto& [id, c] : claims_) {
    if (id != robot && c.granted && Conflict(next, c)) return false;
  }
  it->second = std::move(next);
  return true;
}

void SectionReservations::Release(const std::string& robot, const std::string& section) {
  auto it = claims_.find(robot);
  if (it == claims_.end()) return;
  auto& p = it->second.passages;
  p.erase(
      std::remove_if(p.begin(), p.end(), [&](const Passage& x) { return x.section == section; }),
      p.end());
  if (p.empty()) claims_.erase(it);
}

void SectionReservations::ReleaseAll(const std::string& robot) { claims_.erase(robot); }

void SectionReservations::SetOccupied(const std::string& robot, double width,
                                      std::vector<std::string> sections, bool obstacle) {
  if (sections.empty()) {
    occupied_.erase(robot);
  } else {
    occupied_[robot] = {width, std::move(sections), obstacle};
  }
}

bool SectionReservations::GrantFirst(const std::string& robot) {
  auto it = claims_.find(robot);
  if (it == claims_.end()) return false;
  if (it->second.granted) return true;
  for (const auto& [id, c] : claims_) {
    if (id != robot && c.granted && Conflict(it->second, c)) return false;
  }
  it->second.granted = true;
  return true;
}

std::vector<std::string> SectionReservations::Occupied(const std::string& robot) const {
  auto it = occupied_.find(robot);
  return it == occupied_.end() ? std::vector<std::string>{} : it->second.sections;
}

std::string SectionReservations::Occupant(const std::string& robot, const Claim& claim) const {
  const std::vector<std::string> mine = Occupied(robot);
  for (const auto& [id, occupancy] : occupied_) {
    if (id == robot) continue;
    auto held = claims_.find(id);
    const double width = occupancy.width;
    for (const std::string& name : occupancy.sections) {
      // Both in it already: keeping either out is no longer possible; the ranks decide.
      if (std::find(mine.begin(), mine.end(), name) != mine.end()) continue;
      // Holding it, the occupant is a holder like any other (Conflict).
      if (held != claims_.end() && held->second.granted &&
          std::any_of(held->second.passages.begin(), held->second.passages.end(),
                      [&](const Passage& p) { return p.section == name; })) {
        continue;
      }
      for (const Passage& p : claim.passages) {
        if (p.section != name) continue;
        if (!CanPass(Find(name), claim.width, width, occupancy.obstacle)) return id;
      }
    }
  }
  return {};
}

std::string SectionReservations::BlockedBy(const std::string& robot) const {
  auto it = claims_.find(robot);
  if (it == claims_.end() || it->second.granted) return {};
  if (std::string o = Occupant(robot, it->second); !o.empty()) return o;
  for (const auto& [id, c] : claims_) {
    if (id != robot && c.granted && Conflict(it->second, c)) return id;
  }
  for (const auto& [id, c] : claims_) {
    if (id != robot && !c.granted && c.rank < it->second.rank && Conflict(it->second, c)) return id;
  }
  return {};
}

std::vector<std::string> SectionReservations::GrantWaiting() {
  std::vector<std::pair<double, std::string>> waiting;
  for (const auto& [id, c] : claims_) {
    if (!c.granted) waiting.emplace_back(c.rank, id);
  }
  std::sort(waiting.begin(), waiting.end());
  std::vector<std::string> granted;
  std::vector<const Claim*> ahead;  // better-ranked requests still waiting
  for (const auto& [rank, id] : waiting) {
    Claim& c = claims_.at(id);
    const std::string occupant = Occupant(id, c);
    bool free = occupant.empty();
    for (const auto& [other, o] : claims_) {
      if (other != id && o.granted && Conflict(c, o)) free = false;
    }
    for (const Claim* a : ahead) {
      if (Conflict(c, *a)) free = false;
    }
    if (free) {
      c.granted = true;
      granted.push_back(id);
      continue;
    }
    // Kept out by a robot standing in its way that waits to leave: that robot must not wait for it
    // in turn (a bed inside the lift lobby and a bed in the radiology link, both waiting for the
    // lobby, stood for an hour, each ahead of the other).
    auto occupant_claim = claims_.find(occupant);
    const bool occupant_waits = occupant_claim != claims_.end() && !occupant_claim->second.granted;
    if (!occupant_waits) ahead.push_back(&c);
  }
  return granted;
}

std::vector<std::string> SectionReservations::Holders(const std::string& section) const {
  std::vector<std::string> out;
  for (const auto& [id, c] : claims_) {
    if (!c.granted) continue;
    for (const Passage& p : c.passages) {
      if (p.section == section) out.push_back(id);
    }
  }
  return out;
}

}  // namespace wardfleet::fleet
