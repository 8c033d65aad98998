#include "wardfleet/map/facility.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "wardfleet/controller/checks.hpp"
#include "wardfleet/map/yaml_reader.hpp"

// The format is docs/facility-format.md; keep the two in step. Like the scenario reader, the parser
// is strict: facility files are written by hand, and a typo that falls back to a default (a wall
// that is not there, a door that is not cut) makes robots drive into things.

namespace wardfleet::map {

namespace detail {
extern const std::string_view kDefaultWardYaml;  // generated from facilities/default_ward.yaml
}  // namespace detail

namespace {

using controller::FormatNumber;
using yaml::FmtPoint;
using yaml::Item;
using yaml::LineOf;
using yaml::MapReader;

constexpr double kDegToRad = std::numbers::pi / 180.0;
// Geometric tolerance (m): coordinates are written to the centimetre; this absorbs rounding only.
constexpr double kEps = 1e-9;
// m; the farthest a place's approach pose may lie from it (a straight move of a few metres).
constexpr double kMaxApproach = 6.0;

double Cross(const Vec2& a, const Vec2& b) { return a.x() * b.y() - a.y() * b.x(); }

double SignedArea(const std::vector<Vec2>& poly) {
  double a = 0.0;
  for (std::size_t i = 0; i < poly.size(); ++i) {
    a += Cross(poly[i], poly[(i + 1) % poly.size()]);
  }
  return 0.5 * a;
}

double BoundaryDistance(const std::vector<Vec2>& poly, const Vec2& p) {
  double d = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < poly.size(); ++i) {
    d = std::min(
        d, controller::PointSegmentDistance(p, Segment{poly[i], poly[(i + 1) % poly.size()]}));
  }
  return d;
}

// Inside or within `tolerance` of the boundary.
bool InsideOrNear(const std::vector<Vec2>& poly, const Vec2& p, double tolerance) {
  return PolygonContains(poly, p) || BoundaryDistance(poly, p) <= tolerance;
}

int Orientation(const Vec2& a, const Vec2& b, const Vec2& c) {
  const double v = Cross(b - a, c - a);
  const double scale = std::max({1.0, (b - a).squaredNorm(), (c - a).squaredNorm()});
  if (std::abs(v) <= 1e-12 * scale) return 0;
  return v > 0.0 ? 1 : -1;
}

bool OnSegment(const Vec2& a, const Vec2& b, const Vec2& p) {
  return std::min(a.x(), b.x()) - kEps <= p.x() && p.x() <= std::max(a.x(), b.x()) + kEps &&
         std::min(a.y(), b.y()) - kEps <= p.y() && p.y() <= std::max(a.y(), b.y()) + kEps;
}

// Closed segments intersect (touching counts).
bool SegmentsIntersect(const Vec2& p1, const Vec2& p2, const Vec2& q1, const Vec2& q2) {
  const int o1 = Orientation(p1, p2, q1);
  const int o2 = Orientation(p1, p2, q2);
  const int o3 = Orientation(q1, q2, p1);
  const int o4 = Orientation(q1, q2, p2);
  if (o1 != o2 && o3 != o4 && o1 * o2 <= 0 && o3 * o4 <= 0) {
    if (o1 != 0 || o2 != 0) return true;
  }
  if (o1 == 0 && OnSegment(p1, p2, q1)) return true;
  if (o2 == 0 && OnSegment(p1, p2, q2)) return true;
  if (o3 == 0 && OnSegment(q1, q2, p1)) return true;
  if (o4 == 0 && OnSegment(q1, q2, p2)) return true;
  return false;
}

std::vector<Vec2> WithoutCollinear(std::vector<Vec2> poly) {
  bool changed = true;
  while (changed && poly.size() > 3) {
    changed = false;
    for (std::size_t i = 0; i < poly.size(); ++i) {
      const Vec2& prev = poly[(i + poly.size() - 1) % poly.size()];
      const Vec2& next = poly[(i + 1) % poly.size()];
      if (Orientation(prev, poly[i], next) == 0) {
        poly.erase(poly.begin() + static_cast<std::ptrdiff_t>(i));
        changed = true;
        break;
      }
    }
  }
  return poly;
}

bool StrictlyConvex(const std::vector<Vec2>& ccw) {
  for (std::size_t i = 0; i < ccw.size(); ++i) {
    const Vec2& a = ccw[i];
    const Vec2& b = ccw[(i + 1) % ccw.size()];
    const Vec2& c = ccw[(i + 2) % ccw.size()];
    if (Orientation(a, b, c) <= 0) return false;
  }
  return true;
}

// Four corners, adjacent edges perpendicular (as the fleet's corridor sections need).
bool IsRectangle(const std::vector<Vec2>& poly) {
  if (poly.size() != 4) return false;
  for (std::size_t i = 0; i < 4; ++i) {
    const Vec2 e0 = poly[(i + 1) % 4] - poly[i];
    const Vec2 e1 = poly[(i + 2) % 4] - poly[(i + 1) % 4];
    if (std::abs(e0.dot(e1)) > 1e-6 * e0.norm() * e1.norm()) return false;
  }
  return true;
}

bool InTriangle(const Vec2& p, const Vec2& a, const Vec2& b, const Vec2& c) {
  return Orientation(a, b, p) >= 0 && Orientation(b, c, p) >= 0 && Orientation(c, a, p) >= 0;
}

// A simple counter-clockwise polygon as convex pieces of at most ConvexPolygon::kMaxVertices:
// ear clipping into triangles, then Hertel-Mehlhorn (merge neighbours across a diagonal while the
// union stays convex), which gives at most four times the optimal number of pieces.
std::vector<ConvexPolygon> ConvexPieces(const std::vector<Vec2>& polygon) {
  const std::vector<Vec2> poly = WithoutCollinear(polygon);
  if (poly.size() <= static_cast<std::size_t>(ConvexPolygon::kMaxVertices) &&
      StrictlyConvex(poly)) {
    return {ConvexPolygon::FromVertices(poly)};
  }
  std::vector<std::vector<int>> pieces;
  std::vector<int> remaining(poly.size());
  for (std::size_t i = 0; i < poly.size(); ++i) remaining[i] = static_cast<int>(i);
  auto at = [&](int i) -> const Vec2& { return poly[static_cast<std::size_t>(i)]; };
  while (remaining.size() > 3) {
    bool clipped = false;
    const std::size_t n = remaining.size();
    for (std::size_t i = 0; i < n && !clipped; ++i) {
      const int ia = remaining[(i + n - 1) % n], ib = remaining[i], ic = remaining[(i + 1) % n];
      if (Orientation(at(ia), at(ib), at(ic)) <= 0) continue;  // reflex or flat: not an ear
      bool empty = true;
      for (int j : remaining) {
        if (j == ia || j == ib || j == ic) continue;
        if (InTriangle(at(j), at(ia), at(ib), at(ic))) {
          empty = false;
          break;
        }
      }
      if (!empty) continue;
      pieces.push_back({ia, ib, ic});
      remaining.erase(remaining.begin() + static_cast<std::ptrdiff_t>(i));
      clipped = true;
    }
    if (!clipped) break;  // only for a polygon that is not simple, which the loader rejects
  }
  if (remaining.size() == 3 &&
      Orientation(at(remaining[0]), at(remaining[1]), at(remaining[2])) > 0) {
    pieces.push_back(remaining);
  }
  // Merge across shared edges while convex.
  bool merged = true;
  while (merged) {
    merged = false;
    for (std::size_t p = 0; p < pieces.size() && !merged; ++p) {
      for (std::size_t q = p + 1; q < pieces.size() && !merged; ++q) {
        const std::vector<int>& A = pieces[p];
        const std::vector<int>& B = pieces[q];
        for (std::size_t i = 0; i < A.size() && !merged; ++i) {
          const int u = A[i], v = A[(i + 1) % A.size()];
          for (std::size_t j = 0; j < B.size(); ++j) {
            if (B[j] != v || B[(j + 1) % B.size()] != u) continue;
            // A from v round to u, then B from after u round to before v.
            std::vector<int> m;
            for (std::size_t k = 0; k < A.size(); ++k) m.push_back(A[(i + 1 + k) % A.size()]);
            for (std::size_t k = 2; k < B.size(); ++k) m.push_back(B[(j + k) % B.size()]);
            std::vector<Vec2> pts;
            for (int idx : m) pts.push_back(at(idx));
            bool convex = true;
            for (std::size_t k = 0; k < pts.size() && convex; ++k) {
              if (Orientation(pts[k], pts[(k + 1) % pts.size()], pts[(k + 2) % pts.size()]) < 0) {
                convex = false;
              }
            }
            if (!convex) break;
            // Drop the vertices the merge made collinear.
            std::vector<int> kept;
            for (std::size_t k = 0; k < m.size(); ++k) {
              const Vec2& prev = pts[(k + pts.size() - 1) % pts.size()];
              const Vec2& next = pts[(k + 1) % pts.size()];
              if (Orientation(prev, pts[k], next) != 0) kept.push_back(m[k]);
            }
            if (kept.size() > static_cast<std::size_t>(ConvexPolygon::kMaxVertices)) break;
            pieces[p] = kept;
            pieces.erase(pieces.begin() + static_cast<std::ptrdiff_t>(q));
            merged = true;
            break;
          }
        }
      }
    }
  }
  std::vector<ConvexPolygon> out;
  for (const std::vector<int>& piece : pieces) {
    std::vector<Vec2> pts;
    for (int idx : piece) pts.push_back(at(idx));
    out.push_back(ConvexPolygon::FromVertices(pts));
  }
  return out;
}

// Where a door sits: the wall segment nearest its position.
struct DoorSite {
  std::size_t wall = 0;
  std::size_t segment = 0;  // points[segment] -> points[segment + 1]
  double distance = std::numeric_limits<double>::infinity();  // m, from the centre line
  double along = 0.0;                                         // m, from points[segment]
  double length = 0.0;                                        // m, of the segment
};

std::optional<DoorSite> NearestSegment(const std::vector<Wall>& walls, const Vec2& p) {
  std::optional<DoorSite> best;
  for (std::size_t w = 0; w < walls.size(); ++w) {
    const std::vector<Vec2>& pts = walls[w].points;
    for (std::size_t k = 0; k + 1 < pts.size(); ++k) {
      const double d = controller::PointSegmentDistance(p, Segment{pts[k], pts[k + 1]});
      if (best && d >= best->distance) continue;
      const Vec2 axis = pts[k + 1] - pts[k];
      const double length = axis.norm();
      best = DoorSite{w, k, d, (p - pts[k]).dot(axis) / length, length};
    }
  }
  return best;
}

std::string WallSegmentName(const Wall& wall, std::size_t k) {
  return "wall '" + wall.name + "' segment " + std::to_string(k + 1) + " " +
         FmtPoint(wall.points[k]) + "-" + FmtPoint(wall.points[k + 1]);
}

// --- The parser ---------------------------------------------------------------------------------

class Parser : public yaml::Reader {
 public:
  explicit Parser(std::string file) : Reader(std::move(file), "the facility") {}

