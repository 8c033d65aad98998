// `map places`, `route` and `map render` (docs/cli.md): what a person uses to look at the facility,
// the map and the routes the planner finds in it.

#include "map_commands.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <numbers>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

#include "wardfleet/controller/settings.hpp"
#include "wardfleet/map/facility.hpp"
#include "wardfleet/map/grid.hpp"
#include "wardfleet/map/world_map.hpp"
#include "wardfleet/planner/planner.hpp"
#include "wardfleet/planner/trajectory.hpp"
#include "wardfleet/sim/plot.hpp"

namespace wardfleet::server {

namespace {

namespace fs = std::filesystem;
namespace plot = sim::plot;

using controller::Pose2;
using controller::Vec2;
using plot::Color;
using Clock = std::chrono::steady_clock;

constexpr double kDeg = 180.0 / std::numbers::pi;

// An error in writing results, as opposed to bad input.
struct OutputError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

double MsSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

void PrintError(const std::string& message) {
  std::fprintf(stderr, "wardfleet: error: %s\n", message.c_str());
}

// The facility file named on the command line, or the built-in ward. Throws std::invalid_argument
// ("FILE:LINE: what") for a bad file.
map::Facility LoadOrDefault(const std::string& file) {
  return file.empty() ? map::DefaultFacility() : map::LoadFacility(file);
}

// --- Places and poses on the command line -------------------------------------------------------

std::string Lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

// Edit distance (insertions, deletions, substitutions), case-insensitive.
std::size_t EditDistance(std::string_view a_in, std::string_view b_in) {
  const std::string a = Lower(a_in), b = Lower(b_in);
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t above = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = above;
    }
  }
  return row[b.size()];
}

// The facility's place names nearest to `name`: up to three, nearest first (names containing
// what was typed count as nearest).
std::vector<std::string> ClosestPlaces(const map::Facility& facility, std::string_view name) {
  struct Candidate {
    std::size_t distance;
    std::string name;
  };
  std::vector<Candidate> all;
  const std::string typed = Lower(name);
  for (const map::Place& p : facility.places) {
    const bool contains = !typed.empty() && Lower(p.name).find(typed) != std::string::npos;
    all.push_back({contains ? 0 : EditDistance(name, p.name), p.name});
  }
  std::stable_sort(all.begin(), all.end(), [](const Candidate& a, const Candidate& b) {
    return a.distance != b.distance ? a.distance < b.distance : a.name < b.name;
  });
  std::vector<std::string> out;
  for (std::size_t i = 0; i < all.size() && i < 3; ++i) out.push_back(all[i].name);
  return out;
}

std::string_view Trim(std::string_view s) {
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front()))) s.remove_prefix(1);
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.remove_suffix(1);
  return s;
}

std::optional<double> ParseNumber(std::string_view text) {
  std::string_view s = Trim(text);
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  if (s.empty()) return std::nullopt;
  double v = 0.0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || end != s.data() + s.size() || !std::isfinite(v)) return std::nullopt;
  return v;
}

// One end of a route as given on the command line.
struct Endpoint {
  std::string text;   // as typed
  std::string place;  // the place's name; empty for a pose
  Pose2 pose;
};

// FROM or TO: a place name, or a pose X,Y,HEADING_DEG (anything with a comma is a pose). Throws
// std::invalid_argument naming what is wrong: an unknown place (with the closest names) or a
// malformed pose.
Endpoint ResolveEndpoint(const map::Facility& facility, const std::string& text,
                         const char* which) {
  Endpoint e;
  e.text = text;
  const std::string quoted = std::string(which) + " '" + text + "'";
  if (text.find(',') != std::string::npos) {
    std::vector<std::string_view> fields;
    std::string_view rest = text;
    for (;;) {
      const std::size_t comma = rest.find(',');
      fields.push_back(rest.substr(0, comma));
      if (comma == std::string_view::npos) break;
      rest.remove_prefix(comma + 1);
    }
    const std::string form =
        "a pose is X,Y,HEADING_DEG: three numbers, metres and degrees, e.g. "
        "12.5,17.3,90";
    if (fields.size() != 3) {
      throw std::invalid_argument("malformed pose " + quoted + ": " +
                                  std::to_string(fields.size()) + " fields; " + form);
    }
    std::array<double, 3> v{};
    const char* names[] = {"X", "Y", "HEADING_DEG"};
    for (std::size_t i = 0; i < 3; ++i) {
      const std::optional<double> n = ParseNumber(fields[i]);
      if (!n) {
        throw std::invalid_argument("malformed pose " + quoted + ": " + names[i] + " '" +
                                    std::string(Trim(fields[i])) + "' is not a finite number; " +
                                    form);
      }
      v[i] = *n;
    }
    e.pose = {v[0], v[1], std::remainder(v[2] / kDeg, 2.0 * std::numbers::pi)};
    return e;
  }
  if (const map::Place* p = facility.FindPlace(text)) {
    e.place = p->name;
    e.pose = p->pose;
    return e;
  }
  std::string message = "unknown place " + quoted + " in facility '" + facility.name + "'";
  const std::vector<std::string> closest = ClosestPlaces(facility, text);
  if (!closest.empty()) {
    message += "; closest: ";
    for (std::size_t i = 0; i < closest.size(); ++i) message += (i ? ", " : "") + closest[i];
  }
  message += " (`wardfleet map places` lists them; a pose is written X,Y,HEADING_DEG)";
  throw std::invalid_argument(message);
}

