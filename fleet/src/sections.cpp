#include "wardfleet/fleet/sections.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <optional>
#include <utility>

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
bool TurnsInside(const NarrowSection& section, const Vec2& axis, const std::vector<Vec2>& points,
                 int first, int last) {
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
    if (std::abs(axis.dot(d)) < cos_max * d.norm()) return true;
  }
  return false;
}

// A rectangle as its corner `origin`, the unit vector `along` its longer side (length m) and the
// unit vector `across` it (width m), so that origin + along * length + across * width is the far
// corner.
struct Rectangle {
  Vec2 origin = Vec2::Zero();
  Vec2 along = Vec2::UnitX();
  Vec2 across = Vec2::UnitY();
  double length = 0.0;
  double width = 0.0;
};

std::optional<Rectangle> AsRectangle(const std::vector<Vec2>& polygon) {
  if (polygon.size() != 4) return std::nullopt;
  const Vec2 e0 = polygon[1] - polygon[0];
  const Vec2 e1 = polygon[2] - polygon[1];
  const Vec2 e2 = polygon[3] - polygon[2];
  // Adjacent edges perpendicular and opposite edges equal.
  if (std::abs(e0.dot(e1)) > 1e-6 * e0.norm() * e1.norm() || (e0 + e2).norm() > 1e-6 * e0.norm()) {
    return std::nullopt;
  }
  const bool first_long = e0.norm() >= e1.norm();
  Rectangle r;
  r.origin = first_long ? polygon[0] : polygon[1];
  const Vec2 along = first_long ? e0 : e1;
  const Vec2 across = first_long ? e1 : -e0;
  r.length = along.norm();
  r.width = across.norm();
  r.along = along / r.length;
  r.across = across / r.width;
  return r;
}

std::vector<Vec2> CounterClockwise(std::vector<Vec2> polygon) {
  const Vec2 e0 = polygon[1] - polygon[0];
  const Vec2 e1 = polygon[2] - polygon[1];
  if (e0.x() * e1.y() - e0.y() * e1.x() < 0.0) std::reverse(polygon.begin(), polygon.end());
  return polygon;
}

std::vector<Vec2> Polygon(const Rectangle& r) {
  const Vec2 a = r.along * r.length;
  const Vec2 c = r.across * r.width;
  return CounterClockwise({r.origin, r.origin + a, r.origin + a + c, r.origin + c});
}

// Whether at least 90 % of the rectangle (sampled every 0.25 m) lies in the zones.
bool CoveredBy(const std::vector<const map::Area*>& zones, const Rectangle& r) {
  if (zones.empty()) return false;
  const int n = std::max(1, static_cast<int>(std::ceil(r.length / 0.25)));
  const int m = std::max(1, static_cast<int>(std::ceil(r.width / 0.25)));
  int inside = 0;
  for (int i = 0; i < n; ++i) {
    for (int k = 0; k < m; ++k) {
      const Vec2 p =
          r.origin + r.along * (r.length * (i + 0.5) / n) + r.across * (r.width * (k + 0.5) / m);
      inside += std::any_of(zones.begin(), zones.end(), [&](const map::Area* z) {
        return map::PolygonContains(z->polygon, p);
      });
    }
  }
  return inside >= 0.9 * n * m;
}

// Where corridor b meets corridor a's length: b runs across a (their axes within about 6 degrees
// of perpendicular), its width lies along a's length within a's ends for at least half of it, and
// it reaches a's sides (overlapping a, or touching within 5 cm). The square is a's width by the
// part of b's width along a: where b crosses a, ends in a's side, or turns a corner at a's end.
std::optional<Rectangle> Meeting(const Rectangle& a, const Rectangle& b) {
  constexpr double kTouch = 0.05;
  if (std::abs(a.along.dot(b.along)) > 0.1) return std::nullopt;
  double s0 = kInf, s1 = -kInf, t0 = kInf, t1 = -kInf;
  const Vec2 bl = b.along * b.length, bc = b.across * b.width;
  for (const Vec2& p :
       std::vector<Vec2>{b.origin, b.origin + bl, b.origin + bc, b.origin + bl + bc}) {
    const Vec2 d = p - a.origin;
    s0 = std::min(s0, a.along.dot(d));
    s1 = std::max(s1, a.along.dot(d));
    t0 = std::min(t0, a.across.dot(d));
    t1 = std::max(t1, a.across.dot(d));
  }
  const double lo = std::max(s0, 0.0), hi = std::min(s1, a.length);
  if (hi - lo < 0.5 * b.width || t0 > a.width + kTouch || t1 < -kTouch) return std::nullopt;
  Rectangle r;
  r.origin = a.origin + a.along * lo;
  r.along = a.along;
  r.across = a.across;
  r.length = hi - lo;
  r.width = a.width;
  if (r.length < r.width) {  // along its longer side: a's width
    std::swap(r.along, r.across);
    std::swap(r.length, r.width);
  }
  return r;
}
}  // namespace

