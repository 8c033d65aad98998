// The floor plan picture of `map render` and of a fleet scenario's run (docs/cli.md, "map render"):
// walls, doors, rooms, zones, places and ISN coverage, with routes and tracks on top.

#include "wardfleet/figures/ward_picture.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <memory>
#include <numbers>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "wardfleet/controller/checks.hpp"
#include "wardfleet/controller/robot_catalogue.hpp"
#include "wardfleet/figures/plot.hpp"
#include "wardfleet/map/facility.hpp"
#include "wardfleet/map/grid.hpp"
#include "wardfleet/map/world_map.hpp"
#include "wardfleet/runs/fleet_runner.hpp"

namespace wardfleet::figures {

using controller::Pose2;
using controller::Vec2;
using plot::Color;

namespace {

using Points = std::vector<std::array<double, 2>>;

Points ToPoints(std::span<const Vec2> vs) {
  Points out;
  out.reserve(vs.size());
  for (const Vec2& v : vs) out.push_back({v.x(), v.y()});
  return out;
}

// An axis-aligned box in metres.
struct Box {
  double x0 = 0.0, y0 = 0.0, x1 = 0.0, y1 = 0.0;
  double Overlap(const Box& o) const {
    const double w = std::min(x1, o.x1) - std::max(x0, o.x0);
    const double h = std::min(y1, o.y1) - std::max(y0, o.y0);
    return w > 0.0 && h > 0.0 ? w * h : 0.0;
  }
  double Area() const { return (x1 - x0) * (y1 - y0); }
};

Box BoundsOf(std::span<const Vec2> vs) {
  Box b{1e300, 1e300, -1e300, -1e300};
  for (const Vec2& v : vs) {
    b.x0 = std::min(b.x0, v.x());
    b.y0 = std::min(b.y0, v.y());
    b.x1 = std::max(b.x1, v.x());
    b.y1 = std::max(b.y1, v.y());
  }
  return b;
}

Box FootprintBounds(const Pose2& p, double length, double width) {
  std::vector<Vec2> corners;
  for (const auto& c : plot::OrientedRectangle(p.x, p.y, p.heading, length, width)) {
    corners.emplace_back(c[0], c[1]);
  }
  return BoundsOf(corners);
}

// Poses along a route every `spacing` metres of the reference point's path (the heading turning
// the shorter way, as the planner validated it), with both ends.
std::vector<Pose2> Every(std::span<const Pose2> poses, double spacing) {
  std::vector<Pose2> out{poses.front()};
  double next = spacing, along = 0.0;
  for (std::size_t i = 1; i < poses.size(); ++i) {
    const Pose2& a = poses[i - 1];
    const Pose2& b = poses[i];
    const double len = std::hypot(b.x - a.x, b.y - a.y);
    while (len > 0.0 && along + len >= next) {
      const double t = (next - along) / len;
      const double dh = std::remainder(b.heading - a.heading, 2.0 * std::numbers::pi);
      out.push_back({a.x + t * (b.x - a.x), a.y + t * (b.y - a.y), a.heading + t * dh});
      next += spacing;
    }
    along += len;
  }
  // The goal, unless the last footprint drawn is nearly there already.
  if (out.size() == 1 || along - (next - spacing) > 0.3 * spacing) out.push_back(poses.back());
  return out;
}

Color KindColor(map::PlaceKind kind) {
  switch (kind) {
    case map::PlaceKind::kBedBay:
      return Color::Blue();
    case map::PlaceKind::kPickup:
      return Color::Green();
    case map::PlaceKind::kDropoff:
      return Color::Purple();
    case map::PlaceKind::kParking:
      return Color::Hex(0x555555);
    case map::PlaceKind::kCharger:
      return Color::Orange();
    case map::PlaceKind::kElevatorLobby:
      return Color::Hex(0x6A3D9A);
  }
  return Color::Black();
}

Color Darker(Color c, double f = 0.65) { return {f * c.r, f * c.g, f * c.b, 1.0}; }

constexpr Color kWall = Color::Hex(0x303030);
constexpr Color kFixture = Color::Hex(0x5C4630);
constexpr Color kClosedDoor = Color::Hex(0xA01B1B);
constexpr Color kRoom = Color::Hex(0xF4EEDC);
constexpr Color kRoomText = Color::Hex(0x7A6640);
constexpr Color kSlow = Color::Hex(0xB8860B);
constexpr Color kZone = Color::Hex(0x8A8A8A);
constexpr Color kIsn = Color::Hex(0x2B83BA);
constexpr Color kRoute = Color::Vermillion();
constexpr Color kStart = Color::Green();
constexpr Color kObserved = Color::Hex(0xE7298A);
constexpr Color kLane = Color::Hex(0x1B9E77);
constexpr Color kJunction = Color::Hex(0xD95F02);

constexpr double kFootprintEvery = 2.0;       // m of route between drawn footprints
constexpr double kTrackFootprintEvery = 4.0;  // s of a fleet run between drawn footprints
constexpr double kTimeMarkEvery = 10.0;       // s of the trajectory between time marks

// A text label of one or more lines.
struct Label {
  std::vector<std::string> lines;
  double size_px = 20.0;
  Color color;
};

// The name split after its underscores into lines of at most about `chars` characters (each line
// keeps its underscore, so the name reads whole).
std::vector<std::string> SplitName(const std::string& name, std::size_t chars) {
  std::vector<std::string> lines{""};
  std::size_t start = 0;
  while (start < name.size()) {
    std::size_t end = name.find('_', start);
    end = end == std::string::npos ? name.size() : end + 1;
    const std::string part = name.substr(start, end - start);
    if (!lines.back().empty() && lines.back().size() + part.size() > chars) lines.emplace_back();
    lines.back() += part;
    start = end;
  }
  return lines;
}

// The picture of the floor: everything recorded on one Axes in metres. Labels come last, once
// the scale (pixels per metre) is known: each is placed where it covers no wall, no place, no
// route and no other label, if there is such a spot near what it names.
}  // namespace

class WardPicture::Impl {
 public:
  Impl(const map::WorldMap& world, const controller::VehicleGeometry& footprint, int width_px)
      : world_(world), facility_(world.facility()), footprint_(footprint) {
    view_ = BoundsOf(facility_.outline);
    for (const map::Wall& w : facility_.walls) {
      const Box b = BoundsOf(w.points);
      view_ = {std::min(view_.x0, b.x0), std::min(view_.y0, b.y0), std::max(view_.x1, b.x1),
               std::max(view_.y1, b.y1)};
    }
    view_ = {view_.x0 - 0.8, view_.y0 - 0.8, view_.x1 + 0.8, view_.y1 + 0.8};
    // The plot box takes the width less the margins; the height follows the floor's shape, plus
    // the titles, the legend rows above the plot and the axis labels below it.
    const double plot_w = 0.955 * width_px;
    const double height = plot_w * (view_.y1 - view_.y0) / (view_.x1 - view_.x0) + 0.14 * width_px;
    fig_ = std::make_unique<plot::Figure>(width_px, static_cast<int>(std::lround(height)));
    ax_ = &fig_->AddAxes();
    ax_->SetEqualAspect(true);
    ax_->SetXLimits(view_.x0, view_.x1);
    ax_->SetYLimits(view_.y0, view_.y1);
    ax_->SetXLabel("x [m] (east)");
    ax_->SetYLabel("y [m] (north)");
    ax_->SetGrid(true);
    ax_->SetLegend(true, plot::LegendPosition::kAbove);
    s_ = fig_->FontScale();
    BuildOccupancySums();
  }