planner::Footprint FootprintOf(const std::string& robot) {
  if (robot == "bed") return planner::Footprint::Bed();
  if (robot == "cart") return planner::Footprint::Cart();
  throw std::invalid_argument("unknown robot '" + robot + "' (bed or cart)");
}

// --- Planning -----------------------------------------------------------------------------------

struct Planned {
  planner::Route route;
  planner::Trajectory trajectory;  // empty unless the route is ok
  double roadmap_build_ms = 0.0;
  double plan_time_ms = 0.0;
  std::size_t milestones = 0;
};

// Builds the planner on the map's grid (the roadmap: the expensive part), plans once and
// time-parameterises the route.
Planned PlanRoute(const map::WorldMap& world, const planner::Footprint& footprint,
                  const Pose2& start, const Pose2& goal, std::uint32_t seed) {
  Planned out;
  planner::SeedOmpl(seed);
  const Clock::time_point t_build = Clock::now();
  planner::RoutePlanner route_planner(world.grid(), footprint, planner::PlannerSettings{},
                                      planner::KeyPoses(world.facility(), footprint));
  out.roadmap_build_ms = MsSince(t_build);
  out.milestones = route_planner.RoadmapMilestones();
  const Clock::time_point t_plan = Clock::now();
  out.route = route_planner.Plan(start, goal);
  out.plan_time_ms = MsSince(t_plan);
  if (out.route.ok()) {
    const planner::SpeedSettings speed{};
    out.trajectory =
        planner::TimeParameterise(out.route.poses,
                                  controller::VehicleGeometry{.l_f = footprint.l_f,
                                                              .l_r = footprint.l_r,
                                                              .length = footprint.length,
                                                              .width = footprint.width},
                                  speed, planner::FacilitySpeedLimit(world.facility(), speed));
  }
  return out;
}

nlohmann::json PoseJson(const Pose2& p) { return nlohmann::json::array({p.x, p.y, p.heading}); }

// --- Drawing ------------------------------------------------------------------------------------

using Points = std::vector<std::array<double, 2>>;

Points ToPoints(std::span<const Vec2> vs) {
  Points out;
  out.reserve(vs.size());
  for (const Vec2& v : vs) out.push_back({v.x(), v.y()});
  return out;
}