  Facility Parse(const YAML::Node& root) const;

 private:
  // A list element's name, read before the rest so that every later message can use it.
  std::string PeekName(const Item& element, std::string_view key,
                       const std::string& fallback) const;
  // A simple polygon of at least 3 vertices with non-zero area, returned counter-clockwise.
  std::vector<Vec2> Polygon(const Item& item, const std::string& what) const;
  // Fails when `name` was used before in `seen` (names and their lines).
  void Unique(std::vector<std::pair<std::string, int>>* seen, const std::string& name, int line,
              const std::string& what) const;
  template <typename F>
  void EachElement(const MapReader& top, std::string_view key, F&& f) const {
    if (std::optional<Item> section = Section(top, key)) {
      const std::vector<Item> elements = Elements(*section);
      for (std::size_t i = 0; i < elements.size(); ++i) f(elements[i], i);
    }
  }

  void ParseWalls(const MapReader& top, Facility* f) const;
  void ParseDoors(const MapReader& top, Facility* f) const;
  void ParseAreas(const MapReader& top, std::string_view key, std::string_view what,
                  Facility* f) const;
  void ParseFixtures(const MapReader& top, Facility* f) const;
  void ParsePlaces(const MapReader& top, Facility* f) const;
  void ParseIsns(const MapReader& top, Facility* f) const;
};

std::string Parser::PeekName(const Item& element, std::string_view key,
                             const std::string& fallback) const {
  if (!element.node.IsMap()) return fallback;
  for (auto it = element.node.begin(); it != element.node.end(); ++it) {
    const YAML::Node k = it->first;
    const YAML::Node v = it->second;
    if (k.IsScalar() && k.Scalar() == key) {
      const int key_line = LineOf(k, element.line);
      std::string name = String({v, LineOf(v, key_line), fallback + "." + std::string(key)});
      if (name.empty()) Fail(key_line, fallback + "." + std::string(key) + " is empty");
      return name;
    }
  }
  return fallback;
}

std::vector<Vec2> Parser::Polygon(const Item& item, const std::string& what) const {
  const std::vector<Item> elements = Elements(item);
  std::vector<Vec2> poly;
  for (const Item& e : elements) poly.push_back(Point(e));
  if (poly.size() < 3) {
    Fail(item.line,
         what + ": a polygon needs at least 3 vertices, got " + std::to_string(poly.size()));
  }
  for (std::size_t i = 0; i < poly.size(); ++i) {
    const std::size_t next = (i + 1) % poly.size();
    if ((poly[i] - poly[next]).norm() <= kEps) {
      if (next == 0) {
        Fail(elements[i].line, what + ": the last vertex " + FmtPoint(poly[i]) +
                                   " repeats the first; a polygon closes itself, list each vertex "
                                   "once");
      }
      Fail(elements[next].line, what + ": vertex " + std::to_string(next + 1) + " " +
                                    FmtPoint(poly[next]) + " repeats vertex " +
                                    std::to_string(i + 1));
    }
  }
  const std::size_t n = poly.size();
  for (std::size_t i = 0; i < n; ++i) {
    const Vec2& a = poly[i];
    const Vec2& b = poly[(i + 1) % n];
    const Vec2& c = poly[(i + 2) % n];
    // Adjacent edges meet only at their shared vertex, unless the outline turns straight back.
    if (Orientation(a, b, c) == 0 && (b - a).dot(c - b) < 0.0) {
      Fail(elements[(i + 1) % n].line, what + ": polygon turns back on itself at vertex " +
                                           std::to_string((i + 1) % n + 1) + " " + FmtPoint(b));
    }
    for (std::size_t j = i + 2; j < n; ++j) {
      if (i == 0 && j == n - 1) continue;  // adjacent through the closing edge
      const Vec2& p = poly[j];
      const Vec2& q = poly[(j + 1) % n];
      if (SegmentsIntersect(a, b, p, q)) {
        Fail(item.line, what + ": polygon intersects itself: edge " + std::to_string(i + 1) + " " +
                            FmtPoint(a) + "-" + FmtPoint(b) + " meets edge " +
                            std::to_string(j + 1) + " " + FmtPoint(p) + "-" + FmtPoint(q));
      }
    }
  }
  const double area = SignedArea(poly);
  if (std::abs(area) <= 1e-9) Fail(item.line, what + ": polygon has zero area");
  if (area < 0.0) std::reverse(poly.begin(), poly.end());
  return poly;
}

void Parser::Unique(std::vector<std::pair<std::string, int>>* seen, const std::string& name,
                    int line, const std::string& what) const {
  for (const auto& [other, other_line] : *seen) {
    if (other == name) {
      Fail(line, what + " name '" + name + "' is used twice (first on line " +
                     std::to_string(other_line) + ")");
    }
  }
  seen->emplace_back(name, line);
}

void Parser::ParseWalls(const MapReader& top, Facility* f) const {
  std::vector<std::pair<std::string, int>> seen;
  EachElement(top, "walls", [&](const Item& element, std::size_t i) {
    const std::string name = PeekName(element, "name", "wall " + std::to_string(i + 1));
    Unique(&seen, name, element.line, "wall");
    const std::string where = "wall '" + name + "'";
    const MapReader m(*this, element, "in " + where, where + ": ", {"name", "points", "thickness"});
    Wall wall;
    wall.name = name;
    const Item points = m.Require("points");
    wall.points = Polyline(points, 2);
    if (auto v = m.Get("thickness")) wall.thickness = Positive(*v);
    for (std::size_t k = 0; k < wall.points.size(); ++k) {
      if (!InsideOrNear(f->outline, wall.points[k], 0.5 * wall.thickness + 1e-6)) {
        Fail(Elements(points)[k].line, where + ": point " + std::to_string(k + 1) + " " +
                                           FmtPoint(wall.points[k]) +
                                           " is outside the floor outline");
      }
    }
    f->walls.push_back(std::move(wall));
  });
}

void Parser::ParseDoors(const MapReader& top, Facility* f) const {
  std::vector<std::pair<std::string, int>> seen;
  struct Gap {
    std::size_t wall, segment;
    double from, to;
    std::string name;
  };
  std::vector<Gap> gaps;
  EachElement(top, "doors", [&](const Item& element, std::size_t i) {
    const std::string fallback = "doors[" + std::to_string(i) + "]";
    const std::string name = PeekName(element, "name", fallback);
    const std::string where = name == fallback ? fallback : "door '" + name + "'";
    const MapReader m(*this, element, "in " + where, where + ": ",
                      {"name", "position", "width", "open"});
    m.Require("name");
    Unique(&seen, name, element.line, "door");
    Door door;
    door.name = name;
    const Item position = m.Require("position");
    door.position = Point(position);
    if (auto v = m.Get("width")) door.width = Positive(*v);
    if (auto v = m.Get("open")) door.open = Bool(*v);
    const std::optional<DoorSite> site = NearestSegment(f->walls, door.position);
    if (!site)
      Fail(position.line,
           where + " at " + FmtPoint(door.position) + " is on no wall: the facility has no walls");
    const Wall& wall = f->walls[site->wall];
    const double half = 0.5 * wall.thickness;
    if (site->distance > half + 1e-6) {
      Fail(position.line,
           where + " at " + FmtPoint(door.position) + " is on no wall: the nearest, " +
               WallSegmentName(wall, site->segment) + ", is " + FormatNumber(site->distance, 10) +
               " m from it (a door must lie within half the wall's thickness, " +
               FormatNumber(half, 10) + " m, of the wall's centre line)");
    }
    if (door.width > site->length + 1e-6) {
      Fail(position.line, where + " is " + FormatNumber(door.width, 10) +
                              " m wide, wider than the " + FormatNumber(site->length, 10) +
                              " m long " + WallSegmentName(wall, site->segment) + " it is in");
    }
    const double from = site->along - 0.5 * door.width;
    const double to = site->along + 0.5 * door.width;
    if (from < -1e-6 || to > site->length + 1e-6) {
      Fail(position.line, where + " at " + FmtPoint(door.position) + " does not fit in " +
                              WallSegmentName(wall, site->segment) + ": its " +
                              FormatNumber(door.width, 10) + " m opening runs from " +
                              FormatNumber(from, 10) + " to " + FormatNumber(to, 10) +
                              " m along the " + FormatNumber(site->length, 10) + " m segment");
    }
    for (const Gap& g : gaps) {
      if (g.wall == site->wall && g.segment == site->segment && from < g.to - 1e-6 &&
          g.from < to - 1e-6) {
        Fail(position.line,
             where + " overlaps door '" + g.name + "' in " + WallSegmentName(wall, site->segment));
      }
    }
    gaps.push_back({site->wall, site->segment, from, to, name});
    f->doors.push_back(std::move(door));
  });
}

void Parser::ParseAreas(const MapReader& top, std::string_view key, std::string_view what,
                        Facility* f) const {
  const bool zones = key == "zones";
  std::vector<Area>& out = zones ? f->zones : f->rooms;
  std::vector<std::pair<std::string, int>> seen;
  EachElement(top, key, [&](const Item& element, std::size_t i) {
    const std::string fallback = std::string(key) + "[" + std::to_string(i) + "]";
    const std::string name = PeekName(element, "name", fallback);
    const std::string where = name == fallback ? fallback : std::string(what) + " '" + name + "'";
    const MapReader m =
        zones ? MapReader(*this, element, "in " + where, where + ": ",
                          {"name", "polygon", "speed_limit", "junction", "one_lane"})
              : MapReader(*this, element, "in " + where, where + ": ", {"name", "polygon"});
    m.Require("name");
    Unique(&seen, name, element.line, std::string(what));
    Area area;
    area.name = name;
    const Item polygon = m.Require("polygon");
    area.polygon = Polygon(polygon, where);
    for (const Vec2& p : area.polygon) {
      if (!InsideOrNear(f->outline, p, 1e-6)) {
        Fail(polygon.line, where + ": vertex " + FmtPoint(p) + " is outside the floor outline");
      }
    }
    if (auto v = m.Get("speed_limit")) area.speed_limit = Positive(*v);
    if (auto v = m.Get("junction")) {
      area.junction = Bool(*v);
      if (area.junction && !StrictlyConvex(area.polygon)) {
        Fail(v->line, where + ": a junction must be convex (its polygon is not)");
      }
    }
    if (auto v = m.Get("one_lane")) {
      area.one_lane = Bool(*v);
      if (area.one_lane && area.junction) {
        Fail(v->line, where + ": a zone is a junction or one lane, not both");
      }
      if (area.one_lane && !IsRectangle(area.polygon)) {
        Fail(v->line, where + ": a one-lane corridor must be a rectangle (its polygon is not)");
      }
    }
    out.push_back(std::move(area));
  });
}

void Parser::ParseFixtures(const MapReader& top, Facility* f) const {
  std::vector<std::pair<std::string, int>> seen;
  EachElement(top, "fixtures", [&](const Item& element, std::size_t i) {
    const std::string fallback = "fixtures[" + std::to_string(i) + "]";
    const std::string name = PeekName(element, "name", fallback);
    const std::string where = name == fallback ? fallback : "fixture '" + name + "'";
    const MapReader m(*this, element, "in " + where, where + ": ", {"name", "polygon"});
    m.Require("name");
    Unique(&seen, name, element.line, "fixture");
    Fixture fixture;
    fixture.name = name;
    const Item polygon = m.Require("polygon");
    fixture.polygon = Polygon(polygon, where);
    for (const Vec2& p : fixture.polygon) {
      if (!InsideOrNear(f->outline, p, 1e-6)) {
        Fail(polygon.line, where + ": vertex " + FmtPoint(p) + " is outside the floor outline");
      }
    }
    f->fixtures.push_back(std::move(fixture));
  });
}

void Parser::ParsePlaces(const MapReader& top, Facility* f) const {
  std::vector<std::pair<std::string, int>> seen;
  std::vector<ConvexPolygon> solids;
  std::vector<std::string> solid_names;  // what each piece belongs to, for the message
  {
    // The same pieces as Facility::SolidPieces(), with their owners' names.
    Facility walls_only = *f;
    walls_only.fixtures.clear();
    for (const ConvexPolygon& piece : walls_only.SolidPieces()) {
      solids.push_back(piece);
      solid_names.push_back("a wall");
    }
    for (const Fixture& fixture : f->fixtures) {
      for (const ConvexPolygon& piece : ConvexPieces(fixture.polygon)) {
        solids.push_back(piece);
        solid_names.push_back("fixture '" + fixture.name + "'");
      }
    }
  }
  EachElement(top, "places", [&](const Item& element, std::size_t i) {
    const std::string fallback = "places[" + std::to_string(i) + "]";
    const std::string name = PeekName(element, "name", fallback);
    const std::string where = name == fallback ? fallback : "place '" + name + "'";
    const MapReader m(*this, element, "in " + where, where + ": ",
                      {"name", "kind", "pose", "room", "approach"});
    m.Require("name");
    Unique(&seen, name, element.line, "place");
    Place place;
    place.name = name;
    const Item kind = m.Require("kind");
    const std::string kind_name = String(kind);
    const std::optional<PlaceKind> parsed = ParsePlaceKind(kind_name);
    if (!parsed) {
      Fail(kind.line, where + ": unknown kind '" + kind_name +
                          "' (expected one of bed_bay, pickup, dropoff, parking, charger, "
                          "elevator_lobby)");
    }
    place.kind = *parsed;
    const Item pose_item = m.Require("pose");
    const MapReader pose(*this, pose_item, "in " + where + ": pose", where + ": pose.",
                         {"x", "y", "heading_deg"});
    place.pose.x = Number(pose.Require("x"));
    place.pose.y = Number(pose.Require("y"));
    place.pose.heading = Number(pose.Require("heading_deg")) * kDegToRad;
    const Vec2 p(place.pose.x, place.pose.y);
    if (!PolygonContains(f->outline, p) || BoundaryDistance(f->outline, p) <= kEps) {
      Fail(pose_item.line, where + " at " + FmtPoint(p) + " is outside the floor outline");
    }
    for (std::size_t s = 0; s < solids.size(); ++s) {
      if (solids[s].Contains(p)) {
        Fail(pose_item.line, where + " at " + FmtPoint(p) + " is inside " + solid_names[s] +
                                 " (a place's position must be on free floor)");
      }
    }
    if (auto v = m.Get("room")) {
      place.room = String(*v);
      const Area* room = f->FindRoom(place.room);
      if (room == nullptr) {
        std::string what = where + ": room '" + place.room + "' does not exist";
        std::string best;
        std::size_t best_distance = 3;
        for (const Area& r : f->rooms) {
          const std::size_t d = yaml::EditDistance(place.room, r.name);
          if (d < best_distance) {
            best_distance = d;
            best = r.name;
          }
        }
        if (!best.empty()) what += " (did you mean '" + best + "'?)";
        Fail(v->line, what);
      }
      if (!InsideOrNear(room->polygon, p, 1e-6)) {
        Fail(v->line,
             where + " at " + FmtPoint(p) + " is not inside its room '" + place.room + "'");
      }
    } else {
      for (const Area& room : f->rooms) {
        if (PolygonContains(room.polygon, p)) {
          place.room = room.name;
          break;
        }
      }
    }
    if (auto v = m.Get("approach")) {
      const Vec2 q = Point(*v);
      if (!PolygonContains(f->outline, q) || BoundaryDistance(f->outline, q) <= kEps) {
        Fail(v->line, where + ": approach " + FmtPoint(q) + " is outside the floor outline");
      }
      for (std::size_t s = 0; s < solids.size(); ++s) {
        if (solids[s].Contains(q)) {
          Fail(v->line, where + ": approach " + FmtPoint(q) + " is inside " + solid_names[s]);
        }
      }
      const double d = (q - p).norm();
      if (d < 0.1 || d > kMaxApproach) {
        Fail(v->line, where + ": approach " + FmtPoint(q) + " is " +
                          FormatNumber(std::round(d * 100.0) / 100.0, 10) +
                          " m from the place (expected 0.1 to " + FormatNumber(kMaxApproach, 10) +
                          " m)");
      }
      place.approach = q;
    }
    f->places.push_back(std::move(place));
  });
}

void Parser::ParseIsns(const MapReader& top, Facility* f) const {
  std::vector<std::pair<std::string, int>> seen;
  EachElement(top, "isns", [&](const Item& element, std::size_t i) {
    const std::string fallback = "isns[" + std::to_string(i) + "]";
    const std::string id = PeekName(element, "id", fallback);
    const std::string where = id == fallback ? fallback : "isn '" + id + "'";
    const MapReader m(*this, element, "in " + where, where + ": ",
                      {"id", "position", "yaw_deg", "fov_x_deg", "fov_y_deg", "range",
                       "detection_rate", "cloud_rate"});
    m.Require("id");
    Unique(&seen, id, element.line, "isn");
    IsnMount isn;
    isn.id = id;
    const Item position = m.Require("position");
    if (!position.node.IsSequence() || position.node.size() != 3) {
      Fail(position.line,
           position.label + ": expected a point [x, y, z], got " + Describe(position.node));
    }
    isn.position = Vector<3>(position);
    const Vec2 xy = isn.position.head<2>();
    if (!PolygonContains(f->outline, xy) || BoundaryDistance(f->outline, xy) <= kEps) {
      Fail(position.line, where + " at " + FmtPoint(xy) + " is outside the floor outline");
    }
    if (!(isn.position.z() > 0.0)) {
      Fail(position.line, where + ": mounting height (position z) must be > 0, got " +
                              FormatNumber(isn.position.z(), 10));
    }
    if (auto v = m.Get("yaw_deg")) isn.yaw = Number(*v) * kDegToRad;
    for (auto [key, field] :
         {std::pair{"fov_x_deg", &isn.fov_x}, std::pair{"fov_y_deg", &isn.fov_y}}) {
      if (auto v = m.Get(key)) {
        const double deg = Number(*v);
        Require(deg > 0.0 && deg < 180.0, *v, deg, "in (0, 180) degrees");
        *field = deg * kDegToRad;
      }
    }
    if (auto v = m.Get("range")) isn.range = Positive(*v);
    if (auto v = m.Get("detection_rate")) isn.detection_rate = Positive(*v);
    if (auto v = m.Get("cloud_rate")) isn.cloud_rate = Positive(*v);
    f->isns.push_back(std::move(isn));
  });
}

Facility Parser::Parse(const YAML::Node& root) const {
  const MapReader top(*this, Item{root, LineOf(root, 1), ""}, "at top level", "",
                      {"name", "description", "outline", "band_min", "band_max", "walls", "doors",
                       "rooms", "zones", "fixtures", "places", "isns"});
  Facility f;
  f.source = file();
  if (auto v = top.Get("name")) {
    f.name = String(*v);
    if (f.name.empty()) Fail(v->line, "name is empty");
  } else {
    f.name = std::filesystem::path(file()).stem().string();
  }
  if (auto v = top.Get("description")) f.description = String(*v);
  if (auto v = top.Get("band_min")) f.band_min = NonNegative(*v);
  if (auto v = top.Get("band_max")) {
    f.band_max = Number(*v);
    Require(f.band_max > f.band_min, *v, f.band_max,
            "> band_min (" + FormatNumber(f.band_min, 10) + " m)");
  } else if (!(f.band_max > f.band_min)) {
    Fail(top.KeyLine("band_min"), "band_min must be < band_max (" + FormatNumber(f.band_max, 10) +
                                      " m), got " + FormatNumber(f.band_min, 10));
  }
  f.outline = Polygon(top.Require("outline"), "outline");
  ParseWalls(top, &f);
  ParseDoors(top, &f);
  ParseAreas(top, "rooms", "room", &f);
  ParseAreas(top, "zones", "zone", &f);
  ParseFixtures(top, &f);
  ParsePlaces(top, &f);
  ParseIsns(top, &f);
  return f;
}

// Clip a convex polygon by the half plane n.p <= c (Sutherland-Hodgman, one edge).
std::vector<Vec2> ClipHalfPlane(const std::vector<Vec2>& poly, const Vec2& n, double c) {
  std::vector<Vec2> out;
  for (std::size_t i = 0; i < poly.size(); ++i) {
    const Vec2& a = poly[i];
    const Vec2& b = poly[(i + 1) % poly.size()];
    const double da = n.dot(a) - c;
    const double db = n.dot(b) - c;
    if (da <= 0.0) out.push_back(a);
    if ((da < 0.0 && db > 0.0) || (da > 0.0 && db < 0.0)) {
      out.push_back(a + (b - a) * (da / (da - db)));
    }
  }
  return out;
}

std::string LowerCase(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

// Edit distance (insertions, deletions, substitutions), case-insensitive.
std::size_t EditDistanceIgnoringCase(std::string_view a, std::string_view b) {
  return yaml::EditDistance(LowerCase(a), LowerCase(b));
}

}  // namespace

// --- Place kinds --------------------------------------------------------------------------------

namespace {
constexpr std::array<std::pair<PlaceKind, std::string_view>, 6> kPlaceKinds{{
    {PlaceKind::kBedBay, "bed_bay"},
    {PlaceKind::kPickup, "pickup"},
    {PlaceKind::kDropoff, "dropoff"},
    {PlaceKind::kParking, "parking"},
    {PlaceKind::kCharger, "charger"},
    {PlaceKind::kElevatorLobby, "elevator_lobby"},
}};
}  // namespace

std::string_view ToString(PlaceKind kind) {
  for (const auto& [k, name] : kPlaceKinds) {
    if (k == kind) return name;
  }
  return "unknown";
}

std::optional<PlaceKind> ParsePlaceKind(std::string_view name) {
  for (const auto& [k, n] : kPlaceKinds) {
    if (n == name) return k;
  }
  return std::nullopt;
}

// --- ISNs ---------------------------------------------------------------------------------------

std::vector<Vec2> IsnMount::FloorCoverage(double z) const {
  const double h = position.z() - z;
  if (!(h > 0.0)) return {};
  const double r2 = range * range - h * h;
  if (!(r2 > 0.0)) return {};
  const double r = std::sqrt(r2);
  const double ax = h * std::tan(0.5 * fov_x);
  const double ay = h * std::tan(0.5 * fov_y);
  // In the sensor's frame, counter-clockwise.
  std::vector<Vec2> local{{-ax, -ay}, {ax, -ay}, {ax, ay}, {-ax, ay}};
  if (ax * ax + ay * ay > r2) {
    // Cut by the range circle, approximated by a 64-gon inscribed in it (so that every point of
    // the coverage is seen).
    constexpr int kSides = 64;
    for (int i = 0; i < kSides && !local.empty(); ++i) {
      const double a = (i + 0.5) * 2.0 * std::numbers::pi / kSides;
      const Vec2 n(std::cos(a), std::sin(a));
      local = ClipHalfPlane(local, n, r * std::cos(std::numbers::pi / kSides));
    }
  }
  const double c = std::cos(yaw), s = std::sin(yaw);
  std::vector<Vec2> out;
  out.reserve(local.size());
  for (const Vec2& p : local) {
    out.emplace_back(position.x() + c * p.x() - s * p.y(), position.y() + s * p.x() + c * p.y());
  }
  return out;
}

bool Facility::SeenByIsn(const Vec2& p) const {
  return std::any_of(isns.begin(), isns.end(), [&](const IsnMount& isn) {
    return isn.Sees(Eigen::Vector3d(p.x(), p.y(), 0.0));
  });
}

bool IsnMount::Sees(const Eigen::Vector3d& point) const {
  const Eigen::Vector3d d = point - position;
  const double h = -d.z();  // depth below the sensor
  if (!(h > 0.0)) return false;
  if (d.norm() > range) return false;
  const double c = std::cos(yaw), s = std::sin(yaw);
  const double u = c * d.x() + s * d.y();
  const double v = -s * d.x() + c * d.y();
  return std::abs(u) <= h * std::tan(0.5 * fov_x) && std::abs(v) <= h * std::tan(0.5 * fov_y);
}

// --- Facility -----------------------------------------------------------------------------------

const Place* Facility::FindPlace(std::string_view place_name) const {
  for (const Place& p : places) {
    if (p.name == place_name) return &p;
  }
  return nullptr;
}

const Area* Facility::FindRoom(std::string_view room_name) const {
  for (const Area& r : rooms) {
    if (r.name == room_name) return &r;
  }
  return nullptr;
}

const Area* Facility::ZoneAt(const Vec2& p) const {
  for (const Area& z : zones) {
    if (PolygonContains(z.polygon, p)) return &z;
  }
  return nullptr;
}

std::vector<ConvexPolygon> Facility::SolidPieces() const {
  std::vector<ConvexPolygon> pieces;
  // Open doors' gaps per wall segment, in metres along the segment.
  std::vector<std::vector<std::vector<std::pair<double, double>>>> gaps(walls.size());
  for (std::size_t w = 0; w < walls.size(); ++w) gaps[w].resize(walls[w].points.size());
  for (const Door& door : doors) {
    if (!door.open) continue;
    const std::optional<DoorSite> site = NearestSegment(walls, door.position);
    if (!site) continue;
    gaps[site->wall][site->segment].emplace_back(site->along - 0.5 * door.width,
                                                 site->along + 0.5 * door.width);
  }
  for (std::size_t w = 0; w < walls.size(); ++w) {
    const Wall& wall = walls[w];
    const std::vector<Vec2>& pts = wall.points;
    const std::size_t n = pts.size();
    const bool closed = n >= 3 && (pts.front() - pts.back()).norm() <= kEps;
    const double half = 0.5 * wall.thickness;
    // At a joint that turns, each segment runs on by half the thickness: the two rectangles then
    // both contain the disc of that radius round the joint, so the corner has no gap. A straight
    // joint needs no overlap (and a door next to it must not be covered by one).
    auto turns = [&](std::size_t prev, std::size_t at, std::size_t next) {
      return Orientation(pts[prev], pts[at], pts[next]) != 0 ||
             (pts[at] - pts[prev]).dot(pts[next] - pts[at]) < 0.0;
    };
    for (std::size_t k = 0; k + 1 < n; ++k) {
      const Vec2& a = pts[k];
      const Vec2& b = pts[k + 1];
      const double length = (b - a).norm();
      const Vec2 axis = (b - a) / length;
      double start = 0.0, end = length;
      if (k > 0 && turns(k - 1, k, k + 1)) start = -half;
      if (k == 0 && closed && turns(n - 2, 0, 1)) start = -half;
      if (k + 2 < n && turns(k, k + 1, k + 2)) end = length + half;
      if (k + 2 == n && closed && turns(n - 2, n - 1, 1)) end = length + half;
      std::vector<std::pair<double, double>> cuts = gaps[w][k];
      std::sort(cuts.begin(), cuts.end());
      const double heading = std::atan2(axis.y(), axis.x());
      auto emit = [&](double s0, double s1) {
        if (s1 - s0 <= 1e-6) return;
        const Vec2 c = a + axis * (0.5 * (s0 + s1));
        pieces.push_back(
            ConvexPolygon::Rectangle(Pose2{c.x(), c.y(), heading}, s1 - s0, wall.thickness));
      };
      double cursor = start;
      for (const auto& [g0, g1] : cuts) {
        emit(cursor, std::min(g0, end));
        cursor = std::max(cursor, g1);
      }
      emit(cursor, end);
    }
  }
  for (const Fixture& fixture : fixtures) {
    for (const ConvexPolygon& piece : ConvexPieces(fixture.polygon)) pieces.push_back(piece);
  }
  return pieces;
}

std::vector<Segment> Facility::SolidFaces() const {
  std::vector<Segment> faces;
  for (const ConvexPolygon& piece : SolidPieces()) {
    for (int i = 0; i < piece.size(); ++i) {
      faces.push_back(Segment{piece.vertex(i), piece.vertex((i + 1) % piece.size())});
    }
  }
  return faces;
}

Vec2 Facility::DoorAxis(const Door& door) const {
  const std::optional<DoorSite> site = NearestSegment(walls, door.position);
  if (!site) return Vec2::UnitX();
  const std::vector<Vec2>& pts = walls[site->wall].points;
  return (pts[site->segment + 1] - pts[site->segment]).normalized();
}

// --- Loading ------------------------------------------------------------------------------------

Facility ParseFacility(std::string_view yaml_text, const std::string& source) {
  const Parser parser(source);
  const YAML::Node root =
      yaml::LoadDocument(parser, std::string(yaml_text), "a facility", "docs/facility-format.md");
  try {
    return parser.Parse(root);
  } catch (const YAML::Exception& e) {
    // Not expected (the parser never converts with as<>), but a library error must still come out
    // in the documented shape.
    parser.Fail(e.mark.is_null() ? 0 : e.mark.line + 1, e.msg);
  }
}

Facility LoadFacility(const std::string& path) {
  return ParseFacility(yaml::ReadTextFile(path, "facility file"), path);
}

std::string_view DefaultFacilityYaml() { return detail::kDefaultWardYaml; }

const Facility& DefaultFacility() {
  // Parsed once, on first use; immutable afterwards (C++ guarantees a thread-safe initialisation).
  static const Facility facility = ParseFacility(DefaultFacilityYaml(), "<built-in default ward>");
  return facility;
}

bool PolygonContains(std::span<const Vec2> polygon, const Vec2& p) {
  bool inside = false;
  for (std::size_t i = 0, j = polygon.size() - 1; i < polygon.size(); j = i++) {
    const Vec2& a = polygon[i];
    const Vec2& b = polygon[j];
    if ((a.y() > p.y()) != (b.y() > p.y())) {
      const double x = a.x() + (p.y() - a.y()) * (b.x() - a.x()) / (b.y() - a.y());
      if (p.x() < x) inside = !inside;
    }
  }
  return inside;
}

std::vector<std::string> ClosestPlaces(const map::Facility& facility, std::string_view name) {
  struct Candidate {
    std::size_t distance;
    std::string name;
  };
  std::vector<Candidate> all;
  const std::string typed = LowerCase(name);
  for (const map::Place& p : facility.places) {
    const bool contains = !typed.empty() && LowerCase(p.name).find(typed) != std::string::npos;
    all.push_back({contains ? 0 : EditDistanceIgnoringCase(name, p.name), p.name});
  }
  std::stable_sort(all.begin(), all.end(), [](const Candidate& a, const Candidate& b) {
    return a.distance != b.distance ? a.distance < b.distance : a.name < b.name;
  });
  // The names containing what was typed when there are any, else the three nearest.
  const bool containing = !all.empty() && all.front().distance == 0;
  std::vector<std::string> out;
  for (std::size_t i = 0; i < all.size() && i < 3; ++i) {
    if (containing && all[i].distance != 0) break;
    out.push_back(all[i].name);
  }
  return out;
}

const Place& RequirePlace(const Facility& facility, std::string_view name) {
  if (const Place* p = facility.FindPlace(name)) return *p;
  std::string message =
      "unknown place '" + std::string(name) + "' in facility '" + facility.name + "'";
  const std::vector<std::string> closest = ClosestPlaces(facility, name);
  if (!closest.empty()) {
    message += "; closest: ";
    for (std::size_t i = 0; i < closest.size(); ++i) message += (i ? ", " : "") + closest[i];
  }
  throw std::invalid_argument(message + " (`wardfleet map places` lists them)");
}

}  // namespace wardfleet::map