  // The legend, in reading order, before anything is drawn (entries of empty items: the drawn
  // items carry no labels, so the legend's order is not the drawing order).
  // `ends`: a route was asked for; `route`: and found.
  void Legend(bool ends, bool route, bool sections) {
    if (route) {
      LegendLine("route (the robot's centre)", kRoute, 3.0);
      LegendPatch("footprint every 2 m (heavy edge: its front)", kRoute.WithAlpha(0.05), kRoute,
                  1.0);
    }
    if (ends) {
      LegendMarker("start", kStart, plot::Marker::kCircle);
      LegendMarker(route ? "goal" : "goal (no route)", route ? kRoute : Color::Red(),
                   plot::Marker::kSquare);
    }
    if (route) LegendMarker("time along the route", Color::Black(), plot::Marker::kCircle, 3.0);
    LegendPatch("wall", kWall, kWall, 0.5);
    LegendPatch("closed door (a wall for robots)", kClosedDoor, kClosedDoor, 0.5);
    LegendPatch("fixture (counter, shelves)", kFixture, kFixture, 0.5);
    LegendPatch("room", kRoom, kRoom, 0.0);
    LegendPatch("slow zone, its speed limit", Color::Yellow().WithAlpha(0.16), kSlow, 2.0,
                plot::Dash::kDashed);
    LegendPatch("zone, no limit of its own", Color::White().WithAlpha(0.0), kZone, 1.0,
                plot::Dash::kDotted);
    if (sections) {
      LegendPatch("lane: robots may follow, pass only if wide enough", kLane.WithAlpha(0.12), kLane,
                  0.8, plot::Dash::kDashed);
      LegendPatch("junction: one robot at a time (but following)", kJunction.WithAlpha(0.25),
                  kJunction, 1.2);
    }
    LegendPatch("floor an ISN sees (overlaps darker)", Color::SkyBlue().WithAlpha(0.15),
                kIsn.WithAlpha(0.35), 0.6);
    LegendMarker("ISN (ceiling sensor)", kIsn, plot::Marker::kCross);
    std::vector<map::PlaceKind> kinds;
    for (const map::Place& p : facility_.places) {
      if (std::find(kinds.begin(), kinds.end(), p.kind) != kinds.end()) continue;
      kinds.push_back(p.kind);
      const Color c = KindColor(p.kind);
      LegendPatch("place: " + std::string(map::ToString(p.kind)), c.WithAlpha(0.12), c, 1.6);
    }
    const std::size_t cells = ObservedCells();
    LegendPatch("observed occupied (" + std::to_string(cells) + (cells == 1 ? " cell)" : " cells)"),
                kObserved.WithAlpha(0.85), kObserved, 0.0);
  }