struct Box {
  double x0 = 0.0, y0 = 0.0, x1 = 0.0, y1 = 0.0;
  bool Overlaps(const Box& o) const { return x0 < o.x1 && o.x0 < x1 && y0 < o.y1 && o.y0 < y1; }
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

bool InsidePolygon(std::span<const Vec2> polygon, const Vec2& p) {
  bool inside = false;
  for (std::size_t i = 0, j = polygon.size() - 1; i < polygon.size(); j = i++) {
    const Vec2& a = polygon[i];
    const Vec2& b = polygon[j];
    if ((a.y() > p.y()) != (b.y() > p.y()) &&
        p.x() < (b.x() - a.x()) * (p.y() - a.y()) / (b.y() - a.y()) + a.x()) {
      inside = !inside;
    }
  }
  return inside;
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

constexpr Color kWall = Color::Hex(0x303030);
constexpr Color kFixture = Color::Hex(0x5C4630);
constexpr Color kClosedDoor = Color::Hex(0x9B1C1C);
constexpr Color kRoom = Color::Hex(0xF4EEDC);
constexpr Color kRoomText = Color::Hex(0x7A6640);
constexpr Color kSlow = Color::Hex(0xB8860B);
constexpr Color kZone = Color::Hex(0x8A8A8A);
constexpr Color kIsn = Color::Hex(0x2B83BA);
constexpr Color kRoute = Color::Vermillion();
constexpr Color kObserved = Color::Hex(0xE7298A);

// The map picture: everything recorded on one Axes in metres; the labels are placed after a first
// layout, when the scale (pixels per metre) is known, so that they can be kept off each other.
class WardPicture {
 public:
  WardPicture(const map::WorldMap& world, const planner::Footprint& footprint, int width_px)
      : world_(world), facility_(world.facility()), footprint_(footprint) {
    view_ = BoundsOf(facility_.outline);
    for (const map::Wall& w : facility_.walls) {
      const Box b = BoundsOf(w.points);
      view_ = {std::min(view_.x0, b.x0), std::min(view_.y0, b.y0), std::max(view_.x1, b.x1),
               std::max(view_.y1, b.y1)};
    }
    view_ = {view_.x0 - 0.8, view_.y0 - 0.8, view_.x1 + 0.8, view_.y1 + 0.8};
    // The plot box takes the width less the margins; the height follows the floor's shape, plus
    // the title, the legend rows above the plot and the axis labels below it.
    const double plot_w = 0.94 * width_px;
    const double height = plot_w * (view_.y1 - view_.y0) / (view_.x1 - view_.x0) + 0.16 * width_px;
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
  }

  void DrawFloor() {
    ax_->Polygon(ToPoints(facility_.outline),
                 {.fill = Color::White(), .stroke = Color::Grey(), .stroke_width = 1.0});
    bool first = true;
    for (const map::Area& room : facility_.rooms) {
      ax_->Polygon(
          ToPoints(room.polygon),
          {.fill = kRoom, .stroke = kRoom, .stroke_width = 0.0, .label = first ? "room" : ""});
      first = false;
    }
  }

  void DrawZones() {
    bool first_slow = true, first_other = true;
    for (const map::Area& zone : facility_.zones) {
      const bool slow = zone.speed_limit.has_value();
      std::string label;
      if (slow && first_slow) label = "slow zone (its speed limit)";
      if (!slow && first_other) label = "zone without a limit of its own (corridor)";
      (slow ? first_slow : first_other) = false;
      ax_->Polygon(ToPoints(zone.polygon),
                   {.fill = slow ? Color::Yellow().WithAlpha(0.16) : Color::White().WithAlpha(0.0),
                    .stroke = slow ? kSlow : kZone,
                    .stroke_width = slow ? 2.0 : 1.0,
                    .dash = slow ? plot::Dash::kDashed : plot::Dash::kDotted,
                    .label = label});
    }
  }

  void DrawIsns() {
    std::vector<double> xs, ys;
    bool first = true;
    for (const map::IsnMount& isn : facility_.isns) {
      ax_->Polygon(ToPoints(isn.FloorCoverage()),
                   {.fill = Color::SkyBlue().WithAlpha(0.07),
                    .stroke = kIsn.WithAlpha(0.35),
                    .stroke_width = 0.6,
                    .label = first ? "floor an ISN sees (overlaps darker)" : ""});
      first = false;
      xs.push_back(isn.position.x());
      ys.push_back(isn.position.y());
    }
    if (!xs.empty()) {
      ax_->Scatter(xs, ys,
                   {.color = kIsn, .radius = 3.0, .shape = plot::Marker::kCross, .label = "ISN"});
    }
  }

  // The grid's observed layer (what the ISNs saw occupied), as runs of cells along x. A fresh map
  // has none; the legend says so.
  void DrawObserved() {
    const map::DistanceGrid& g = world_.grid();
    std::size_t cells = 0;
    std::vector<Points> runs;
    for (int iy = 0; iy < g.size_y(); ++iy) {
      for (int ix = 0; ix < g.size_x();) {
        if (!g.ObservedOccupied(ix, iy)) {
          ++ix;
          continue;
        }
        const int start = ix;
        while (ix < g.size_x() && g.ObservedOccupied(ix, iy)) ++ix;
        cells += static_cast<std::size_t>(ix - start);
        const double x0 = g.origin().x() + start * g.resolution();
        const double x1 = g.origin().x() + ix * g.resolution();
        const double y0 = g.origin().y() + iy * g.resolution();
        const double y1 = y0 + g.resolution();
        runs.push_back({{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}});
      }
    }
    const std::string label =
        "observed occupied (" + std::to_string(cells) + (cells == 1 ? " cell)" : " cells)");
    const plot::PolygonStyle style{
        .fill = kObserved.WithAlpha(0.85), .stroke = kObserved, .stroke_width = 0.0};
    plot::PolygonStyle labelled = style;
    labelled.label = label;
    ax_->Polygon(Points{}, labelled);  // the legend entry, also when there is nothing to draw
    for (const Points& r : runs) ax_->Polygon(r, style);
  }

  void DrawSolid() {
    const plot::PolygonStyle wall{.fill = kWall, .stroke = kWall, .stroke_width = 0.5};
    plot::PolygonStyle labelled = wall;
    labelled.label = "wall";
    bool first = true;
    for (const controller::ConvexPolygon& piece : facility_.SolidPieces()) {
      ax_->Polygon(ToPoints(piece.vertices()), first ? labelled : wall);
      first = false;
    }
    first = true;
    for (const map::Fixture& f : facility_.fixtures) {
      ax_->Polygon(ToPoints(f.polygon), {.fill = kFixture,
                                         .stroke = kFixture,
                                         .stroke_width = 0.5,
                                         .label = first ? "fixture (counter, shelves)" : ""});
      first = false;
    }
    first = true;
    for (const map::Door& d : facility_.doors) {
      if (d.open) continue;
      const Vec2 axis = facility_.DoorAxis(d);
      const double heading = std::atan2(axis.y(), axis.x());
      const auto corners = plot::OrientedRectangle(d.position.x(), d.position.y(), heading, d.width,
                                                   WallThicknessAt(d.position) + 0.04);
      ax_->Polygon(corners, {.fill = kClosedDoor,
                             .stroke = kClosedDoor,
                             .stroke_width = 0.5,
                             .label = first ? "closed door (a wall for robots)" : ""});
      first = false;
      doors_.push_back(&d);
    }
  }

  void DrawPlaces() {
    std::vector<map::PlaceKind> labelled;
    for (const map::Place& p : facility_.places) {
      const Color c = KindColor(p.kind);
      std::string label;
      if (std::find(labelled.begin(), labelled.end(), p.kind) == labelled.end()) {
        labelled.push_back(p.kind);
        label = std::string(map::ToString(p.kind));
      }
      DrawFootprint(p.pose, c, c.WithAlpha(0.12), 1.6, label);
      DrawHeadingArrow(p.pose, c);
    }
  }

  // The route as a line, the footprint every ~2 m along it (and at both ends), the two ends.
  void DrawRoute(const planner::Route& route) {
    if (route.poses.empty()) return;
    std::vector<double> xs, ys;
    for (const Pose2& p : route.poses) {
      xs.push_back(p.x);
      ys.push_back(p.y);
    }
    bool first = true;
    for (const Pose2& p : Every(route.poses, 2.0)) {
      DrawFootprint(p, kRoute.WithAlpha(0.8), kRoute.WithAlpha(0.05), 1.0,
                    first ? "footprint every 2 m, tick at its front" : "");
      const Vec2 front =
          Vec2(p.x, p.y) + 0.5 * footprint_.length * Vec2(std::cos(p.heading), std::sin(p.heading));
      const Vec2 inner = Vec2(p.x, p.y) + (0.5 * footprint_.length - 0.3) *
                                              Vec2(std::cos(p.heading), std::sin(p.heading));
      ax_->Line(std::vector<double>{inner.x(), front.x()},
                std::vector<double>{inner.y(), front.y()},
                {.color = kRoute.WithAlpha(0.8), .width = 1.5});
      first = false;
    }
    ax_->Line(xs, ys, {.color = kRoute, .width = 3.0, .label = "route (reference point)"});
  }

  // Start and goal of a route request, whatever came of it.
  void DrawEnds(const Pose2& start, const Pose2& goal, bool ok) {
    ax_->Scatter(std::vector<double>{start.x}, std::vector<double>{start.y},
                 {.color = Color::Green(), .radius = 7.0, .label = "start"});
    ax_->Scatter(std::vector<double>{goal.x}, std::vector<double>{goal.y},
                 {.color = ok ? kRoute : Color::Red(),
                  .radius = 7.0,
                  .shape = plot::Marker::kSquare,
                  .label = "goal"});
    if (!ok) {
      for (const Pose2* p : {&start, &goal}) {
        DrawFootprint(*p, Color::Red(), Color::Red().WithAlpha(0.15), 2.0, "");
      }
    }
  }

  void SetTitles(const std::string& figure, const std::string& axes) {
    fig_->SetTitle(figure);
    ax_->SetTitle(axes);
  }

  // The labels, after everything else is recorded: rooms, zones, closed doors, places. Each gets
  // a translucent white box behind it and is kept off the labels before it where possible.
  void DrawLabels(const std::vector<std::string>& route_place_names) {
    fig_->Layout();
    const auto p0 = ax_->ToPixel(0.0, 0.0);
    const auto p1 = ax_->ToPixel(1.0, 0.0);
    px_per_m_ = std::abs(p1[0] - p0[0]);
    // What labels should not cover: the places' footprints.
    for (const map::Place& p : facility_.places) {
      const auto c = plot::OrientedRectangle(p.pose.x, p.pose.y, p.pose.heading, footprint_.length,
                                             footprint_.width);
      Box b{1e300, 1e300, -1e300, -1e300};
      for (const auto& v : c) {
        b = {std::min(b.x0, v[0]), std::min(b.y0, v[1]), std::max(b.x1, v[0]),
             std::max(b.y1, v[1])};
      }
      taken_.push_back(b);
    }
    for (const map::Area& room : facility_.rooms) {
      const Box b = BoundsOf(room.polygon);
      const double size = 10.5 * s_;
      // The room's name in its upper left corner (beds stand in the middle of the rooms).
      const Vec2 corner(b.x0 + 0.15, b.y1 - 0.12);
      if (InsidePolygon(room.polygon, corner)) {
        PutLabel(room.name, corner, size, kRoomText, plot::HAlign::kLeft, plot::VAlign::kTop,
                 false);
      } else {
        const Vec2 c = Centroid(room.polygon);
        PutLabel(room.name, c, size, kRoomText, plot::HAlign::kCenter, plot::VAlign::kMiddle,
                 false);
      }
    }
    for (const map::Area& zone : facility_.zones) {
      const Box b = BoundsOf(zone.polygon);
      if (zone.speed_limit) {
        char text[96];
        std::snprintf(text, sizeof text, "%s: %.1f m/s", zone.name.c_str(), *zone.speed_limit);
        PutLabel(text, Vec2(b.x0 + 0.12, b.y0 + 0.1), 9.0 * s_, kSlow.WithAlpha(1.0),
                 plot::HAlign::kLeft, plot::VAlign::kBottom, true);
      } else {
        // Corridors: the name along the middle, at the end of the long side with room for it.
        const bool wide = b.x1 - b.x0 >= b.y1 - b.y0;
        const Vec2 at =
            wide ? Vec2(b.x1 - 0.3, 0.5 * (b.y0 + b.y1)) : Vec2(0.5 * (b.x0 + b.x1), b.y1 - 0.8);
        PutLabel(zone.name, at, 9.0 * s_, kZone,
                 wide ? plot::HAlign::kRight : plot::HAlign::kCenter, plot::VAlign::kMiddle, false);
      }
    }
    for (const map::Door* d : doors_) {
      PlaceLabel(d->name + " (closed)", Vec2(d->position.x(), d->position.y()), 0.3, 0.3, 8.5 * s_,
                 kClosedDoor);
    }
    for (const map::Place& p : facility_.places) {
      const auto c = plot::OrientedRectangle(p.pose.x, p.pose.y, p.pose.heading, footprint_.length,
                                             footprint_.width);
      double hx = 0.0, hy = 0.0;
      for (const auto& v : c) {
        hx = std::max(hx, std::abs(v[0] - p.pose.x));
        hy = std::max(hy, std::abs(v[1] - p.pose.y));
      }
      const bool on_route = std::find(route_place_names.begin(), route_place_names.end(), p.name) !=
                            route_place_names.end();
      const Color c0 = KindColor(p.kind);
      PlaceLabel(p.name, Vec2(p.pose.x, p.pose.y), hx, hy, (on_route ? 11.0 : 9.5) * s_,
                 Color{0.6 * c0.r, 0.6 * c0.g, 0.6 * c0.b, 1.0});
    }
  }

  // Throws std::runtime_error naming the path when it cannot be written.
  void Save(const std::string& path) { fig_->SavePng(path); }

 private:
  static Vec2 Centroid(std::span<const Vec2> polygon) {
    Vec2 c = Vec2::Zero();
    for (const Vec2& v : polygon) c += v;
    return c / static_cast<double>(polygon.size());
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

  void DrawFootprint(const Pose2& p, Color stroke, Color fill, double width,
                     const std::string& label) {
    ax_->Polygon(plot::OrientedRectangle(p.x, p.y, p.heading, footprint_.length, footprint_.width),
                 {.fill = fill, .stroke = stroke, .stroke_width = width, .label = label});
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

  // Poses along the route every `spacing` metres of the reference point's path (the heading
  // interpolated the shorter way, as the planner validated it), and the last one.
  static std::vector<Pose2> Every(const std::vector<Pose2>& poses, double spacing) {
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
    if (along > next - spacing + 0.5 || out.size() == 1) out.push_back(poses.back());
    return out;
  }

  // Text width estimate (DejaVu Sans averages about 0.6 em for names like these).
  Box TextBox(const std::string& text, const Vec2& at, double size_px, plot::HAlign h,
              plot::VAlign v) const {
    const double w = (0.6 * size_px * static_cast<double>(text.size()) + 0.4 * size_px) / px_per_m_;
    const double ht = 1.25 * size_px / px_per_m_;
    double x0 = at.x() - 0.2 * size_px / px_per_m_;
    if (h == plot::HAlign::kCenter) x0 = at.x() - 0.5 * w;
    if (h == plot::HAlign::kRight) x0 = at.x() - w + 0.2 * size_px / px_per_m_;
    double y0 = at.y() - 0.25 * size_px / px_per_m_;  // kBottom: the baseline
    if (v == plot::VAlign::kMiddle) y0 = at.y() - 0.5 * ht;
    if (v == plot::VAlign::kTop) y0 = at.y() - ht + 0.1 * size_px / px_per_m_;
    return {x0, y0, x0 + w, y0 + ht};
  }

  void PutLabel(const std::string& text, const Vec2& at, double size_px, Color color,
                plot::HAlign h, plot::VAlign v, bool backdrop) {
    const Box b = TextBox(text, at, size_px, h, v);
    if (backdrop) {
      ax_->Polygon(Points{{b.x0, b.y0}, {b.x1, b.y0}, {b.x1, b.y1}, {b.x0, b.y1}},
                   {.fill = Color::White().WithAlpha(0.7), .stroke_width = 0.0});
    }
    ax_->Text(at.x(), at.y(), text, {.color = color, .size = size_px, .halign = h, .valign = v});
    taken_.push_back(b);
  }

  // A label beside a thing of half-extents (hx, hy) at `centre`: right, left, below or above it,
  // whichever covers no other label or place and lies where the map is most open.
  void PlaceLabel(const std::string& text, const Vec2& centre, double hx, double hy, double size_px,
                  Color color) {
    const double gap = 0.12;
    struct Option {
      Vec2 at;
      plot::HAlign h;
      plot::VAlign v;
    };
    const Option options[] = {
        {centre + Vec2(hx + gap, 0.0), plot::HAlign::kLeft, plot::VAlign::kMiddle},
        {centre - Vec2(hx + gap, 0.0), plot::HAlign::kRight, plot::VAlign::kMiddle},
        {centre - Vec2(0.0, hy + gap), plot::HAlign::kCenter, plot::VAlign::kTop},
        {centre + Vec2(0.0, hy + gap), plot::HAlign::kCenter, plot::VAlign::kBottom},
    };
    const map::DistanceGrid& g = world_.grid();
    double best_score = -1e300;
    const Option* best = &options[0];
    for (const Option& o : options) {
      const Box b = TextBox(text, o.at, size_px, o.h, o.v);
      double overlap = 0.0;
      for (const Box& t : taken_) {
        if (!b.Overlaps(t)) continue;
        overlap += (std::min(b.x1, t.x1) - std::max(b.x0, t.x0)) *
                   (std::min(b.y1, t.y1) - std::max(b.y0, t.y0));
      }
      // Clearance from walls at the box's corners and centre: labels on walls are hard to read.
      double open = 1e300;
      for (const Vec2& q : {Vec2(b.x0, b.y0), Vec2(b.x1, b.y0), Vec2(b.x0, b.y1), Vec2(b.x1, b.y1),
                            Vec2(0.5 * (b.x0 + b.x1), 0.5 * (b.y0 + b.y1))}) {
        open = std::min(open, g.Distance(q));
      }
      const bool inside =
          b.x0 >= view_.x0 && b.x1 <= view_.x1 && b.y0 >= view_.y0 && b.y1 <= view_.y1;
      const double score = std::min(open, 0.5) - 10.0 * overlap - (inside ? 0.0 : 100.0);
      if (score > best_score + 1e-9) {
        best_score = score;
        best = &o;
      }
    }
    PutLabel(text, best->at, size_px, color, best->h, best->v, true);
  }

  const map::WorldMap& world_;
  const map::Facility& facility_;
  planner::Footprint footprint_;
  std::unique_ptr<plot::Figure> fig_;
  plot::Axes* ax_ = nullptr;
  Box view_;
  double s_ = 1.0;
  double px_per_m_ = 40.0;
  std::vector<Box> taken_;
  std::vector<const map::Door*> doors_;
};

// Creates the output's folder and checks that the file can be written, before the expensive work.
void CheckWritable(const fs::path& path) {
  std::error_code ec;
  if (path.has_parent_path()) {
    fs::create_directories(path.parent_path(), ec);
    if (ec) {
      throw OutputError("cannot write " + path.string() + ": cannot create " +
                        path.parent_path().string() + ": " + ec.message());
    }
  }
  const bool existed = fs::exists(path, ec);
  {
    std::ofstream probe(path, std::ios::app | std::ios::binary);
    if (!probe) {
      throw OutputError("cannot write " + path.string() + ": " +
                        std::generic_category().message(errno));
    }
  }
  if (!existed) fs::remove(path, ec);
}

}  // namespace

// --- map places ---------------------------------------------------------------------------------

int MapPlaces(const std::string& facility_file, bool json) {
  map::Facility facility;
  try {
    facility = LoadOrDefault(facility_file);
  } catch (const std::invalid_argument& e) {
    PrintError(e.what());
    return kExitBadInput;
  }
  if (json) {
    nlohmann::json places = nlohmann::json::array();
    for (const map::Place& p : facility.places) {
      places.push_back({{"name", p.name},
                        {"kind", std::string(map::ToString(p.kind))},
                        {"x", p.pose.x},
                        {"y", p.pose.y},
                        {"heading", p.pose.heading},
                        {"room", p.room}});
    }
    std::cout << nlohmann::json{{"facility", facility.name}, {"places", places}}.dump() << '\n';
    return 0;
  }
  std::printf("%-22s %-15s %9s %9s %12s  %s\n", "name", "kind", "x [m]", "y [m]", "heading_deg",
              "room");
  for (const map::Place& p : facility.places) {
    std::printf("%-22s %-15s %9.3f %9.3f %12.1f  %s\n", p.name.c_str(),
                std::string(map::ToString(p.kind)).c_str(), p.pose.x, p.pose.y,
                p.pose.heading * kDeg, p.room.empty() ? "-" : p.room.c_str());
  }
  std::printf("%zu places in %s (%s)\n", facility.places.size(), facility.name.c_str(),
              facility.source.c_str());
  return 0;
}

// --- route --------------------------------------------------------------------------------------

int Route(const RouteOptions& options) {
  map::Facility facility;
  Endpoint from, to;
  planner::Footprint footprint;
  try {
    facility = LoadOrDefault(options.facility_file);
    from = ResolveEndpoint(facility, options.from, "FROM");
    to = ResolveEndpoint(facility, options.to, "TO");
    footprint = FootprintOf(options.robot);
  } catch (const std::invalid_argument& e) {
    PrintError(e.what());
    return kExitBadInput;
  }

  Planned planned;
  double map_build_ms = 0.0;
  try {
    const Clock::time_point t_map = Clock::now();
    const map::WorldMap world(facility);
    map_build_ms = MsSince(t_map);
    planned = PlanRoute(world, footprint, from.pose, to.pose, options.seed);
  } catch (const std::invalid_argument& e) {
    PrintError(e.what());
    return kExitBadInput;
  }
  const planner::Route& r = planned.route;
  const double duration = planned.trajectory.duration();

  if (options.json) {
    nlohmann::json path = nlohmann::json::array();
    for (const Pose2& p : r.poses) path.push_back(PoseJson(p));
    nlohmann::json j{{"status", planner::ToString(r.status)},
                     {"from", from.text},
                     {"to", to.text},
                     {"from_pose", PoseJson(from.pose)},
                     {"to_pose", PoseJson(to.pose)},
                     {"robot", options.robot},
                     {"facility", facility.name},
                     {"seed", options.seed},
                     {"length", r.length},
                     {"min_clearance", r.min_clearance},
                     {"duration", duration},
                     {"plan_time_ms", planned.plan_time_ms},
                     {"roadmap_build_ms", planned.roadmap_build_ms},
                     {"roadmap_milestones", planned.milestones},
                     {"map_build_ms", map_build_ms},
                     {"iterations", r.iterations},
                     {"path", path}};
    if (!r.ok()) j["reason"] = r.reason;
    std::cout << j.dump() << '\n';
  } else {
    std::printf("route %s -> %s: %s (%.1f x %.1f m), facility %s, seed %u\n", from.text.c_str(),
                to.text.c_str(), options.robot.c_str(), footprint.length, footprint.width,
                facility.name.c_str(), options.seed);
    std::printf("status          %s\n", planner::ToString(r.status));
    if (!r.ok()) std::printf("reason          %s\n", r.reason.c_str());
    if (r.ok()) {
      std::printf("length          %.2f m\n", r.length);
      std::printf("min_clearance   %.3f m\n", r.min_clearance);
      std::printf("duration        %.1f s\n", duration);
    }
    std::printf("plan_time_ms    %.1f (%d planner iterations)\n", planned.plan_time_ms,
                r.iterations);
    std::printf("roadmap         %.0f ms to build, %zu milestones (the map: %.0f ms)\n",
                planned.roadmap_build_ms, planned.milestones, map_build_ms);
    if (r.ok()) {
      std::printf("path            %zu poses: x [m], y [m], heading [deg]\n", r.poses.size());
      for (const Pose2& p : r.poses) {
        std::printf("  %9.3f %9.3f %8.1f\n", p.x, p.y, p.heading * kDeg);
      }
    }
  }
  if (!r.ok()) {
    std::fprintf(stderr, "wardfleet: route %s -> %s: %s: %s\n", from.text.c_str(), to.text.c_str(),
                 planner::ToString(r.status), r.reason.c_str());
    return kExitRouteNotOk;
  }
  return 0;
}

// --- map render ---------------------------------------------------------------------------------

int MapRender(const RenderOptions& options) {
  map::Facility facility;
  planner::Footprint footprint;
  std::optional<std::pair<Endpoint, Endpoint>> ends;
  try {
    facility = LoadOrDefault(options.facility_file);
    footprint = FootprintOf(options.robot);
    if (!options.route.empty()) {
      if (options.route.size() != 2) {
        throw std::invalid_argument("--route takes two arguments, FROM and TO");
      }
      ends.emplace(ResolveEndpoint(facility, options.route[0], "FROM"),
                   ResolveEndpoint(facility, options.route[1], "TO"));
    }
  } catch (const std::invalid_argument& e) {
    PrintError(e.what());
    return kExitBadInput;
  }
  try {
    CheckWritable(options.out);
  } catch (const OutputError& e) {
    PrintError(e.what());
    return kExitOutputFailed;
  }

  std::optional<Planned> planned;
  try {
    const map::WorldMap world(facility);
    if (ends)
      planned = PlanRoute(world, footprint, ends->first.pose, ends->second.pose, options.seed);

    WardPicture picture(world, footprint, options.width_px);
    picture.DrawFloor();
    picture.DrawIsns();
    picture.DrawZones();
    picture.DrawObserved();
    picture.DrawSolid();
    picture.DrawPlaces();
    std::vector<std::string> route_places;
    char figure_title[256];
    std::snprintf(figure_title, sizeof figure_title,
                  "%s: %zu rooms, %zu places, %zu ceiling sensors (ISNs); %s footprints "
                  "%.1f x %.1f m, arrow: heading",
                  facility.name.c_str(), facility.rooms.size(), facility.places.size(),
                  facility.isns.size(), options.robot.c_str(), footprint.length, footprint.width);
    std::string axes_title = "the floor at robot height (" + facility.source + ")";
    if (planned) {
      const planner::Route& r = planned->route;
      picture.DrawRoute(r);
      picture.DrawEnds(ends->first.pose, ends->second.pose, r.ok());
      for (const Endpoint* e : {&ends->first, &ends->second}) {
        if (!e->place.empty()) route_places.push_back(e->place);
      }
      char text[512];
      if (r.ok()) {
        std::snprintf(text, sizeof text,
                      "route %s -> %s (%s): %.1f m, least clearance %.2f m, %.0f s at up to "
                      "5 km/h (seed %u)",
                      ends->first.text.c_str(), ends->second.text.c_str(), options.robot.c_str(),
                      r.length, r.min_clearance, planned->trajectory.duration(), options.seed);
      } else {
        std::snprintf(text, sizeof text, "route %s -> %s (%s): %s: %s", ends->first.text.c_str(),
                      ends->second.text.c_str(), options.robot.c_str(), planner::ToString(r.status),
                      r.reason.c_str());
      }
      axes_title = text;
    }
    picture.SetTitles(figure_title, axes_title);
    picture.DrawLabels(route_places);
    try {
      picture.Save(options.out);
    } catch (const std::runtime_error& e) {
      PrintError(e.what());
      return kExitOutputFailed;
    }
  } catch (const std::invalid_argument& e) {
    PrintError(e.what());
    return kExitBadInput;
  }
  std::printf("wrote %s\n", options.out.c_str());
  if (planned && !planned->route.ok()) {
    std::fprintf(stderr, "wardfleet: route %s -> %s: %s: %s\n", ends->first.text.c_str(),
                 ends->second.text.c_str(), planner::ToString(planned->route.status),
                 planned->route.reason.c_str());
    return kExitRouteNotOk;
  }
  return 0;
}

}  // namespace wardfleet::server
