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

bool InsideAny(const std::vector<NarrowSection>& sections, const Vec2& p) {
  for (const NarrowSection& n : sections) {
    if (map::PolygonContains(n.polygon, p)) return true;
  }
  return false;
}

}  // namespace

std::vector<NarrowSection> NarrowSections(const map::Facility& facility,
                                          const SectionSettings& s) {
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
      NarrowSection n{zone.name, zone.polygon, along_x ? Vec2::UnitX() : Vec2::UnitY(),
                      along_x ? max_y - min_y : max_x - min_x};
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
    if (width >= passing) continue;
    out.push_back({zone.name, zone.polygon, (first_long ? e0 : e1).normalized(), width});
  }
  for (const map::Door& door : facility.doors) {
    if (!door.open || door.width >= passing) continue;
    const Vec2 along = facility.DoorAxis(door);
    const Vec2 normal(-along.y(), along.x());
    const Vec2 a = 0.5 * door.width * along;
    const Vec2 n = s.door_depth * normal;
    out.push_back({door.name,
                   {door.position - a - n, door.position + a - n, door.position + a + n,
                    door.position - a + n},
                   normal,
                   door.width,
                   true,
                   door.position});
  }
  return out;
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
      if (!InsideAny(sections, dense.points[i])) return true;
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

bool SectionReservations::Conflict(const Claim& a, const Claim& b) const {
  for (const Passage& pa : a.passages) {
    for (const Passage& pb : b.passages) {
      if (pa.section != pb.section) continue;
      const NarrowSection* section = Find(pa.section);
      const double width = section != nullptr ? section->width : 0.0;
      // A junction: one robot at a time (they turn inside and cannot keep out of each other's way).
      if (section != nullptr && section->junction) return true;
      const bool pass = a.width + b.width + 3.0 * s_.passing_margin <= width;
      const bool follow = pa.direction != 0 && pa.direction == pb.direction;
      if (!pass && !follow) return true;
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
  p.erase(std::remove_if(p.begin(), p.end(),
                         [&](const Passage& x) { return x.section == section; }),
          p.end());
  if (p.empty()) claims_.erase(it);
}

void SectionReservations::ReleaseAll(const std::string& robot) { claims_.erase(robot); }

std::string SectionReservations::BlockedBy(const std::string& robot) const {
  auto it = claims_.find(robot);
  if (it == claims_.end() || it->second.granted) return {};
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
    bool free = true;
    for (const auto& [other, o] : claims_) {
      if (other != id && o.granted && Conflict(c, o)) free = false;
    }
    for (const Claim* a : ahead) {
      if (Conflict(c, *a)) free = false;
    }
    if (free) {
      c.granted = true;
      granted.push_back(id);
    } else {
      ahead.push_back(&c);
    }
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