  void DrawFloor() {
    ax_->Polygon(ToPoints(facility_.outline),
                 {.fill = Color::White(), .stroke = Color::Grey(), .stroke_width = 1.0});
    for (const map::Area& room : facility_.rooms) {
      ax_->Polygon(ToPoints(room.polygon), {.fill = kRoom, .stroke = kRoom, .stroke_width = 0.0});
    }
  }

  void DrawIsns() {
    std::vector<double> xs, ys;
    for (const map::IsnMount& isn : facility_.isns) {
      ax_->Polygon(ToPoints(isn.FloorCoverage()), {.fill = Color::SkyBlue().WithAlpha(0.07),
                                                   .stroke = kIsn.WithAlpha(0.25),
                                                   .stroke_width = 0.6});
      xs.push_back(isn.position.x());
      ys.push_back(isn.position.y());
    }
    ax_->Scatter(xs, ys, {.color = kIsn, .radius = 3.0, .shape = plot::Marker::kCross});
  }

  void DrawZones() {
    for (const map::Area& zone : facility_.zones) {
      const bool slow = zone.speed_limit.has_value();
      ax_->Polygon(ToPoints(zone.polygon),
                   {.fill = slow ? Color::Yellow().WithAlpha(0.16) : Color::White().WithAlpha(0.0),
                    .stroke = slow ? kSlow : kZone,
                    .stroke_width = slow ? 2.0 : 1.0,
                    .dash = slow ? plot::Dash::kDashed : plot::Dash::kDotted});
    }
  }

  void DrawSections(const std::vector<WardPicture::Section>& sections) {
    for (const WardPicture::Section& n : sections) {
      if (n.junction) {
        ax_->Polygon(ToPoints(n.polygon),
                     {.fill = kJunction.WithAlpha(0.25), .stroke = kJunction, .stroke_width = 1.2});
      } else {
        ax_->Polygon(ToPoints(n.polygon), {.fill = kLane.WithAlpha(0.12),
                                           .stroke = kLane,
                                           .stroke_width = 0.8,
                                           .dash = plot::Dash::kDashed});
      }
    }
  }

  // The grid's observed layer (what the ISNs saw occupied), as runs of cells along x. A fresh map
  // has none (the legend gives the count).
  void DrawObserved() {
    const map::DistanceGrid& g = world_.grid();
    const plot::PolygonStyle style{
        .fill = kObserved.WithAlpha(0.85), .stroke = kObserved, .stroke_width = 0.0};
    for (int iy = 0; iy < g.size_y(); ++iy) {
      for (int ix = 0; ix < g.size_x();) {
        if (!g.ObservedOccupied(ix, iy)) {
          ++ix;
          continue;
        }
        const int start = ix;
        while (ix < g.size_x() && g.ObservedOccupied(ix, iy)) ++ix;
        const double x0 = g.origin().x() + start * g.resolution();
        const double x1 = g.origin().x() + ix * g.resolution();
        const double y0 = g.origin().y() + iy * g.resolution();
        const double y1 = y0 + g.resolution();
        ax_->Polygon(Points{{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}}, style);
      }
    }
  }

  void DrawSolid() {
    for (const controller::ConvexPolygon& piece : facility_.SolidPieces()) {
      ax_->Polygon(ToPoints(piece.vertices()),
                   {.fill = kWall, .stroke = kWall, .stroke_width = 0.5});
    }
    for (const map::Fixture& f : facility_.fixtures) {
      ax_->Polygon(ToPoints(f.polygon),
                   {.fill = kFixture, .stroke = kFixture, .stroke_width = 0.5});
    }
    for (const map::Door& d : facility_.doors) {
      if (d.open) continue;
      const Vec2 axis = facility_.DoorAxis(d);
      const auto corners =
          plot::OrientedRectangle(d.position.x(), d.position.y(), std::atan2(axis.y(), axis.x()),
                                  d.width, WallThicknessAt(d.position) + 0.06);
      ax_->Polygon(corners, {.fill = kClosedDoor, .stroke = kClosedDoor, .stroke_width = 0.5});
    }
  }

  void DrawPlaces() {
    for (const map::Place& p : facility_.places) {
      const Color c = KindColor(p.kind);
      DrawFootprint(p.pose, c, c.WithAlpha(0.12), 1.6);
      DrawHeadingArrow(p.pose, c);
      avoid_.push_back(FootprintBounds(p.pose, footprint_.length, footprint_.width));
    }
  }

