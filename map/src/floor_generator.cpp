#include "wardfleet/map/floor_generator.hpp"

// The floor is a grid of cells, columns west to east and rows south to north: each column and row
// has a size, and each cell is corridor or block. Corridors are the clear floor of their cells;
// each block holds a row of rooms along one corridor side (two rows back to back when corridors
// run on both sides of it and it is deep enough), and is solid (a fixture) where no room fits.
// Every room has walls of its own (a closed loop 0.15 m thick inside its slot, so two rooms side by
// side have 0.3 m between them) and one door onto its corridor. The outer wall is 0.3 m thick on
// the outline. docs/floor-plans.md.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <random>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "wardfleet/controller/checks.hpp"
#include "wardfleet/map/facility.hpp"

namespace wardfleet::map {

namespace {

constexpr double kWall = 0.15;    // room walls
constexpr double kOuter = 0.3;    // the outer wall
constexpr double kDoor = 1.6;     // a bed door
constexpr double kRoomMin = 4.6;  // m along the corridor: a room's least width
constexpr double kDeepest = 7.0;  // m: rooms deeper than this leave the rest of the block solid
constexpr double kAlcoveDepth = 2.0;

// The seed's draws, the same on every standard library (std's distributions are not).
class Draw {
 public:
  explicit Draw(std::uint32_t seed) : rng_(seed) {}
  double Unit() { return static_cast<double>(rng_()) / 4294967296.0; }
  // Uniform in [lo, hi], to 0.1 m.
  double Size(double lo, double hi) {
    const int steps = static_cast<int>(std::lround((hi - lo) * 10.0));
    return lo + 0.1 * static_cast<double>(Index(steps + 1));
  }
  int Index(int n) { return n <= 1 ? 0 : static_cast<int>(rng_() % static_cast<std::uint32_t>(n)); }
  bool Coin() { return (rng_() & 1u) != 0; }
  template <typename T>
  void Shuffle(std::vector<T>& v) {
    for (std::size_t i = v.size(); i > 1; --i) std::swap(v[i - 1], v[Index(static_cast<int>(i))]);
  }