std::vector<NarrowSection> NarrowSections(const map::Facility& facility, const SectionSettings& s) {
  const double narrow = s.widest_pair + 3.0 * s.margin;
  const double lane = s.widest_pair + 3.0 * s.lane_margin;
  std::vector<const map::Area*> flagged;  // the hand's word: junction and one-lane zones
  for (const map::Area& zone : facility.zones) {
    if (zone.junction || zone.one_lane) flagged.push_back(&zone);
  }
  std::vector<NarrowSection> out;
  std::vector<std::pair<const map::Area*, Rectangle>> corridors;  // for derived junctions
  std::vector<const map::Area*> lanes;  // the corridors made sections here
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
    const std::optional<Rectangle> rect = AsRectangle(zone.polygon);
    if (!rect) continue;  // corridors are rectangles
    // A corridor: a zone that sets no rule of its own (a speed limit) besides being floor.
    const bool corridor = !zone.speed_limit.has_value();
    if (corridor) corridors.emplace_back(&zone, *rect);
    // Narrow: no two robots of the widest pair pass in it with the margins to anything (whatever
    // the zone is); a lane: a corridor where they would not pass with the passing margins, so the
    // passing rule (SectionReservations) must be asked. Where hand-flagged zones cover it, their
    // word stands (a 3 m corridor cut by hand into junctions and a one-lane stretch).
    const bool is_lane = zone.one_lane || rect->width < narrow || (corridor && rect->width < lane);
    if (!is_lane || (!zone.one_lane && CoveredBy(flagged, *rect))) continue;
    lanes.push_back(&zone);
    const Vec2 along = rect->along * rect->length;
    const Vec2 across = rect->across * rect->width;
    const int segments = s.segment_length > 0.0 && rect->length > 1.5 * s.segment_length
                             ? static_cast<int>(std::lround(rect->length / s.segment_length))
                             : 1;
    if (segments == 1) {
      NarrowSection n = Section(zone.name, zone.polygon, rect->along, rect->width);
      n.one_lane = zone.one_lane;
      out.push_back(std::move(n));
      continue;
    }
    for (int k = 0; k < segments; ++k) {
      const Vec2 a = rect->origin + along * (static_cast<double>(k) / segments);
      const Vec2 b = rect->origin + along * (static_cast<double>(k + 1) / segments);
      NarrowSection n =
          Section(zone.name + "/" + std::to_string(k + 1),
                  CounterClockwise({a, b, b + across, a + across}), rect->along, rect->width);
      n.corridor = zone.name;
      n.segment = k + 1;
      n.one_lane = zone.one_lane;
      out.push_back(std::move(n));
    }
  }
  // Junctions from the geometry: where two corridors meet (cross, or one ends in the other's side,
  // or they turn a corner), the square they share is a junction, unless the hand flagged it or a
  // lane covers it. A route that enters a lane's segment anywhere asks for it, and one that turns
  // or crosses inside has it to itself: the segment is the square's reservation already. (On the
  // built-in ward every corridor meeting is a lane's: its side corridor's T-junctions, derived too,
  // cost 10 of 600 jobs in session 21 and 23 long waits in session 24, for nothing.)
  if (s.derive_junctions) {
    std::vector<Rectangle> derived;
    for (std::size_t i = 0; i < corridors.size(); ++i) {
      for (std::size_t j = i + 1; j < corridors.size(); ++j) {
        const auto& [zone_a, a] = corridors[i];
        const auto& [zone_b, b] = corridors[j];
        std::optional<Rectangle> square = Meeting(a, b);
        if (!square) square = Meeting(b, a);
        if (!square || CoveredBy(flagged, *square) || CoveredBy(lanes, *square)) continue;
        const bool seen = std::any_of(derived.begin(), derived.end(), [&](const Rectangle& d) {
          return (d.origin - square->origin).norm() < 0.05 &&
                 std::abs(d.length - square->length) < 0.05 &&
                 std::abs(d.width - square->width) < 0.05;
        });
        if (seen) continue;
        derived.push_back(*square);
        // Straight through along the longer corridor is the way robots may follow each other.
        const Vec2 axis = a.length >= b.length ? a.along : b.along;
        const bool square_along = std::abs(square->along.dot(axis)) > 0.5;
        NarrowSection n = Section(zone_a->name + " x " + zone_b->name, Polygon(*square), axis,
                                  square_along ? square->width : square->length);
        n.junction = true;
        out.push_back(std::move(n));
      }
    }
  }
  for (const map::Door& door : facility.doors) {
    if (!door.open || door.width >= narrow) continue;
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

namespace {

/// Unit chords to points[entry] from the points 1 to 4 m before it along the path.
std::vector<Vec2> WayIn(const DensePath& dense, std::size_t entry) {
  std::vector<Vec2> out;
  std::size_t j = entry;
  for (const double back : {1.0, 2.0, 3.0, 4.0}) {
    while (j > 0 && dense.arc[entry] - dense.arc[j] < back) --j;
    const Vec2 chord = dense.points[entry] - dense.points[j];
    if (chord.norm() < 0.5) break;
    out.push_back(chord.normalized());
    if (dense.arc[entry] - dense.arc[j] < back) break;  // the route starts here
  }
  return out;
}

}  // namespace

bool SameWayIn(const Passage& a, const Passage& b) {
  const std::size_t n = std::min(a.way_in.size(), b.way_in.size());
  for (std::size_t i = 0; i < n; ++i) {
    if (a.way_in[i].dot(b.way_in[i]) < 0.5) return false;  // more than 60 degrees apart
  }
  return true;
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
    if (!section.door && p.direction != 0 &&
        TurnsInside(section, section.axis, points, first, last)) {
      p.direction = 0;
    }
    // Its own way straight through (a junction's rule: along either corridor of a crossing).
    const Vec2 chord =
        points[static_cast<std::size_t>(last)] - points[static_cast<std::size_t>(first)];
    if (chord.norm() > 1.0 && static_cast<std::size_t>(last) + 1 < points.size() &&
        !TurnsInside(section, chord.normalized(), points, first, last)) {
      p.through = chord.normalized();
    }
    // Nor one that ends inside: it stops there (at its goal, or at the approach it docks from),
    // and a robot let in behind it would stand behind it with no way on. In the end-to-end
    // crossing test a cart was granted the one-lane corridor behind a bed whose goal lay in it;
    // the bed, at its goal in the cart's way, could not get the segment back to make way.
    if (static_cast<std::size_t>(last) + 1 == points.size()) p.direction = 0;
    p.entry_s = arc[static_cast<std::size_t>(first)];
    p.exit_s = arc[static_cast<std::size_t>(last)];
    p.way_in = WayIn(dense, static_cast<std::size_t>(first));
    out.push_back(p);
  }
  // Ties (a junction entered with the corridor it lies in) in the order of the sections.
  std::stable_sort(out.begin(), out.end(),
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

namespace {
// Two ways through a junction count as one (or as opposite) within 20 degrees.
const double kStraightCos = std::cos(20.0 * std::numbers::pi / 180.0);

// m; the section's extent across the direction `way` (unit).
double WidthAcross(const NarrowSection& section, const Vec2& way) {
  const Vec2 normal(-way.y(), way.x());
  double lo = kInf, hi = -kInf;
  for (const Vec2& p : section.polygon) {
    lo = std::min(lo, normal.dot(p));
    hi = std::max(hi, normal.dot(p));
  }
  return hi - lo;
}
}  // namespace

const Passage* SectionReservations::ConflictAt(const Claim& a, const Claim& b) const {
  for (const Passage& pa : a.passages) {
    for (const Passage& pb : b.passages) {
      if (pa.section != pb.section) continue;
      const NarrowSection* section = Find(pa.section);
      // A junction: one robot at a time (they turn inside and cannot keep out of each other's
      // way), but for robots going straight through it the same way, which follow each other as
      // in a one-lane corridor.
      if (section != nullptr && section->junction) {
        // Straight through it: the same way (along either corridor of a crossing) follows;
        // opposite ways pass as in a corridor as wide as the junction is across their way, with
        // the passing margins (with the lane margins two beds shared a 3 m crossing head-on and
        // gridlocked in 3 of 24 orders of arrival; carts one at a time there took 2.09 times their
        // free run on average, sharing 1.97).
        const bool straight = !pa.through.isZero() && !pb.through.isZero();
        const double cos_way = straight ? pa.through.dot(pb.through) : 0.0;
        if (straight && cos_way > kStraightCos && SameWayIn(pa, pb)) continue;
        if (straight && cos_way < -kStraightCos &&
            a.width + b.width + 3.0 * s_.passing_margin <= WidthAcross(*section, pa.through)) {
          continue;
        }
        return &pa;
      }
      // Following: the same way through it, and the same way in (SameWayIn): two robots granted
      // the middle cross corridor from opposite ends of the one-lane main corridor met at its
      // mouth, each turning in across the other's way (ward, seed 14, either end leading).
      const bool follow =
          pa.direction != 0 && pa.direction == pb.direction && SameWayIn(pa, pb);
      if (!CanPass(section, a.width, b.width, false) && !follow) return &pa;
    }
  }
  return nullptr;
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

std::string SectionReservations::Occupant(const std::string& robot, const Claim& claim,
                                          std::string* at) const {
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
        if (!CanPass(Find(name), claim.width, width, occupancy.obstacle)) {
          if (at != nullptr) *at = name;
          return id;
        }
      }
    }
  }
  return {};
}

std::string SectionReservations::BlockedBy(const std::string& robot) const {
  return Blocking(robot).first;
}

std::string SectionReservations::BlockedAt(const std::string& robot) const {
  return Blocking(robot).second;
}

std::pair<std::string, std::string> SectionReservations::Blocking(const std::string& robot) const {
  auto it = claims_.find(robot);
  if (it == claims_.end() || it->second.granted) return {};
  std::string at;
  if (std::string o = Occupant(robot, it->second, &at); !o.empty()) return {o, at};
  for (const auto& [id, c] : claims_) {
    if (id == robot || !c.granted) continue;
    if (const Passage* p = ConflictAt(it->second, c)) return {id, p->section};
  }
  for (const auto& [id, c] : claims_) {
    if (id == robot || c.granted || c.rank >= it->second.rank) continue;
    if (const Passage* p = ConflictAt(it->second, c)) return {id, p->section};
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