  // The route as a line, the footprint every ~2 m along it, time marks every 10 s.
  void DrawRoute(std::span<const Pose2> route, std::span<const Vec2> trajectory,
                 double sample_time) {
    if (route.empty()) return;
    const Vec2 half(0.45, 0.45);
    for (const Pose2& p : Every(route, 0.4)) {
      avoid_.push_back({p.x - half.x(), p.y - half.y(), p.x + half.x(), p.y + half.y()});
    }
    for (const Pose2& p : Every(route, kFootprintEvery)) {
      DrawFootprint(p, kRoute.WithAlpha(0.75), kRoute.WithAlpha(0.04), 1.0);
      // The front edge drawn heavy: which way the robot faces (a bed: where its head is).
      const Vec2 u(std::cos(p.heading), std::sin(p.heading));
      const Vec2 n(-u.y(), u.x());
      const Vec2 front = Vec2(p.x, p.y) + 0.5 * footprint_.length * u;
      const Vec2 l = front + 0.5 * footprint_.width * n, r = front - 0.5 * footprint_.width * n;
      ax_->Line(std::vector<double>{l.x(), r.x()}, std::vector<double>{l.y(), r.y()},
                {.color = kRoute, .width = 3.0});
    }
    std::vector<double> xs, ys;
    for (const Pose2& p : route) {
      xs.push_back(p.x);
      ys.push_back(p.y);
    }
    ax_->Line(xs, ys, {.color = kRoute, .width = 3.0});
    const std::size_t every =
        static_cast<std::size_t>(std::lround(kTimeMarkEvery / std::max(sample_time, 1e-3)));
    std::vector<double> tx, ty;
    for (std::size_t i = every; every > 0 && i + every / 4 < trajectory.size(); i += every) {
      tx.push_back(trajectory[i].x());
      ty.push_back(trajectory[i].y());
      char text[32];
      std::snprintf(text, sizeof text, "%.0f s", static_cast<double>(i) * sample_time);
      time_marks_.push_back({text, Vec2(tx.back(), ty.back())});
    }
    ax_->Scatter(tx, ty, {.color = Color::Black(), .radius = 3.0});
  }

  // One robot's track in a fleet run: its centre's path, its footprint every few seconds (thin)
  // and at the end (thick), the start as a dot, and a legend entry.
  void DrawTrack(const std::string& label, const std::vector<Pose2>& poses, double dt,
                 double length, double width, Color color) {
    if (poses.empty()) return;
    LegendLine(label, color, 3.0);
    std::vector<double> xs, ys;
    for (const Pose2& p : poses) {
      xs.push_back(p.x);
      ys.push_back(p.y);
    }
    const std::size_t every = std::max<std::size_t>(1, std::lround(kTrackFootprintEvery / dt));
    for (std::size_t i = 0; i < poses.size(); i += every) {
      ax_->Polygon(
          plot::OrientedRectangle(poses[i].x, poses[i].y, poses[i].heading, length, width),
          {.fill = color.WithAlpha(0.04), .stroke = color.WithAlpha(0.6), .stroke_width = 0.8});
    }
    ax_->Line(xs, ys, {.color = color, .width = 2.5});
    ax_->Polygon(plot::OrientedRectangle(poses.back().x, poses.back().y, poses.back().heading,
                                         length, width),
                 {.fill = color.WithAlpha(0.25), .stroke = color, .stroke_width = 2.5});
    ax_->Scatter(std::vector<double>{xs.front()}, std::vector<double>{ys.front()},
                 {.color = color, .radius = 5.0});
    for (const Pose2& p : Every(poses, 0.4)) {
      avoid_.push_back({p.x - 0.45, p.y - 0.45, p.x + 0.45, p.y + 0.45});
    }
  }

  // People and objects of a fleet run: their outline every few seconds.
  void DrawObstacleTrack(const std::vector<controller::ConvexPolygon>& outlines, Color color) {
    for (const controller::ConvexPolygon& poly : outlines) {
      std::vector<std::array<double, 2>> pts;
      for (int i = 0; i < poly.size(); ++i) pts.push_back({poly.vertex(i).x(), poly.vertex(i).y()});
      ax_->Polygon(pts, {.fill = color.WithAlpha(0.2), .stroke = color, .stroke_width = 1.0});
    }
  }

  // Start and goal of a route request, whatever came of it: their footprints outlined thick.
  void DrawEnds(const Pose2& start, const Pose2& goal, bool ok) {
    const Color goal_color = ok ? kRoute : Color::Red();
    DrawFootprint(start, kStart, kStart.WithAlpha(0.2), 2.6);
    DrawFootprint(goal, goal_color, goal_color.WithAlpha(0.2), 2.6);
    ax_->Scatter(std::vector<double>{start.x}, std::vector<double>{start.y},
                 {.color = kStart, .radius = 4.5});
    ax_->Scatter(std::vector<double>{goal.x}, std::vector<double>{goal.y},
                 {.color = goal_color, .radius = 4.5, .shape = plot::Marker::kSquare});
    for (const Pose2* p : {&start, &goal}) {
      avoid_.push_back(FootprintBounds(*p, footprint_.length, footprint_.width));
    }
  }

  void SetTitles(const std::string& figure, const std::string& axes) {
    fig_->SetTitle(figure);
    ax_->SetTitle(axes);
  }