 private:
  std::mt19937 rng_;
};

struct Rect {
  double x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  double w() const { return x1 - x0; }
  double h() const { return y1 - y0; }
};

// The side of a room its door is on, facing its corridor.
enum class Side { kSouth, kEast, kNorth, kWest };

// The outward unit normal of a side (from the room towards its corridor).
void Normal(Side s, double& nx, double& ny) {
  nx = s == Side::kEast ? 1.0 : s == Side::kWest ? -1.0 : 0.0;
  ny = s == Side::kNorth ? 1.0 : s == Side::kSouth ? -1.0 : 0.0;
}

// A layout's cells: one string per row, south first; '#' corridor, '.' block. Column and row
// kinds: 'B' block (sizes from the ranges), 'C' corridor, 'L' a narrow link corridor.
struct Template {
  std::string cols, rows;
  std::vector<std::pair<double, double>> col_sizes, row_sizes;  // for 'B' columns and rows
  std::vector<std::string> cells;
};

Template MakeTemplate(FloorLayout layout, Draw& draw) {
  Template t;
  const std::pair<double, double> edge{6.0, 6.6}, inner{12.0, 16.0};
  switch (layout) {
    case FloorLayout::kRing:
      t.cols = "BCBLBCB";
      t.rows = "BCBCB";
      t.col_sizes = {edge, {}, inner, {}, inner, {}, edge};
      t.row_sizes = {edge, {}, {12.0, 14.0}, {}, edge};
      t.cells = {"...#...", ".#####.", ".#...#.", ".#####.", "......."};
      break;
    case FloorLayout::kCrossing: {
      const bool two = draw.Coin();
      t.cols = two ? "BCBCB" : "BCB";
      t.rows = "BCB";
      t.col_sizes =
          two ? std::vector<std::pair<double, double>>{{12, 18}, {}, {12, 18}, {}, {12, 18}}
              : std::vector<std::pair<double, double>>{{16, 24}, {}, {16, 24}};
      t.row_sizes = {{12.0, 16.0}, {}, {12.0, 16.0}};
      t.cells = two ? std::vector<std::string>{".#.#.", "#####", ".#.#."}
                    : std::vector<std::string>{".#.", "###", ".#."};
      break;
    }
    case FloorLayout::kSpine: {
      t.cols = "BCBCBCB";
      t.rows = "BCB";
      t.col_sizes = {{10, 15}, {}, {10, 15}, {}, {10, 15}, {}, {10, 15}};
      t.row_sizes = {{6.0, 12.0}, {}, {6.0, 12.0}};
      t.cells = {".......", "#######", "......."};
      // Each branch leaves the spine north, south or both ways, and ends at the outer wall.
      for (const int c : {1, 3, 5}) {
        const int way = draw.Index(3);
        if (way != 1) t.cells[2][static_cast<std::size_t>(c)] = '#';
        if (way != 0) t.cells[0][static_cast<std::size_t>(c)] = '#';
      }
      break;
    }
    case FloorLayout::kGrid:
      t.cols = "BCBCBCB";
      t.rows = "BCBCB";
      t.col_sizes = {edge, {}, {10, 14}, {}, {10, 14}, {}, edge};
      t.row_sizes = {edge, {}, {12.0, 14.0}, {}, edge};
      t.cells = {"...#...", ".#####.", ".#.#.#.", ".#####.", "...#..."};
      break;
  }
  return t;
}

std::string Num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3f", std::abs(v) < 5e-4 ? 0.0 : v);
  std::string s(buf);
  while (!s.empty() && s.back() == '0') s.pop_back();
  if (!s.empty() && s.back() == '.') s.pop_back();
  return s;
}

std::string Point(double x, double y) { return "[" + Num(x) + ", " + Num(y) + "]"; }

std::string Polygon(const Rect& r) {
  return "[" + Point(r.x0, r.y0) + ", " + Point(r.x1, r.y0) + ", " + Point(r.x1, r.y1) + ", " +
         Point(r.x0, r.y1) + "]";
}

// A room's slot in a block: the rectangle its walls stand in, the side its door is on, and the
// corridor it opens onto (its cell, for the alcoves' approach).
struct Slot {
  Rect rect;
  Side side = Side::kSouth;
  Rect corridor;
};

double Along(const Slot& s) {
  return s.side == Side::kSouth || s.side == Side::kNorth ? s.rect.w() : s.rect.h();
}

// `r` cut across at `depth` from its `side`: the strip along that side, and the rest.
std::pair<Rect, Rect> Cut(const Rect& r, Side side, double depth) {
  Rect strip = r, rest = r;
  switch (side) {
    case Side::kSouth:
      strip.y1 = rest.y0 = r.y0 + depth;
      break;
    case Side::kNorth:
      strip.y0 = rest.y1 = r.y1 - depth;
      break;
    case Side::kWest:
      strip.x1 = rest.x0 = r.x0 + depth;
      break;
    case Side::kEast:
      strip.x0 = rest.x1 = r.x1 - depth;
      break;
  }
  return {strip, rest};
}

// A point `along` m along a slot's door side from its centre (to the left looking out), `depth` m
// into the room from the corridor face, and the heading into the room.
struct Spot {
  double x, y, heading_deg;
};
Spot SpotIn(const Slot& s, double along, double depth) {
  double nx, ny;
  Normal(s.side, nx, ny);
  const double cx = 0.5 * (s.rect.x0 + s.rect.x1), cy = 0.5 * (s.rect.y0 + s.rect.y1);
  // The corridor face of the slot.
  const double fx = nx > 0 ? s.rect.x1 : nx < 0 ? s.rect.x0 : cx;
  const double fy = ny > 0 ? s.rect.y1 : ny < 0 ? s.rect.y0 : cy;
  const double tx = -ny, ty = nx;  // along the side
  const double heading = std::atan2(-ny, -nx) * 180.0 / M_PI;
  return {fx - depth * nx + along * tx, fy - depth * ny + along * ty, heading};
}

}  // namespace

std::string_view ToString(FloorLayout layout) {
  switch (layout) {
    case FloorLayout::kRing:
      return "ring";
    case FloorLayout::kCrossing:
      return "crossing";
    case FloorLayout::kSpine:
      return "spine";
    case FloorLayout::kGrid:
      return "grid";
  }
  return "?";
}

std::optional<FloorLayout> ParseFloorLayout(std::string_view name) {
  for (const FloorLayout l :
       {FloorLayout::kRing, FloorLayout::kCrossing, FloorLayout::kSpine, FloorLayout::kGrid}) {
    if (ToString(l) == name) return l;
  }
  return std::nullopt;
}