  // The labels, after everything else is recorded: rooms, places, closed doors, zones, the time
  // marks. `emphasised`: the place names of the route's ends, written larger.
  void DrawLabels(const std::vector<std::string>& emphasised) {
    fig_->Layout();
    px_per_m_ = std::abs(ax_->ToPixel(1.0, 0.0)[0] - ax_->ToPixel(0.0, 0.0)[0]);
    for (const map::Area& room : facility_.rooms) {
      // In the room's upper left corner when that is clear (beds stand in the middle of the
      // rooms), else where it fits.
      const Box b = BoundsOf(room.polygon);
      const Label label{{room.name}, 10.5 * s_, kRoomText};
      const Vec2 corner(b.x0 + 0.12, b.y1 - 0.1);
      const Box at = BoxOf(label, corner, plot::HAlign::kLeft, plot::VAlign::kTop);
      if (map::PolygonContains(room.polygon, corner) && Badness(at) < 0.1) {
        Put(label, corner, plot::HAlign::kLeft, plot::VAlign::kTop, false);
      } else {
        PlaceInside(room.polygon,
                    {label, Label{SplitName(room.name, 8), label.size_px, kRoomText}});
      }
    }
    for (const map::Place& p : facility_.places) {
      const bool big = std::find(emphasised.begin(), emphasised.end(), p.name) != emphasised.end();
      PlaceBeside(Label{{p.name}, (big ? 12.0 : 9.5) * s_, Darker(KindColor(p.kind))},
                  FootprintBounds(p.pose, footprint_.length, footprint_.width));
    }
    for (const map::Door& d : facility_.doors) {
      if (d.open) continue;
      const Vec2 c = d.position;
      PlaceBeside(Label{{d.name + " (closed)"}, 8.5 * s_, kClosedDoor},
                  {c.x() - 0.2, c.y() - 0.2, c.x() + 0.2, c.y() + 0.2});
    }
    for (const map::Area& zone : facility_.zones) {
      const double size = 8.5 * s_;
      if (zone.speed_limit) {
        char limit[32];
        std::snprintf(limit, sizeof limit, "%.2g m/s", *zone.speed_limit);
        PlaceInside(zone.polygon, {Label{{zone.name + ": " + limit}, size, kSlow},
                                   Label{{"slow " + std::string(limit)}, size, kSlow},
                                   Label{{limit}, size, kSlow}});
      } else {
        PlaceInside(zone.polygon,
                    {Label{{zone.name}, size, kZone}, Label{SplitName(zone.name, 10), size, kZone},
                     Label{SplitName(zone.name, 6), size, kZone}});
      }
    }
    for (const auto& [text, at] : time_marks_) {
      PlaceBeside(Label{{text}, 8.5 * s_, Color::Black()},
                  {at.x() - 0.1, at.y() - 0.1, at.x() + 0.1, at.y() + 0.1});
    }
  }

  // Throws std::runtime_error naming the path when it cannot be written.
  void Save(const std::string& path) { fig_->SavePng(path); }

 private:
  void LegendPatch(const std::string& label, Color fill, Color stroke, double width,
                   plot::Dash dash = plot::Dash::kSolid) {
    ax_->Polygon(
        Points{},
        {.fill = fill, .stroke = stroke, .stroke_width = width, .dash = dash, .label = label});
  }
  void LegendLine(const std::string& label, Color color, double width) {
    ax_->Line(std::vector<double>{}, std::vector<double>{},
              {.color = color, .width = width, .label = label});
  }
  void LegendMarker(const std::string& label, Color color, plot::Marker shape,
                    double radius = 4.5) {
    ax_->Scatter(std::vector<double>{}, std::vector<double>{},
                 {.color = color, .radius = radius, .shape = shape, .label = label});
  }

  std::size_t ObservedCells() const {
    const map::DistanceGrid& g = world_.grid();
    std::size_t n = 0;
    for (int iy = 0; iy < g.size_y(); ++iy) {
      for (int ix = 0; ix < g.size_x(); ++ix) n += g.ObservedOccupied(ix, iy) ? 1 : 0;
    }
    return n;
  }

  double WallThicknessAt(const Vec2& p) const {
    for (const map::Wall& w : facility_.walls) {
      for (std::size_t i = 1; i < w.points.size(); ++i) {
        if (controller::PointSegmentDistance(p, {w.points[i - 1], w.points[i]}) < 1e-3) {
          return w.thickness;
        }
      }
    }
    return 0.2;
  }

  void DrawFootprint(const Pose2& p, Color stroke, Color fill, double width) {
    ax_->Polygon(plot::OrientedRectangle(p.x, p.y, p.heading, footprint_.length, footprint_.width),
                 {.fill = fill, .stroke = stroke, .stroke_width = width});
  }