void FloorPlanSettings::Validate() const {
  constexpr const char* kOwner = "FloorPlanSettings";
  controller::RequireIn(kOwner, "min_corridor_width", min_corridor_width, 1.2, 6.0);
  controller::RequireIn(kOwner, "max_corridor_width", max_corridor_width, min_corridor_width, 6.0);
  if (homes < 1 || homes > 40) {
    throw std::invalid_argument("FloorPlanSettings.homes = " + std::to_string(homes) +
                                " is out of range: expected 1 to 40");
  }
}

FloorPlan GenerateFloorPlan(const FloorPlanSettings& settings) {
  settings.Validate();
  Draw draw(settings.seed);
  FloorPlan plan;
  plan.layout = settings.layout ? *settings.layout : static_cast<FloorLayout>(draw.Index(4));
  plan.name =
      "generated_" + std::string(ToString(plan.layout)) + "_" + std::to_string(settings.seed);
  const Template t = MakeTemplate(plan.layout, draw);

  // Sizes and coordinates of the columns and rows.
  auto sizes = [&](const std::string& kinds, const std::vector<std::pair<double, double>>& ranges) {
    std::vector<double> out;
    for (std::size_t i = 0; i < kinds.size(); ++i) {
      const char k = kinds[i];
      out.push_back(
          k == 'B' ? draw.Size(ranges[i].first, ranges[i].second)
          : k == 'L'
              ? draw.Size(settings.min_corridor_width,
                          std::min(settings.max_corridor_width, settings.min_corridor_width + 0.4))
              : draw.Size(settings.min_corridor_width, settings.max_corridor_width));
    }
    return out;
  };
  const std::vector<double> col_w = sizes(t.cols, t.col_sizes), row_h = sizes(t.rows, t.row_sizes);
  std::vector<double> xs{0.0}, ys{0.0};
  for (const double w : col_w) xs.push_back(xs.back() + w);
  for (const double h : row_h) ys.push_back(ys.back() + h);
  plan.width = xs.back();
  plan.height = ys.back();
  const int nc = static_cast<int>(col_w.size()), nr = static_cast<int>(row_h.size());
  auto corridor = [&](int c, int r) {
    return c >= 0 && r >= 0 && c < nc && r < nr &&
           t.cells[static_cast<std::size_t>(r)][static_cast<std::size_t>(c)] == '#';
  };
  auto cell = [&](int c, int r) {
    return Rect{xs[static_cast<std::size_t>(c)], ys[static_cast<std::size_t>(r)],
                xs[static_cast<std::size_t>(c) + 1], ys[static_cast<std::size_t>(r) + 1]};
  };

  // Corridor zones: the runs of corridor cells along each corridor row and column.
  struct Run {
    std::string name;
    Rect rect;
    bool along_x;
    double width;
  };
  std::vector<Run> runs;
  int next_h = 1, next_v = 1;
  for (int r = 0; r < nr; ++r) {
    if (t.rows[static_cast<std::size_t>(r)] == 'B') continue;
    for (int c = 0; c < nc;) {
      if (!corridor(c, r)) {
        ++c;
        continue;
      }
      int e = c;
      while (corridor(e + 1, r)) ++e;
      runs.push_back({"corridor_ew_" + std::to_string(next_h++),
                      Rect{xs[c], ys[r], xs[e + 1], ys[r + 1]}, true, row_h[r]});
      if (c == 0 && !corridor(0, r - 1) && !corridor(0, r + 1)) {
        plan.dead_ends.push_back(runs.back().name + " (west end)");
      }
      if (e == nc - 1 && !corridor(e, r - 1) && !corridor(e, r + 1)) {
        plan.dead_ends.push_back(runs.back().name + " (east end)");
      }
      c = e + 1;
    }
  }
  for (int c = 0; c < nc; ++c) {
    if (t.cols[static_cast<std::size_t>(c)] == 'B') continue;
    for (int r = 0; r < nr;) {
      if (!corridor(c, r)) {
        ++r;
        continue;
      }
      int e = r;
      while (corridor(c, e + 1)) ++e;
      runs.push_back({"corridor_ns_" + std::to_string(next_v++),
                      Rect{xs[c], ys[r], xs[c + 1], ys[e + 1]}, false, col_w[c]});
      if (r == 0 && !corridor(c - 1, 0) && !corridor(c + 1, 0)) {
        plan.dead_ends.push_back(runs.back().name + " (south end)");
      }
      if (e == nr - 1 && !corridor(c - 1, e) && !corridor(c + 1, e)) {
        plan.dead_ends.push_back(runs.back().name + " (north end)");
      }
      r = e + 1;
    }
  }
  for (const Run& run : runs) plan.corridors.emplace_back(run.name, run.width);

  // Room slots: each block's rows of rooms along the corridor sides it has; the rest is solid.
  // `mixed`: a block's shorter side (a branch, a dead-end link) goes first half the time, so that
  // dead ends have rooms on them; when that leaves too few rooms, every block's longest side goes
  // first.
  std::vector<Slot> slots;
  std::vector<Rect> solid;
  auto lay_out_blocks = [&](bool mixed) {
    slots.clear();
    solid.clear();
    for (int r = 0; r < nr; ++r) {
      for (int c = 0; c < nc; ++c) {
        if (corridor(c, r)) continue;
        const Rect b = cell(c, r);
        std::vector<std::pair<Side, Rect>> open;  // the corridor sides, with their corridor cell
        if (corridor(c, r - 1)) open.emplace_back(Side::kSouth, cell(c, r - 1));
        if (corridor(c, r + 1)) open.emplace_back(Side::kNorth, cell(c, r + 1));
        if (corridor(c - 1, r)) open.emplace_back(Side::kWest, cell(c - 1, r));
        if (corridor(c + 1, r)) open.emplace_back(Side::kEast, cell(c + 1, r));
        if (open.empty()) {
          solid.push_back(b);
          continue;
        }
        // A row of rooms along each corridor side, in the order below, each taking
        // a strip of the block's rest: half of it when the opposite side has its row still to come
        // (back to back), at most kDeepest. Of two opposite sides of a block too shallow for two
        // rows, one is drawn.
        auto opposite = [](Side s) {
          return s == Side::kSouth   ? Side::kNorth
                 : s == Side::kNorth ? Side::kSouth
                 : s == Side::kWest  ? Side::kEast
                                     : Side::kWest;
        };
        draw.Shuffle(open);
        // The longest sides first (most rooms along the corridor the block is longest on), or, in
        // a mixed layout half the time, the shortest that holds a room.
        auto length = [&](Side s) {
          return s == Side::kSouth || s == Side::kNorth ? b.w() : b.h();
        };
        const bool shortest_first = mixed && draw.Coin();
        std::stable_sort(open.begin(), open.end(), [&](const auto& p, const auto& q) {
          const double lp = length(p.first), lq = length(q.first);
          if (shortest_first && (lp >= kRoomMin) != (lq >= kRoomMin)) return lp >= kRoomMin;
          return shortest_first ? lp < lq - 1e-9 : lp > lq + 1e-9;
        });
        for (std::size_t i = 0; i < open.size(); ++i) {
          for (std::size_t j = i + 1; j < open.size(); ++j) {
            const bool across_y = open[i].first == Side::kSouth || open[i].first == Side::kNorth;
            if (open[j].first == opposite(open[i].first) && (across_y ? b.h() : b.w()) < 11.8) {
              open.erase(open.begin() + static_cast<std::ptrdiff_t>(j));
              break;
            }
          }
        }
        Rect rest = b;
        for (std::size_t i = 0; i < open.size(); ++i) {
          const auto& [side, corridor_cell] = open[i];
          const bool across_y = side == Side::kSouth || side == Side::kNorth;
          const bool back_to_back =
              std::any_of(open.begin() + static_cast<std::ptrdiff_t>(i) + 1, open.end(),
                          [&](const auto& o) { return o.first == opposite(side); });
          const double available = across_y ? rest.h() : rest.w();
          const double depth = std::min(kDeepest, back_to_back ? 0.5 * available : available);
          const double length = across_y ? rest.w() : rest.h();
          const int n = static_cast<int>(std::floor(length / kRoomMin + 1e-9));
          if (n < 1 || depth < 5.6) continue;
          const auto [strip, remainder] = Cut(rest, side, depth);
          rest = remainder;
          for (int k = 0; k < n; ++k) {
            Slot s;
            s.side = side;
            s.corridor = corridor_cell;
            const double a0 = static_cast<double>(k) * length / n;
            const double a1 = static_cast<double>(k + 1) * length / n;
            s.rect = across_y ? Rect{strip.x0 + a0, strip.y0, strip.x0 + a1, strip.y1}
                              : Rect{strip.x0, strip.y0 + a0, strip.x1, strip.y0 + a1};
            slots.push_back(s);
          }
        }
        if (rest.w() > 0.05 && rest.h() > 0.05) solid.push_back(rest);
      }
    }
  };
  lay_out_blocks(/*mixed=*/true);
  if (static_cast<int>(slots.size()) < settings.homes + 6) lay_out_blocks(/*mixed=*/false);

  // What each slot becomes: the homes' alcoves, clean supply, soiled utility, radiology, the lift
  // lobby, and patient rooms for the rest.
  const int specials = 4;
  if (static_cast<int>(slots.size()) < settings.homes + specials + 2) {
    throw std::invalid_argument("floor plan '" + plan.name + "' has room for " +
                                std::to_string(slots.size()) + " rooms, fewer than the " +
                                std::to_string(settings.homes) + " homes, 4 service rooms and 2 " +
                                "patient rooms it needs: ask for fewer homes");
  }
  draw.Shuffle(slots);

  std::ostringstream walls, doors, rooms, fixtures, places, isns;
  const double ox0 = -kOuter, oy0 = -kOuter, ox1 = plan.width + kOuter, oy1 = plan.height + kOuter;
  const double h = 0.5 * kWall;
  walls << "  - {name: outer, points: [" << Point(-0.5 * kOuter, -0.5 * kOuter) << ", "
        << Point(plan.width + 0.5 * kOuter, -0.5 * kOuter) << ", "
        << Point(plan.width + 0.5 * kOuter, plan.height + 0.5 * kOuter) << ", "
        << Point(-0.5 * kOuter, plan.height + 0.5 * kOuter) << ", "
        << Point(-0.5 * kOuter, -0.5 * kOuter) << "], thickness: " << Num(kOuter) << "}\n";
  int isn_count = 0;
  auto isn = [&](double x, double y, double yaw_deg) {
    char id[16];
    std::snprintf(id, sizeof id, "isn_%03d", ++isn_count);
    isns << "  - {id: " << id << ", position: [" << Num(x) << ", " << Num(y)
         << ", 2.9], yaw_deg: " << Num(yaw_deg)
         << ", fov_x_deg: 90, fov_y_deg: 80, range: 6, detection_rate: 10, cloud_rate: 2}\n";
  };
  // A room in `r` (its slot's rectangle, walls inside it) with a door of `door_w` on `side`.
  auto room = [&](const std::string& name, const Rect& r, Side side, double door_w) {
    const Rect c{r.x0 + h, r.y0 + h, r.x1 - h, r.y1 - h};  // the wall's centre line
    walls << "  - {name: " << name << "_walls, points: [" << Point(c.x0, c.y0) << ", "
          << Point(c.x1, c.y0) << ", " << Point(c.x1, c.y1) << ", " << Point(c.x0, c.y1) << ", "
          << Point(c.x0, c.y0) << "]}\n";
    double dx = 0.5 * (c.x0 + c.x1), dy = 0.5 * (c.y0 + c.y1);
    if (side == Side::kSouth) dy = c.y0;
    if (side == Side::kNorth) dy = c.y1;
    if (side == Side::kWest) dx = c.x0;
    if (side == Side::kEast) dx = c.x1;
    doors << "  - {name: " << name << "_door, position: " << Point(dx, dy)
          << ", width: " << Num(door_w) << "}\n";
    rooms << "  - {name: " << name
          << ", polygon: " << Polygon(Rect{r.x0 + kWall, r.y0 + kWall, r.x1 - kWall, r.y1 - kWall})
          << "}\n";
    const bool wide_x = r.w() >= r.h();
    isn(0.5 * (r.x0 + r.x1), 0.5 * (r.y0 + r.y1), wide_x ? 0.0 : 90.0);
  };
  auto place = [&](const std::string& name, std::string_view kind, const Spot& s,
                   const std::string& in_room, const std::string& approach = {}) {
    places << "  - {name: " << name << ", kind: " << kind << ", pose: {x: " << Num(s.x)
           << ", y: " << Num(s.y) << ", heading_deg: " << Num(s.heading_deg)
           << "}, room: " << in_room;
    if (!approach.empty()) places << ", approach: " << approach;
    places << "}\n";
  };

  int next_room = 0, homes = 0, fixture_count = 0;
  auto fixture = [&](const Rect& r) {
    fixtures << "  - {name: core_" << ++fixture_count << ", polygon: " << Polygon(r) << "}\n";
  };
  for (std::size_t i = 0; i < slots.size(); ++i) {
    const Slot& s = slots[i];
    char num[16];
    if (homes < settings.homes) {
      // An alcove off the corridor: the robot stands in it along the corridor, 0.85 m behind the
      // corridor's face, and comes and goes sideways from the corridor's middle.
      ++homes;
      const bool charger = homes % 2 == 0;
      std::snprintf(num, sizeof num, "%02d", homes);
      const std::string name = std::string("alcove_") + num;
      const auto [alcove, behind] = Cut(s.rect, s.side, kAlcoveDepth);
      fixture(behind);
      Slot a = s;
      a.rect = alcove;
      room(name, alcove, s.side, Along(s) - 0.6);
      Spot spot = SpotIn(a, 0.0, 0.85);
      spot.heading_deg = s.side == Side::kSouth || s.side == Side::kNorth ? 0.0 : 90.0;
      const double ax = s.side == Side::kWest || s.side == Side::kEast
                            ? 0.5 * (s.corridor.x0 + s.corridor.x1)
                            : spot.x;
      const double ay = s.side == Side::kSouth || s.side == Side::kNorth
                            ? 0.5 * (s.corridor.y0 + s.corridor.y1)
                            : spot.y;
      place(std::string(charger ? "charger_" : "parking_") + num, charger ? "charger" : "parking",
            spot, name, Point(ax, ay));
      continue;
    }
    const std::size_t k = i - static_cast<std::size_t>(settings.homes);
    if (k == 0) {
      room("clean_supply", s.rect, s.side, kDoor);
      place("clean_pickup_01", "pickup", SpotIn(s, -1.1, 3.4), "clean_supply");
      place("clean_pickup_02", "pickup", SpotIn(s, 1.1, 3.4), "clean_supply");
    } else if (k == 1) {
      room("soiled_utility", s.rect, s.side, kDoor);
      place("soiled_dropoff_01", "dropoff", SpotIn(s, -1.1, 3.4), "soiled_utility");
      place("soiled_dropoff_02", "dropoff", SpotIn(s, 1.1, 3.4), "soiled_utility");
    } else if (k == 2) {
      room("radiology", s.rect, s.side, kDoor);
      place("radiology", "dropoff", SpotIn(s, 0.0, 3.6), "radiology");
    } else if (k == 3) {
      room("lift_lobby", s.rect, s.side, 2.4);
      place("lift_a", "elevator_lobby", SpotIn(s, 0.0, 3.2), "lift_lobby");
    } else {
      std::snprintf(num, sizeof num, "%02d", ++next_room);
      const std::string name = std::string("room_") + num;
      room(name, s.rect, s.side, kDoor);
      place(std::string("bay_") + num, "bed_bay", SpotIn(s, 0.0, 3.6), name);
    }
  }
  for (const Rect& r : solid) fixture(r);

  std::ostringstream zones;
  for (const Run& run : runs) {
    zones << "  - {name: " << run.name << ", polygon: " << Polygon(run.rect) << "}\n";
    const double length = run.along_x ? run.rect.w() : run.rect.h();
    const int n = std::max(1, static_cast<int>(std::ceil(length / 4.5)));
    for (int k = 0; k < n; ++k) {
      const double a = (static_cast<double>(k) + 0.5) * length / n;
      if (run.along_x) {
        isn(run.rect.x0 + a, 0.5 * (run.rect.y0 + run.rect.y1), 0.0);
      } else {
        isn(0.5 * (run.rect.x0 + run.rect.x1), run.rect.y0 + a, 90.0);
      }
    }
  }

  std::ostringstream y;
  y << "# Generated by `wardfleet map generate --layout " << ToString(plan.layout) << " --seed "
    << settings.seed << "` (map/src/floor_generator.cpp).\n"
    << "name: " << plan.name << "\n"
    << "description: A generated " << ToString(plan.layout) << " floor, " << Num(plan.width)
    << " m x " << Num(plan.height) << " m, corridors " << Num(settings.min_corridor_width) << " to "
    << Num(settings.max_corridor_width) << " m wide.\n"
    << "outline: " << Polygon(Rect{ox0, oy0, ox1, oy1}) << "\n"
    << "walls:\n"
    << walls.str() << "doors:\n"
    << doors.str() << "rooms:\n"
    << rooms.str() << "zones:\n"
    << zones.str() << "fixtures:\n"
    << fixtures.str() << "places:\n"
    << places.str() << "isns:\n"
    << isns.str();
  plan.yaml = y.str();
  ParseFacility(plan.yaml, plan.name + ".yaml");  // it loads, or this is a bug here
  return plan;
}

}  // namespace wardfleet::map