  // From the footprint's centre to just short of its front, with a head.
  void DrawHeadingArrow(const Pose2& p, Color c) {
    const Vec2 o(p.x, p.y);
    const Vec2 u(std::cos(p.heading), std::sin(p.heading));
    const Vec2 n(-u.y(), u.x());
    const double reach = std::max(0.3, 0.5 * footprint_.length - 0.12);
    const double head = std::min(0.35, 0.4 * footprint_.width);
    const Vec2 tip = o + reach * u;
    const Vec2 l = tip - head * u + 0.6 * head * n;
    const Vec2 r = tip - head * u - 0.6 * head * n;
    ax_->Line(std::vector<double>{o.x(), tip.x()}, std::vector<double>{o.y(), tip.y()},
              {.color = c, .width = 1.6});
    ax_->Line(std::vector<double>{l.x(), tip.x(), r.x()},
              std::vector<double>{l.y(), tip.y(), r.y()}, {.color = c, .width = 1.6});
  }

  // Sums of the grid's occupied cells (walls, fixtures, what was observed) for the labels.
  void BuildOccupancySums() {
    const map::DistanceGrid& g = world_.grid();
    const std::size_t w = static_cast<std::size_t>(g.size_x()) + 1;
    sums_.assign(w * (static_cast<std::size_t>(g.size_y()) + 1), 0);
    for (int iy = 0; iy < g.size_y(); ++iy) {
      for (int ix = 0; ix < g.size_x(); ++ix) {
        const std::size_t i = (static_cast<std::size_t>(iy) + 1) * w + ix + 1;
        sums_[i] = (g.Occupied(ix, iy) ? 1 : 0) + sums_[i - 1] + sums_[i - w] - sums_[i - w - 1];
      }
    }
  }

  // The fraction of the box's cells that are occupied (outside the grid: free).
  double OccupiedFraction(const Box& b) const {
    const map::DistanceGrid& g = world_.grid();
    int x0, y0, x1, y1;
    g.CellOf(Vec2(b.x0, b.y0), &x0, &y0);
    g.CellOf(Vec2(b.x1, b.y1), &x1, &y1);
    const double all = static_cast<double>(x1 - x0 + 1) * (y1 - y0 + 1);
    x0 = std::clamp(x0, 0, g.size_x());
    x1 = std::clamp(x1 + 1, 0, g.size_x());
    y0 = std::clamp(y0, 0, g.size_y());
    y1 = std::clamp(y1 + 1, 0, g.size_y());
    if (x1 <= x0 || y1 <= y0) return 0.0;
    const std::size_t w = static_cast<std::size_t>(g.size_x()) + 1;
    const auto at = [&](int x, int y) { return sums_[static_cast<std::size_t>(y) * w + x]; };
    return static_cast<double>(at(x1, y1) - at(x0, y1) - at(x1, y0) + at(x0, y0)) / all;
  }

  // How bad a spot the box is for a label: on walls, on places or the route, on other labels,
  // off the picture.
  double Badness(const Box& b) const {
    double overlap = 0.0;
    for (const Box& t : labels_) overlap += t.Overlap(b);
    double covers = 0.0;
    for (const Box& t : avoid_) covers += t.Overlap(b);
    const bool inside =
        b.x0 >= view_.x0 && b.x1 <= view_.x1 && b.y0 >= view_.y0 && b.y1 <= view_.y1;
    return 4.0 * OccupiedFraction(b) + (3.0 * overlap + covers) / b.Area() + (inside ? 0.0 : 100.0);
  }

  double LineHeight(const Label& l) const { return 1.2 * l.size_px / px_per_m_; }

  // The label's box with its anchor at `at` (DejaVu Sans averages about 0.52 em a character for
  // names like these; a little padding round the text).
  Box BoxOf(const Label& l, const Vec2& at, plot::HAlign h, plot::VAlign v) const {
    std::size_t chars = 0;
    for (const std::string& s : l.lines) chars = std::max(chars, s.size());
    const double pad = 0.15 * l.size_px / px_per_m_;
    const double w = 0.52 * l.size_px * static_cast<double>(chars) / px_per_m_ + 2.0 * pad;
    const double ht = LineHeight(l) * static_cast<double>(l.lines.size()) + pad;
    double x0 = at.x();
    if (h == plot::HAlign::kCenter) x0 = at.x() - 0.5 * w;
    if (h == plot::HAlign::kRight) x0 = at.x() - w;
    double y0 = at.y();
    if (v == plot::VAlign::kMiddle) y0 = at.y() - 0.5 * ht;
    if (v == plot::VAlign::kTop) y0 = at.y() - ht;
    return {x0, y0, x0 + w, y0 + ht};
  }

  // Draws the label in its box (with a translucent white backdrop when asked) and keeps others
  // off it.
  void Put(const Label& l, const Vec2& at, plot::HAlign h, plot::VAlign v, bool backdrop) {
    const Box b = BoxOf(l, at, h, v);
    if (backdrop) {
      ax_->Polygon(Points{{b.x0, b.y0}, {b.x1, b.y0}, {b.x1, b.y1}, {b.x0, b.y1}},
                   {.fill = Color::White().WithAlpha(0.75), .stroke_width = 0.0});
    }
    const double pad = 0.15 * l.size_px / px_per_m_;
    double x = 0.5 * (b.x0 + b.x1);
    if (h == plot::HAlign::kLeft) x = b.x0 + pad;
    if (h == plot::HAlign::kRight) x = b.x1 - pad;
    for (std::size_t i = 0; i < l.lines.size(); ++i) {
      const double top = b.y1 - 0.5 * pad - LineHeight(l) * static_cast<double>(i);
      ax_->Text(
          x, top - 0.5 * LineHeight(l), l.lines[i],
          {.color = l.color, .size = l.size_px, .halign = h, .valign = plot::VAlign::kMiddle});
    }
    labels_.push_back(b);
  }

  // Beside the box `of` (a place's footprint, a door, a mark): right, left, below or above it,
  // close or a little away, or at a corner, whichever spot is least bad.
  void PlaceBeside(const Label& l, const Box& of) {
    struct Spot {
      Vec2 at;
      plot::HAlign h;
      plot::VAlign v;
    };
    std::vector<Spot> spots;
    const double cx = 0.5 * (of.x0 + of.x1), cy = 0.5 * (of.y0 + of.y1);
    for (const double gap : {0.1, 0.5}) {
      spots.push_back({{of.x1 + gap, cy}, plot::HAlign::kLeft, plot::VAlign::kMiddle});
      spots.push_back({{of.x0 - gap, cy}, plot::HAlign::kRight, plot::VAlign::kMiddle});
      spots.push_back({{cx, of.y0 - gap}, plot::HAlign::kCenter, plot::VAlign::kTop});
      spots.push_back({{cx, of.y1 + gap}, plot::HAlign::kCenter, plot::VAlign::kBottom});
      spots.push_back({{of.x1 + gap, of.y1 + gap}, plot::HAlign::kLeft, plot::VAlign::kBottom});
      spots.push_back({{of.x0 - gap, of.y1 + gap}, plot::HAlign::kRight, plot::VAlign::kBottom});
      spots.push_back({{of.x1 + gap, of.y0 - gap}, plot::HAlign::kLeft, plot::VAlign::kTop});
      spots.push_back({{of.x0 - gap, of.y0 - gap}, plot::HAlign::kRight, plot::VAlign::kTop});
    }
    const Spot* best = &spots.front();
    double least = 1e300;
    for (const Spot& s : spots) {
      const double bad = Badness(BoxOf(l, s.at, s.h, s.v));
      if (bad < least - 1e-6) {
        least = bad;
        best = &s;
      }
    }
    Put(l, best->at, best->h, best->v, true);
  }

  // Inside the polygon (a zone, a room), near one of its corners, where it is least bad: the first
  // of the label's forms (longest first) that fits cleanly somewhere, else the least bad spot of
  // the last form.
  void PlaceInside(std::span<const Vec2> polygon, const std::vector<Label>& forms) {
    const Box area = BoundsOf(polygon);
    const double step = 0.2, inset = 0.04;
    for (std::size_t f = 0; f < forms.size(); ++f) {
      const Label& l = forms[f];
      const Box size = BoxOf(l, Vec2::Zero(), plot::HAlign::kLeft, plot::VAlign::kBottom);
      const double w = size.x1 - size.x0, h = size.y1 - size.y0;
      double least = 1e300;
      Vec2 best(area.x0 + inset, area.y0 + inset);
      for (double y = area.y0 + inset; y + h <= area.y1 - inset + 1e-9; y += step) {
        for (double x = area.x0 + inset; x + w <= area.x1 - inset + 1e-9; x += step) {
          const Box b{x, y, x + w, y + h};
          bool inside = true;
          for (const Vec2& c :
               {Vec2(b.x0, b.y0), Vec2(b.x1, b.y0), Vec2(b.x0, b.y1), Vec2(b.x1, b.y1)}) {
            inside = inside && map::PolygonContains(polygon, c);
          }
          if (!inside) continue;
          // Near a corner of the area, so that the label reads as the outline's.
          const double corner =
              std::min(x - area.x0, area.x1 - (x + w)) + std::min(y - area.y0, area.y1 - (y + h));
          const double bad = Badness(b) + 0.002 * corner;
          if (bad < least) {
            least = bad;
            best = {x, y};
          }
        }
      }
      if (least < 0.05 || (f + 1 == forms.size() && least < 1e299)) {
        Put(l, best, plot::HAlign::kLeft, plot::VAlign::kBottom, true);
        return;
      }
    }
  }

  const map::WorldMap& world_;
  const map::Facility& facility_;
  controller::VehicleGeometry footprint_;
  std::unique_ptr<plot::Figure> fig_;
  plot::Axes* ax_ = nullptr;
  Box view_;
  double s_ = 1.0;
  double px_per_m_ = 40.0;
  std::vector<int> sums_;
  std::vector<Box> labels_;  // placed labels
  std::vector<Box> avoid_;   // places and the route: labels should not cover them
  std::vector<std::pair<std::string, Vec2>> time_marks_;
};

WardPicture::WardPicture(const map::WorldMap& world, const controller::VehicleGeometry& footprint,
                         int width_px)
    : impl_(std::make_unique<Impl>(world, footprint, width_px)) {}
WardPicture::~WardPicture() = default;

void WardPicture::Legend(bool ends, bool route, bool sections) {
  impl_->Legend(ends, route, sections);
}
void WardPicture::DrawFloor() { impl_->DrawFloor(); }
void WardPicture::DrawIsns() { impl_->DrawIsns(); }
void WardPicture::DrawZones() { impl_->DrawZones(); }
void WardPicture::DrawSections(const std::vector<Section>& sections) {
  impl_->DrawSections(sections);
}
void WardPicture::DrawObserved() { impl_->DrawObserved(); }
void WardPicture::DrawSolid() { impl_->DrawSolid(); }
void WardPicture::DrawPlaces() { impl_->DrawPlaces(); }
void WardPicture::DrawRoute(std::span<const Pose2> route, std::span<const Vec2> trajectory,
                            double sample_time) {
  impl_->DrawRoute(route, trajectory, sample_time);
}
void WardPicture::DrawTrack(const std::string& label, const std::vector<Pose2>& poses, double dt,
                            double length, double width, Color color) {
  impl_->DrawTrack(label, poses, dt, length, width, color);
}
void WardPicture::DrawObstacleTrack(const std::vector<controller::ConvexPolygon>& outlines,
                                    Color color) {
  impl_->DrawObstacleTrack(outlines, color);
}
void WardPicture::DrawEnds(const Pose2& start, const Pose2& goal, bool ok) {
  impl_->DrawEnds(start, goal, ok);
}
void WardPicture::SetTitles(const std::string& figure, const std::string& axes) {
  impl_->SetTitles(figure, axes);
}
void WardPicture::DrawLabels(const std::vector<std::string>& emphasised) {
  impl_->DrawLabels(emphasised);
}
void WardPicture::Save(const std::string& path) { impl_->Save(path); }

void WriteFleetFigure(const runs::FleetRunResult& run, const std::string& path) {
  const runs::Scenario& sc = run.scenario;
  const map::Facility facility =
      sc.facility_path.empty() ? map::DefaultFacility() : map::LoadFacility(sc.facility_path);
  const map::WorldMap world(facility);
  WardPicture picture(world, controller::Spec(controller::RobotKind::kBed).geometry, 3000);
  std::vector<std::vector<Pose2>> tracks(sc.robots.size());
  for (const runs::FleetFrame& frame : run.frames) {
    for (std::size_t i = 0; i < frame.robots.size() && i < tracks.size(); ++i) {
      const controller::State& x = frame.robots[i];
      tracks[i].push_back({x[0], x[1], x[2]});
    }
  }
  const double dt = sc.controller.sample_time;
  // The legend first (its entries are the robots), then the floor under the tracks.
  std::vector<std::string> labels;
  for (const runs::FleetRobotSummary& r : run.summary.robots) {
    char label[160];
    std::snprintf(label, sizeof label, "%s (%s): %s in %.1f s", r.id.c_str(), r.kind.c_str(),
                  r.reached ? "arrived" : "did not arrive", r.time_to_goal);
    labels.push_back(label);
  }
  picture.DrawFloor();
  picture.DrawZones();
  picture.DrawSolid();
  picture.DrawPlaces();
  for (std::size_t i = 0; i < tracks.size(); ++i) {
    const runs::FleetRobotSummary& r = run.summary.robots[i];
    const controller::VehicleGeometry& g =
        controller::Spec(controller::ParseRobotKind(r.kind)).geometry;
    picture.DrawTrack(labels[i], tracks[i], dt, g.length, g.width, plot::Color::Series(i));
  }
  if (!sc.obstacles.empty()) {
    std::vector<controller::ConvexPolygon> every;
    const std::size_t step = std::max<std::size_t>(1, std::lround(kTrackFootprintEvery / dt));
    for (std::size_t f = 0; f < run.frames.size(); f += step) {
      for (const controller::ConvexPolygon& o : run.frames[f].obstacles) every.push_back(o);
    }
    picture.DrawObstacleTrack(every, plot::Color::DarkGrey());
  }
  const runs::FleetRunSummary& s = run.summary;
  char axes_title[512];
  std::snprintf(axes_title, sizeof axes_title,
                "%d of %d arrived in %.1f s, %d collisions, least clearance robots %s, people %s, "
                "walls %s; footprints every %.0f s (thick: at the end), people and objects grey",
                s.goals_reached, s.goals_total, s.time, s.collisions,
                controller::FormatFixedOrDash(s.min_clearance_robots, 2, " m").c_str(),
                controller::FormatFixedOrDash(s.min_clearance_people, 2, " m").c_str(),
                controller::FormatFixedOrDash(s.min_clearance_walls, 2, " m").c_str(),
                kTrackFootprintEvery);
  picture.SetTitles("fleet scenario " + sc.name + " on " + facility.name, axes_title);
  picture.DrawLabels({});
  picture.Save(path);
}

}  // namespace wardfleet::figures
