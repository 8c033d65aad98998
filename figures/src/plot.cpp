#include "wardfleet/figures/plot.hpp"

#include <cairo.h>
#if CAIRO_HAS_SVG_SURFACE
#include <cairo-svg.h>
#endif

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <numbers>
#include <optional>
#include <stdexcept>
#include <string_view>
#include <system_error>
#include <utility>

namespace wardfleet::figures::plot {
namespace {

using detail::AxesState;
using detail::Item;
using Kind = detail::Item::Kind;
using Point = std::array<double, 2>;

// ---------------------------------------------------------------------------------------------
// cairo ownership

struct SurfaceDeleter {
  void operator()(cairo_surface_t* s) const { cairo_surface_destroy(s); }
};
struct ContextDeleter {
  void operator()(cairo_t* c) const { cairo_destroy(c); }
};
using SurfacePtr = std::unique_ptr<cairo_surface_t, SurfaceDeleter>;
using ContextPtr = std::unique_ptr<cairo_t, ContextDeleter>;

// ---------------------------------------------------------------------------------------------
// Theme: every size derives from one scale so that a figure looks the same at any resolution.

struct Theme {
  double s = 1.0;
  double tick_font = 12.0;
  double label_font = 13.0;
  double title_font = 14.0;
  double figure_title_font = 17.0;
  double legend_font = 12.0;
  double text_font = 10.5;
  double pad = 10.0;
  double tick_len = 4.0;
  Color text = Color::Hex(0x262626);
  Color frame = Color::Hex(0x595959);
  Color grid = Color::Hex(0xE6E6E6);
};

Theme MakeTheme(double s) {
  Theme t;
  t.s = s;
  t.tick_font *= s;
  t.label_font *= s;
  t.title_font *= s;
  t.figure_title_font *= s;
  t.legend_font *= s;
  t.text_font *= s;
  t.pad *= s;
  t.tick_len *= s;
  return t;
}

// ---------------------------------------------------------------------------------------------
// Text

// cairo puts a context into a permanent error state on invalid UTF-8, after which it silently
// draws nothing; so every string is made valid before it gets near cairo. Control characters
// become spaces because the toy text API has no line breaking and would draw boxes.
std::string SanitizeText(std::string_view in) {
  std::string out;
  out.reserve(in.size());
  std::size_t i = 0;
  while (i < in.size()) {
    const auto c = static_cast<unsigned char>(in[i]);
    if (c < 0x80) {
      out += (c < 0x20 || c == 0x7F) ? ' ' : static_cast<char>(c);
      ++i;
      continue;
    }
    std::size_t len = 0;
    std::uint32_t cp = 0;
    std::uint32_t min = 0;
    if ((c & 0xE0) == 0xC0) {
      len = 2, cp = c & 0x1Fu, min = 0x80;
    } else if ((c & 0xF0) == 0xE0) {
      len = 3, cp = c & 0x0Fu, min = 0x800;
    } else if ((c & 0xF8) == 0xF0) {
      len = 4, cp = c & 0x07u, min = 0x10000;
    }
    bool ok = len > 0 && i + len <= in.size();
    for (std::size_t k = 1; ok && k < len; ++k) {
      const auto cc = static_cast<unsigned char>(in[i + k]);
      ok = (cc & 0xC0) == 0x80;
      cp = (cp << 6) | (cc & 0x3Fu);
    }
    ok = ok && cp >= min && cp <= 0x10FFFF && !(cp >= 0xD800 && cp <= 0xDFFF);
    if (ok) {
      out.append(in.substr(i, len));
      i += len;
    } else {
      out += '?';
      ++i;
    }
  }
  return out;
}

void UseFont(cairo_t* cr, double size, bool bold = false) {
  cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL,
                         bold ? CAIRO_FONT_WEIGHT_BOLD : CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, size);
}

double Advance(cairo_t* cr, const std::string& s) {
  cairo_text_extents_t e;
  cairo_text_extents(cr, s.c_str(), &e);
  return e.x_advance;
}

// Vertical alignment uses the cap height rather than the font's ascent, which includes room for
// accents and would make centred labels look low.
double CapHeight(cairo_t* cr) {
  cairo_text_extents_t e;
  cairo_text_extents(cr, "H", &e);
  return -e.y_bearing;
}

double Descent(cairo_t* cr) {
  cairo_font_extents_t fe;
  cairo_font_extents(cr, &fe);
  return fe.descent;
}

// Height a line of text occupies: cap height plus descenders.
double TextHeight(cairo_t* cr) { return CapHeight(cr) + Descent(cr); }

// Where the text starts and where its baseline is, relative to the anchor, for a text `w` wide.
Point TextOrigin(double w, double cap, HAlign h, VAlign v) {
  double dx = 0.0;
  if (h == HAlign::kCenter) dx = -w / 2;
  if (h == HAlign::kRight) dx = -w;
  double dy = 0.0;  // baseline relative to the anchor
  if (v == VAlign::kTop) dy = cap;
  if (v == VAlign::kMiddle) dy = cap / 2;
  return {dx, dy};
}

// The box DrawText (unrotated) fills with `s`: from the cap height above the baseline to the
// descent below it. The font must be set.
Rect TextRect(cairo_t* cr, const std::string& s, double x, double y, HAlign h, VAlign v) {
  const double w = Advance(cr, s);
  const double cap = CapHeight(cr);
  const Point o = TextOrigin(w, cap, h, v);
  return {x + o[0], y + o[1] - cap, w, cap + Descent(cr)};
}

void DrawText(cairo_t* cr, const std::string& s, double x, double y, HAlign h, VAlign v,
              double angle = 0.0) {
  if (s.empty()) return;
  const Point o = TextOrigin(Advance(cr, s), CapHeight(cr), h, v);
  const double dx = o[0], dy = o[1];
  cairo_save(cr);
  cairo_translate(cr, x, y);
  cairo_rotate(cr, angle);
  cairo_move_to(cr, dx, dy);
  cairo_show_text(cr, s.c_str());
  cairo_new_path(cr);
  cairo_restore(cr);
}

// The longest prefix of `s` (cut at a UTF-8 character boundary) that fits in max_width with an
// ellipsis appended, or `s` itself if it fits.
std::string Ellipsize(cairo_t* cr, const std::string& s, double max_width) {
  if (Advance(cr, s) <= max_width) return s;
  const std::string ellipsis = "\u2026";
  std::vector<std::size_t> cuts;
  for (std::size_t i = 0; i < s.size(); ++i) {
    if ((static_cast<unsigned char>(s[i]) & 0xC0) != 0x80) cuts.push_back(i);
  }
  // Binary search: the text width grows with the prefix length.
  std::size_t lo = 0, hi = cuts.size();  // answer in [lo, hi): cuts[lo] always fits (empty)
  while (hi - lo > 1) {
    const std::size_t mid = (lo + hi) / 2;
    if (Advance(cr, s.substr(0, cuts[mid]) + ellipsis) <= max_width) {
      lo = mid;
    } else {
      hi = mid;
    }
  }
  const std::size_t cut = cuts.empty() ? 0 : cuts[lo];
  std::string out = s.substr(0, cut);
  while (!out.empty() && out.back() == ' ') out.pop_back();
  out += ellipsis;
  return Advance(cr, out) <= max_width ? out : std::string();
}

// ---------------------------------------------------------------------------------------------
// Colours and strokes

double Clamp01(double v) { return std::isfinite(v) ? std::clamp(v, 0.0, 1.0) : 0.0; }

void SetColor(cairo_t* cr, const Color& c) {
  cairo_set_source_rgba(cr, Clamp01(c.r), Clamp01(c.g), Clamp01(c.b), Clamp01(c.a));
}

double SafeWidth(double w, double scale) {
  return std::isfinite(w) && w > 0 ? std::min(w, 1000.0) * scale : 0.0;
}

// Dash lengths follow the line width so that thick dashed lines still read as dashed.
void SetStroke(cairo_t* cr, Dash dash, double width) {
  cairo_set_line_width(cr, width);
  cairo_set_line_join(cr, CAIRO_LINE_JOIN_ROUND);
  const double u = std::max(width, 1.0);
  switch (dash) {
    case Dash::kSolid:
      cairo_set_dash(cr, nullptr, 0, 0);
      cairo_set_line_cap(cr, CAIRO_LINE_CAP_ROUND);
      break;
    case Dash::kDashed: {
      const double d[] = {4.0 * u + 2.0, 2.5 * u + 1.5};
      cairo_set_dash(cr, d, 2, 0);
      cairo_set_line_cap(cr, CAIRO_LINE_CAP_BUTT);
      break;
    }
    case Dash::kDotted: {
      const double d[] = {0.0, 2.2 * u};
      cairo_set_dash(cr, d, 2, 0);
      cairo_set_line_cap(cr, CAIRO_LINE_CAP_ROUND);
      break;
    }
    case Dash::kDashDot: {
      const double d[] = {4.0 * u + 2.0, 1.8 * u + 1.0, u, 1.8 * u + 1.0};
      cairo_set_dash(cr, d, 4, 0);
      cairo_set_line_cap(cr, CAIRO_LINE_CAP_BUTT);
      break;
    }
  }
}

// Puts a 1-px-class line on the pixel grid so grid lines and frames are crisp, not two grey rows.
double Snap(double p, double width) {
  const long w = std::lround(width);
  return (w % 2 == 1) ? std::floor(p) + 0.5 : std::round(p);
}

// ---------------------------------------------------------------------------------------------
// Limits and ticks

struct Extent {
  double lo = std::numeric_limits<double>::infinity();
  double hi = -std::numeric_limits<double>::infinity();
  bool any = false;
  void Add(double v) {
    if (!std::isfinite(v)) return;
    lo = std::min(lo, v);
    hi = std::max(hi, v);
    any = true;
  }
};

// A zero (or numerically hopeless) range widened around its value, so that the transform and the
// ticks always have something to work with; nullopt when the range is usable as it is.
std::optional<Range> WidenedDegenerate(double lo, double hi) {
  const double mag = std::max(std::abs(lo), std::abs(hi));
  if (hi - lo > std::max(mag * 1e-12, 1e-200)) return std::nullopt;
  const double c = 0.5 * (lo + hi);
  const double half = std::abs(c) > 1e-12 ? 0.1 * std::abs(c) : 0.5;
  return Range{c - half, c + half};
}

// 5% padding each side; a zero range is widened (WidenedDegenerate).
Range AutoRange(const Extent& e) {
  if (!e.any) return {0.0, 1.0};
  // Keep clear of overflow in hi - lo and in the padding.
  const double lo = std::max(e.lo, -1e300);
  const double hi = std::min(e.hi, 1e300);
  if (const auto widened = WidenedDegenerate(lo, hi)) return *widened;
  const double pad = 0.05 * (hi - lo);
  return {lo - pad, hi + pad};
}

Range DataRange(const AxesState& a, bool x_axis) {
  Extent e;
  auto add_pair = [&](double x, double y) {
    if (std::isfinite(x) && std::isfinite(y)) e.Add(x_axis ? x : y);
  };
  for (const Item& item : a.items) {
    switch (item.kind) {
      case Kind::kLine:
      case Kind::kScatter:
      case Kind::kPolygon:
        for (std::size_t i = 0; i < item.xs.size(); ++i) add_pair(item.xs[i], item.ys[i]);
        break;
      case Kind::kHorizontal:
        if (!x_axis) e.Add(item.value);
        break;
      case Kind::kVertical:
        if (x_axis) e.Add(item.value);
        break;
    }
  }
  return AutoRange(e);
}

Range EffectiveX(const AxesState& a) { return a.xlim ? *a.xlim : DataRange(a, true); }
Range EffectiveY(const AxesState& a) { return a.ylim ? *a.ylim : DataRange(a, false); }

// Smallest m x 10^e >= raw with m in {1, 2, 5, 10}; false when raw is unusable.
bool NiceStep(double raw, double* m, int* e) {
  if (!(raw > 0) || !std::isfinite(raw)) return false;
  *e = static_cast<int>(std::floor(std::log10(raw)));
  const double base = std::pow(10.0, *e);
  if (!(base > 0) || !std::isfinite(base)) return false;
  const double f = raw / base;
  *m = f <= 1.0 + 1e-9 ? 1.0 : f <= 2.0 + 1e-9 ? 2.0 : f <= 5.0 + 1e-9 ? 5.0 : 10.0;
  return true;
}

// The next smaller step of the 1, 2, 5 sequence: 5 -> 2 -> 1 -> 0.5.
void SmallerNiceStep(double* m, int* e) {
  if (*m > 5.0 + 1e-9) {
    *m = 5.0;
  } else if (*m > 2.0 + 1e-9) {
    *m = 2.0;
  } else if (*m > 1.0 + 1e-9) {
    *m = 1.0;
  } else {
    *m = 5.0;
    --*e;
  }
}

// Fewer ticks than this and an axis can no longer be read: one tick says nothing about the scale,
// two leave the reader to guess whether the values grow linearly.
constexpr int kMinTicks = 3;

std::vector<double> TicksWithStep(double lo, double hi, int max_count, double* step_out) {
  *step_out = 0.0;
  if (!std::isfinite(lo) || !std::isfinite(hi) || !(hi > lo)) return {};
  double m = 1.0;
  int e = 0;
  if (!NiceStep((hi - lo) / std::max(1, max_count), &m, &e)) return {};
  // The step for max_count may leave fewer than kMinTicks multiples in the range (a range of 34
  // with room for 2 ticks: a step of 20 and maybe one tick); smaller steps until there are enough,
  // which takes at most a few, since a step of (hi - lo) / kMinTicks or less always has them.
  double k0 = 0.0, k1 = -1.0;
  double step = 0.0;
  for (int guard = 0; guard < 64; ++guard) {
    step = m * std::pow(10.0, e);
    // A step that vanishes next to the values (a tiny range far from 0) has no distinct multiples.
    if (!(step > 0) || !std::isfinite(lo / step) || !std::isfinite(hi / step) ||
        std::max(std::abs(lo), std::abs(hi)) / step > 1e14) {
      return {};
    }
    k0 = std::ceil(lo / step - 1e-9);
    k1 = std::floor(hi / step + 1e-9);
    if (k1 - k0 + 1.0 >= kMinTicks) break;
    SmallerNiceStep(&m, &e);
  }
  // For decimal steps, (k m) / 10^-e is the correctly rounded decimal (0.6, not 3 x 0.2 =
  // 0.6000000000000001), so tick values compare equal to the literals a caller would write.
  const double divisor = e < 0 && e > -23 ? std::pow(10.0, -e) : 0.0;
  std::vector<double> ticks;
  for (double k = k0; k <= k1 && ticks.size() < 1000; k += 1.0) {
    double t = divisor > 0 ? (k * m) / divisor : k * step;
    if (std::abs(t) < step * 1e-9) t = 0.0;  // no "-0" or 1e-17 labels
    ticks.push_back(t);
  }
  *step_out = step;
  return ticks;
}

std::string WithTrueMinus(std::string s) {
  // A real minus sign: as wide as a digit and clearly not a hyphen, as in print.
  for (std::size_t i = s.find('-'); i != std::string::npos; i = s.find('-', i)) {
    s.replace(i, 1, "\u2212");
  }
  return s;
}

// All labels of an axis share one format, so that they line up and differ only where the values
// do: fixed decimals just fine enough for the step (steps are m x 10^k), or, for values so large
// or small that fixed notation becomes a wall of zeros, a mantissa with the exponent of the
// largest value ("1.05e7").
std::string FormatTick(double v, double step, double max_abs) {
  char buf[64];
  const int k = static_cast<int>(std::floor(std::log10(step) + 1e-9));
  const int e = max_abs > 0 ? static_cast<int>(std::floor(std::log10(max_abs) + 1e-12)) : 0;
  if (max_abs >= 1e6 || max_abs < 1e-3) {
    if (v == 0.0) return "0";
    const int decimals = std::clamp(e - k, 0, 15);
    std::snprintf(buf, sizeof buf, "%.*fe%d", decimals, v / std::pow(10.0, e), e);
  } else {
    std::snprintf(buf, sizeof buf, "%.*f", std::clamp(-k, 0, 15), v + 0.0);  // + 0.0: no "-0"
  }
  return WithTrueMinus(buf);
}

// Ticks for an axis of `length` px. Horizontal labels must not collide, so the density drops
// until the widest label (plus a gap) fits between neighbours. The tick font must be set.
detail::Ticks MakeTicks(cairo_t* cr, const Theme& t, Range r, double length, bool horizontal) {
  const double spacing = horizontal ? t.tick_font * 5.5 : t.tick_font * 2.4;
  int max_count = std::clamp(static_cast<int>(length / spacing), 2, 30);
  detail::Ticks out;
  for (;;) {
    double step = 0.0;
    out.values = TicksWithStep(r.lo, r.hi, max_count, &step);
    out.labels.clear();
    double max_abs = 0.0;
    for (double v : out.values) max_abs = std::max(max_abs, std::abs(v));
    double widest = 0.0;
    for (double v : out.values) {
      out.labels.push_back(FormatTick(v, step, max_abs));
      widest = std::max(widest, Advance(cr, out.labels.back()));
    }
    if (!horizontal || max_count <= 2 || out.values.size() < 2) break;
    const double step_px = step / (r.hi - r.lo) * length;
    if (widest + t.tick_font <= step_px) break;
    --max_count;
  }
  return out;
}

// ---------------------------------------------------------------------------------------------
// Data -> pixel

Point DataToPixel(const AxesState& a, double x, double y) {
  return {a.box.x + (x - a.x.lo) / (a.x.hi - a.x.lo) * a.box.width,
          a.box.y + a.box.height - (y - a.y.lo) / (a.y.hi - a.y.lo) * a.box.height};
}

bool Finite(const Point& p) { return std::isfinite(p[0]) && std::isfinite(p[1]); }

// A pixel on a horizontal (vertical) line: only its y (x) matters; the other coordinate is taken
// at the axis minimum, where it cannot overflow the way an arbitrary data value could.
Point RulePixel(const AxesState& a, const Item& rule) {
  return rule.kind == Kind::kHorizontal ? DataToPixel(a, a.x.lo, rule.value)
                                        : DataToPixel(a, rule.value, a.y.lo);
}

bool Inside(const Rect& r, const Point& p) {
  return p[0] >= r.x && p[0] <= r.x + r.width && p[1] >= r.y && p[1] <= r.y + r.height;
}

Rect Inflate(const Rect& r, double d) {
  return {r.x - d, r.y - d, r.width + 2 * d, r.height + 2 * d};
}

// Liang-Barsky. cairo works in 24.8 fixed point, so geometry far outside the image must be cut in
// double precision first or it wraps around into garbage.
bool ClipSegment(Point& a, Point& b, const Rect& r, bool* a_moved, bool* b_moved) {
  const double dx = b[0] - a[0];
  const double dy = b[1] - a[1];
  if (!std::isfinite(dx) || !std::isfinite(dy)) return false;
  const double p[4] = {-dx, dx, -dy, dy};
  const double q[4] = {a[0] - r.x, r.x + r.width - a[0], a[1] - r.y, r.y + r.height - a[1]};
  double t0 = 0.0, t1 = 1.0;
  for (int k = 0; k < 4; ++k) {
    if (p[k] == 0.0) {
      if (q[k] < 0) return false;
      continue;
    }
    const double t = q[k] / p[k];
    if (p[k] < 0) {
      t0 = std::max(t0, t);
    } else {
      t1 = std::min(t1, t);
    }
  }
  if (t0 > t1) return false;
  const Point na{a[0] + t0 * dx, a[1] + t0 * dy};
  const Point nb{a[0] + t1 * dx, a[1] + t1 * dy};
  *a_moved = t0 > 0.0;
  *b_moved = t1 < 1.0;
  a = na;
  b = nb;
  return true;
}

// Sutherland-Hodgman against an axis-aligned rectangle, for filling polygons (see ClipSegment).
std::vector<Point> ClipPolygon(std::vector<Point> poly, const Rect& r) {
  for (int edge = 0; edge < 4 && !poly.empty(); ++edge) {
    auto inside = [&](const Point& p) {
      switch (edge) {
        case 0:
          return p[0] >= r.x;
        case 1:
          return p[0] <= r.x + r.width;
        case 2:
          return p[1] >= r.y;
        default:
          return p[1] <= r.y + r.height;
      }
    };
    auto cross = [&](const Point& a, const Point& b) {
      const double bound = edge == 0   ? r.x
                           : edge == 1 ? r.x + r.width
                           : edge == 2 ? r.y
                                       : r.y + r.height;
      const int axis = edge < 2 ? 0 : 1;
      const double t = (bound - a[axis]) / (b[axis] - a[axis]);
      return Point{a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])};
    };
    std::vector<Point> out;
    for (std::size_t i = 0; i < poly.size(); ++i) {
      const Point& cur = poly[i];
      const Point& prev = poly[(i + poly.size() - 1) % poly.size()];
      const bool ci = inside(cur), pi = inside(prev);
      if (ci) {
        if (!pi) out.push_back(cross(prev, cur));
        out.push_back(cur);
      } else if (pi) {
        out.push_back(cross(prev, cur));
      }
    }
    poly = std::move(out);
  }
  return poly;
}

bool PointInPolygon(const std::vector<Point>& poly, const Point& p) {
  bool in = false;
  for (std::size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++) {
    if ((poly[i][1] > p[1]) != (poly[j][1] > p[1]) &&
        p[0] < (poly[j][0] - poly[i][0]) * (p[1] - poly[i][1]) / (poly[j][1] - poly[i][1]) +
                   poly[i][0]) {
      in = !in;
    }
  }
  return in;
}

std::vector<Point> PolygonPixels(const AxesState& a, const Item& p) {
  std::vector<Point> px;
  for (std::size_t i = 0; i < p.xs.size(); ++i) {
    const Point v = DataToPixel(a, p.xs[i], p.ys[i]);
    if (Finite(v)) px.push_back(v);
  }
  return px;
}

// ---------------------------------------------------------------------------------------------
// Legend

struct LegendEntry {
  enum class Kind { kLine, kMarker, kPatch } kind = Kind::kLine;
  Color color;
  double width = 1.5;
  Dash dash = Dash::kSolid;
  double radius = 3.0;
  Marker shape = Marker::kCircle;
  PolygonStyle patch;
  std::string label;
};

std::vector<LegendEntry> CollectLegend(const AxesState& a) {
  std::vector<LegendEntry> out;
  for (const Item& item : a.items) {
    if (item.label.empty()) continue;
    LegendEntry e;
    e.color = item.color, e.dash = item.dash, e.label = item.label;
    switch (item.kind) {
      case Kind::kLine:
      case Kind::kHorizontal:
      case Kind::kVertical:
        e.kind = LegendEntry::Kind::kLine, e.width = item.size;
        break;
      case Kind::kScatter:
        e.kind = LegendEntry::Kind::kMarker, e.radius = item.size, e.shape = item.shape;
        break;
      case Kind::kPolygon:
        e.kind = LegendEntry::Kind::kPatch, e.patch = item.polygon;
        break;
    }
    out.push_back(std::move(e));
  }
  return out;
}

struct LegendBox {
  double width = 0.0, height = 0.0;
  std::vector<Point> entries;  // per entry: left of the sample and centre line, relative to box
  std::vector<std::string> labels;  // ellipsized
  double sample = 0.0, gap = 0.0;
};

// Vertical: one entry per row. Horizontal: entries flow left to right, wrapping at max_width.
LegendBox MeasureLegend(cairo_t* cr, const Theme& t, const std::vector<LegendEntry>& entries,
                        double max_label_width, bool horizontal, double max_width) {
  UseFont(cr, t.legend_font);
  LegendBox box;
  box.sample = 2.4 * t.legend_font;
  box.gap = 0.5 * t.legend_font;
  const double row_h = 1.5 * t.legend_font;
  const double pad_x = horizontal ? 0.0 : 0.6 * t.legend_font;
  const double pad_y = horizontal ? 0.0 : 0.3 * t.legend_font;
  const double spacing = 1.5 * t.legend_font;  // between entries of a horizontal row
  double x = 0.0, row = 0.0, widest_label = 0.0;
  for (const auto& e : entries) {
    box.labels.push_back(Ellipsize(cr, e.label, std::max(max_label_width, 0.0)));
    const double lw = Advance(cr, box.labels.back());
    widest_label = std::max(widest_label, lw);
    if (horizontal) {
      const double ew = box.sample + box.gap + lw;
      if (x > 0 && x + ew > max_width) x = 0.0, row += 1.0;
      box.entries.push_back({x, (row + 0.5) * row_h});
      x += ew + spacing;
      box.width = std::max(box.width, x - spacing);
    } else {
      box.entries.push_back({pad_x, pad_y + (row + 0.5) * row_h});
      row += 1.0;
    }
  }
  if (horizontal) {
    box.height = entries.empty() ? 0.0 : (row + 1.0) * row_h;
  } else {
    box.width = 2 * pad_x + box.sample + box.gap + widest_label;
    box.height = 2 * pad_y + row * row_h;
  }
  return box;
}

void DrawMarker(cairo_t* cr, Marker shape, double x, double y, double r) {
  switch (shape) {
    case Marker::kCircle:
      cairo_new_sub_path(cr);
      cairo_arc(cr, x, y, r, 0, 2 * std::numbers::pi);
      break;
    case Marker::kSquare:
      cairo_rectangle(cr, x - r, y - r, 2 * r, 2 * r);
      break;
    case Marker::kCross:
      cairo_move_to(cr, x - r, y - r);
      cairo_line_to(cr, x + r, y + r);
      cairo_move_to(cr, x - r, y + r);
      cairo_line_to(cr, x + r, y - r);
      break;
  }
}

void PaintMarkers(cairo_t* cr, Marker shape, const Color& c, double r) {
  SetColor(cr, c);
  if (shape == Marker::kCross) {
    SetStroke(cr, Dash::kSolid, std::max(1.0, r / 2.5));
    cairo_stroke(cr);
  } else {
    cairo_fill(cr);
  }
}

void DrawLegend(cairo_t* cr, const Theme& t, const std::vector<LegendEntry>& entries,
                const LegendBox& box, double x0, double y0, bool framed) {
  if (framed) {
    const double rad = 3.0 * t.s;
    const double w = box.width, h = box.height;
    const double x = Snap(x0, 1.0), y = Snap(y0, 1.0);
    cairo_new_sub_path(cr);
    cairo_arc(cr, x + w - rad, y + rad, rad, -std::numbers::pi / 2, 0);
    cairo_arc(cr, x + w - rad, y + h - rad, rad, 0, std::numbers::pi / 2);
    cairo_arc(cr, x + rad, y + h - rad, rad, std::numbers::pi / 2, std::numbers::pi);
    cairo_arc(cr, x + rad, y + rad, rad, std::numbers::pi, 1.5 * std::numbers::pi);
    cairo_close_path(cr);
    SetColor(cr, Color::White().WithAlpha(0.9));
    cairo_fill_preserve(cr);
    SetColor(cr, Color::Hex(0xCCCCCC));
    SetStroke(cr, Dash::kSolid, 1.0);
    cairo_stroke(cr);
  }
  UseFont(cr, t.legend_font);
  for (std::size_t i = 0; i < entries.size(); ++i) {
    const auto& e = entries[i];
    const double sx = x0 + box.entries[i][0];
    const double cy = y0 + box.entries[i][1];
    switch (e.kind) {
      case LegendEntry::Kind::kLine: {
        const double w = SafeWidth(e.width, t.s);
        SetColor(cr, e.color);
        SetStroke(cr, e.dash, std::min(w, 0.6 * t.legend_font));
        cairo_move_to(cr, sx, std::round(cy) + 0.5 * (std::lround(w) % 2));
        cairo_line_to(cr, sx + box.sample, std::round(cy) + 0.5 * (std::lround(w) % 2));
        cairo_stroke(cr);
        break;
      }
      case LegendEntry::Kind::kMarker: {
        const double r = std::min(SafeWidth(e.radius, t.s), 0.45 * t.legend_font);
        DrawMarker(cr, e.shape, sx + box.sample / 2, cy, r);
        PaintMarkers(cr, e.shape, e.color, r);
        break;
      }
      case LegendEntry::Kind::kPatch: {
        const double h = 0.8 * t.legend_font;
        cairo_rectangle(cr, sx + 0.15 * box.sample, cy - h / 2, 0.7 * box.sample, h);
        SetColor(cr, e.patch.fill);
        cairo_fill_preserve(cr);
        const double w = SafeWidth(e.patch.stroke_width, t.s);
        if (w > 0) {
          SetColor(cr, e.patch.stroke);
          SetStroke(cr, e.patch.dash, std::min(w, 3.0 * t.s));
          cairo_stroke(cr);
        }
        cairo_new_path(cr);
        break;
      }
    }
    SetColor(cr, t.text);
    DrawText(cr, box.labels[i], sx + box.sample + box.gap, cy, HAlign::kLeft, VAlign::kMiddle);
  }
}

// Pixels the legend should not cover: samples along lines and outlines, markers, annotations.
std::vector<Point> Obstacles(const AxesState& a, std::vector<std::vector<Point>>* filled) {
  std::vector<Point> pts;
  const Rect box = a.box;
  auto sample_segment = [&](Point p, Point q) {
    bool ma = false, mb = false;
    if (!ClipSegment(p, q, box, &ma, &mb)) return;
    const double len = std::hypot(q[0] - p[0], q[1] - p[1]);
    const int n = std::clamp(static_cast<int>(len / 6.0), 1, 40);
    for (int i = 0; i <= n; ++i) {
      const double u = static_cast<double>(i) / n;
      pts.push_back({p[0] + u * (q[0] - p[0]), p[1] + u * (q[1] - p[1])});
    }
  };
  for (const Item& item : a.items) {
    switch (item.kind) {
      case Kind::kLine:
        for (std::size_t i = 0; i < item.xs.size(); ++i) {
          const Point q = DataToPixel(a, item.xs[i], item.ys[i]);
          if (!Finite(q)) continue;
          if (i > 0) {
            const Point p = DataToPixel(a, item.xs[i - 1], item.ys[i - 1]);
            if (Finite(p)) sample_segment(p, q);
          }
          if (Inside(box, q)) pts.push_back(q);
        }
        break;
      case Kind::kScatter:
        for (std::size_t i = 0; i < item.xs.size(); ++i) {
          const Point q = DataToPixel(a, item.xs[i], item.ys[i]);
          if (Finite(q) && Inside(box, q)) pts.push_back(q);
        }
        break;
      case Kind::kPolygon: {
        const auto px = PolygonPixels(a, item);
        for (std::size_t i = 0; i < px.size(); ++i) {
          sample_segment(px[i], px[(i + 1) % px.size()]);
        }
        if (px.size() >= 3 && item.polygon.fill.a > 0.05) filled->push_back(px);
        break;
      }
      case Kind::kHorizontal:
      case Kind::kVertical: {
        const Point c = RulePixel(a, item);
        if (!Finite(c)) break;
        if (item.kind == Kind::kHorizontal) {
          sample_segment({box.x, c[1]}, {box.x + box.width, c[1]});
        } else {
          sample_segment({c[0], box.y}, {c[0], box.y + box.height});
        }
        break;
      }
    }
  }
  for (const auto& txt : a.texts) {
    const Point q = DataToPixel(a, txt.x, txt.y);
    if (Finite(q) && Inside(box, q)) pts.push_back(q);
  }
  return pts;
}

// Inside positions in matplotlib's order of preference; the first with the least overlap wins.
Point BestLegendOrigin(const AxesState& a, const LegendBox& lb, double inset,
                       LegendPosition requested) {
  const Rect b = a.box;
  const double left = b.x + inset, right = b.x + b.width - inset - lb.width;
  const double top = b.y + inset, bottom = b.y + b.height - inset - lb.height;
  const double cx = b.x + (b.width - lb.width) / 2, cy = b.y + (b.height - lb.height) / 2;
  switch (requested) {
    case LegendPosition::kUpperRight:
      return {right, top};
    case LegendPosition::kUpperLeft:
      return {left, top};
    case LegendPosition::kLowerLeft:
      return {left, bottom};
    case LegendPosition::kLowerRight:
      return {right, bottom};
    default:
      break;
  }
  const Point candidates[] = {{right, top}, {left, top}, {left, bottom}, {right, bottom},
                              {right, cy},  {left, cy},  {cx, bottom},   {cx, top}};
  std::vector<std::vector<Point>> filled;
  const auto pts = Obstacles(a, &filled);
  Point best = candidates[0];
  double best_score = std::numeric_limits<double>::infinity();
  for (const auto& c : candidates) {
    const Rect r = Inflate({c[0], c[1], lb.width, lb.height}, 2.0);
    double score = 0.0;
    for (const auto& p : pts) score += Inside(r, p) ? 1.0 : 0.0;
    // Covering a filled area hides it too, though it has no sample points inside.
    for (int i = 0; i < 6; ++i) {
      for (int j = 0; j < 4; ++j) {
        const Point g{r.x + (i + 0.5) / 6 * r.width, r.y + (j + 0.5) / 4 * r.height};
        for (const auto& poly : filled) {
          if (PointInPolygon(poly, g)) {
            score += 2.0;
            break;
          }
        }
      }
    }
    if (score < best_score - 1e-9) best_score = score, best = c;
  }
  return best;
}

// ---------------------------------------------------------------------------------------------
// Annotations

double AnnotationSize(const detail::TextItem& txt, const Theme& t) {
  return txt.style.size > 0 && std::isfinite(txt.style.size) ? std::min(txt.style.size, 500.0)
                                                             : t.text_font;
}

// The pixel the annotation's alignment point goes to: its data point moved by its offsets.
Point AnnotationAnchor(const AxesState& a, const detail::TextItem& txt) {
  const Point q = DataToPixel(a, txt.x, txt.y);
  const double ox = std::isfinite(txt.style.offset_x) ? txt.style.offset_x : 0.0;
  const double oy = std::isfinite(txt.style.offset_y) ? txt.style.offset_y : 0.0;
  return {q[0] + ox, q[1] - oy};
}

bool Overlap(const Rect& p, const Rect& q) {
  return p.x < q.x + q.width && q.x < p.x + p.width && p.y < q.y + q.height && q.y < p.y + p.height;
}

// Which annotations are drawn, and their boxes: those whose data point is in the plot (they may
// run a little past it); of them every one that may not be skipped, then each one that may, in
// the order added, if it keeps a small gap to every box drawn so far.
void PlaceAnnotations(cairo_t* cr, const Theme& t, AxesState& a) {
  const std::size_t n = a.texts.size();
  a.text_boxes.assign(n, Rect{});
  a.text_shown.assign(n, false);
  std::vector<Rect> drawn;
  const double gap = 0.4 * t.text_font;  // so that neighbours read as two labels
  for (const bool skippable : {false, true}) {
    for (std::size_t i = 0; i < n; ++i) {
      const detail::TextItem& txt = a.texts[i];
      if (txt.style.skip_if_overlapping != skippable) continue;
      const Point q = DataToPixel(a, txt.x, txt.y);
      if (!Finite(q) || !Inside(Inflate(a.box, 1.0), q)) continue;
      UseFont(cr, AnnotationSize(txt, t));
      const Point at = AnnotationAnchor(a, txt);
      const Rect box = TextRect(cr, txt.text, at[0], at[1], txt.style.halign, txt.style.valign);
      if (skippable && std::any_of(drawn.begin(), drawn.end(),
                                   [&](const Rect& d) { return Overlap(Inflate(box, gap), d); })) {
        continue;
      }
      a.text_boxes[i] = box;
      a.text_shown[i] = true;
      drawn.push_back(box);
    }
  }
}

// ---------------------------------------------------------------------------------------------
// Axes layout

struct Blocks {  // text line heights of the current theme
  double tick, label, title;
};

Blocks MeasureBlocks(cairo_t* cr, const Theme& t) {
  Blocks b{};
  UseFont(cr, t.tick_font);
  b.tick = TextHeight(cr);
  UseFont(cr, t.label_font);
  b.label = TextHeight(cr);
  UseFont(cr, t.title_font, true);
  b.title = TextHeight(cr);
  return b;
}

// The title as drawn: the panel's letter, when the figure letters its panels, then the title.
std::string ShownTitle(const AxesState& a) {
  if (a.letter.empty()) return a.title;
  return a.title.empty() ? a.letter : a.letter + " " + a.title;
}

double TopMargin(const AxesState& a, const Theme& t, const Blocks& b) {
  double top = ShownTitle(a).empty() ? t.pad : t.pad + b.title + 0.8 * t.pad;
  if (a.legend_above_height > 0) top += a.legend_above_height + 0.6 * t.pad;
  return top;
}

double BottomMargin(const AxesState& a, const Theme& t, const Blocks& b) {
  double bottom = t.tick_len + 0.4 * t.pad + b.tick + 0.5 * t.pad;
  if (!a.xlabel.empty()) bottom += 0.5 * t.pad + b.label;
  return bottom;
}

void LayoutAxes(cairo_t* cr, const Theme& t, AxesState& a, const Rect& cell) {
  a.cell = cell;
  a.x = EffectiveX(a);
  a.y = EffectiveY(a);
  const Blocks b = MeasureBlocks(cr, t);

  a.legend_outside_width = 0.0;
  a.legend_above_height = 0.0;
  const auto entries = a.legend ? CollectLegend(a) : std::vector<LegendEntry>{};
  if (!entries.empty() && a.legend_position == LegendPosition::kOutsideRight) {
    a.legend_outside_width =
        MeasureLegend(cr, t, entries, 0.25 * cell.width, false, 0.0).width + t.pad;
  }
  if (!entries.empty() && a.legend_position == LegendPosition::kAbove) {
    const double w = std::max(cell.width - 4 * t.pad, 1.0);
    a.legend_above_height = MeasureLegend(cr, t, entries, 0.5 * w, true, w).height;
  }

  const double top = TopMargin(a, t, b);
  const double bottom = BottomMargin(a, t, b);
  const double dx = a.x.hi - a.x.lo, dy = a.y.hi - a.y.lo;
  double left = 4 * t.pad, right = t.pad + a.legend_outside_width;
  double avail_w = 1.0, avail_h = 1.0, bw = 1.0, bh = 1.0;
  // Margins depend on tick labels, tick labels on the box size, the box size on the margins:
  // a few rounds settle it (in practice the second round already changes nothing).
  for (int round = 0; round < 4; ++round) {
    avail_w = std::max(cell.width - left - right, 1.0);
    avail_h = std::max(cell.height - top - bottom, 1.0);
    bw = avail_w, bh = avail_h;
    if (a.equal_aspect) {
      const double scale = std::min(avail_w / dx, avail_h / dy);
      bw = std::clamp(scale * dx, 1.0, avail_w);
      bh = std::clamp(scale * dy, 1.0, avail_h);
    }
    UseFont(cr, t.tick_font);
    a.yticks = MakeTicks(cr, t, a.y, bh, false);
    a.xticks = MakeTicks(cr, t, a.x, bw, true);
    a.ytick_label_width = 0.0;
    for (const auto& l : a.yticks.labels) {
      a.ytick_label_width = std::max(a.ytick_label_width, Advance(cr, l));
    }
    // The last x tick label is centred on its tick and may hang over the box's right edge.
    double overhang = 0.0;
    if (!a.xticks.values.empty()) {
      const double tick_px = (a.xticks.values.back() - a.x.lo) / dx * bw;
      overhang = Advance(cr, a.xticks.labels.back()) / 2 - (bw - tick_px);
    }
    const double new_left = 0.5 * t.pad + (a.ylabel.empty() ? 0.0 : b.label + 0.6 * t.pad) +
                            a.ytick_label_width + 0.4 * t.pad + t.tick_len;
    const double new_right = std::max(t.pad, overhang + 0.3 * t.pad) + a.legend_outside_width;
    if (std::abs(new_left - left) < 0.5 && std::abs(new_right - right) < 0.5) break;
    left = new_left, right = new_right;
  }
  // An equal-aspect box smaller than its space is centred in it.
  a.box = {cell.x + left + (avail_w - bw) / 2, cell.y + top + (avail_h - bh) / 2, bw, bh};
  a.needed_height = top + bh + bottom;
  PlaceAnnotations(cr, t, a);
  a.laid_out = true;
}

// ---------------------------------------------------------------------------------------------
// Axes rendering

void StrokeLine(cairo_t* cr, const AxesState& a, const Item& l, const Theme& t) {
  const double w = SafeWidth(l.size, t.s);
  if (w <= 0 || l.xs.empty()) return;
  const Rect clip = Inflate(a.box, 2 * w + 4);
  bool pen_down = false;
  const std::size_t n = l.xs.size();
  for (std::size_t i = 0; i < n; ++i) {
    const Point q = DataToPixel(a, l.xs[i], l.ys[i]);
    const bool q_ok = Finite(q);
    const bool prev_ok = i > 0 && Finite(DataToPixel(a, l.xs[i - 1], l.ys[i - 1]));
    const bool next_ok = i + 1 < n && Finite(DataToPixel(a, l.xs[i + 1], l.ys[i + 1]));
    if (q_ok && !prev_ok && !next_ok && Inside(clip, q)) {
      // An isolated point: a zero-length segment, which a round cap turns into a dot.
      cairo_move_to(cr, q[0], q[1]);
      cairo_line_to(cr, q[0], q[1]);
      pen_down = false;
      continue;
    }
    if (!q_ok || !prev_ok) {
      pen_down = false;
      continue;
    }
    Point p = DataToPixel(a, l.xs[i - 1], l.ys[i - 1]);
    Point e = q;
    bool p_moved = false, e_moved = false;
    if (!ClipSegment(p, e, clip, &p_moved, &e_moved)) {
      pen_down = false;
      continue;
    }
    if (!pen_down || p_moved) cairo_move_to(cr, p[0], p[1]);
    cairo_line_to(cr, e[0], e[1]);
    pen_down = !e_moved;
  }
  SetColor(cr, l.color);
  SetStroke(cr, l.dash, w);
  cairo_stroke(cr);
}

void DrawItem(cairo_t* cr, const AxesState& a, const Item& item, const Theme& t) {
  switch (item.kind) {
    case Kind::kLine:
      StrokeLine(cr, a, item, t);
      break;
    case Kind::kScatter: {
      const double r = SafeWidth(item.size, t.s);
      if (r <= 0) return;
      const Rect keep = Inflate(a.box, r + 1);
      for (std::size_t i = 0; i < item.xs.size(); ++i) {
        const Point q = DataToPixel(a, item.xs[i], item.ys[i]);
        if (Finite(q) && Inside(keep, q)) DrawMarker(cr, item.shape, q[0], q[1], r);
      }
      PaintMarkers(cr, item.shape, item.color, r);
      break;
    }
    case Kind::kPolygon: {
      const PolygonStyle& style = item.polygon;
      const double w = SafeWidth(style.stroke_width, t.s);
      const auto px = ClipPolygon(PolygonPixels(a, item), Inflate(a.box, 2 * w + 4));
      if (px.size() < 2) return;
      cairo_move_to(cr, px[0][0], px[0][1]);
      for (std::size_t i = 1; i < px.size(); ++i) cairo_line_to(cr, px[i][0], px[i][1]);
      cairo_close_path(cr);
      SetColor(cr, style.fill);
      cairo_fill_preserve(cr);
      if (w > 0) {
        SetColor(cr, style.stroke);
        SetStroke(cr, style.dash, w);
        cairo_stroke(cr);
      }
      cairo_new_path(cr);
      break;
    }
    case Kind::kHorizontal:
    case Kind::kVertical: {
      const double w = SafeWidth(item.size, t.s);
      const Point c = RulePixel(a, item);
      if (w <= 0 || !Finite(c)) return;
      if (item.kind == Kind::kHorizontal) {
        if (c[1] < a.box.y - w || c[1] > a.box.y + a.box.height + w) return;
        const double y = Snap(c[1], w);
        cairo_move_to(cr, a.box.x, y);
        cairo_line_to(cr, a.box.x + a.box.width, y);
      } else {
        if (c[0] < a.box.x - w || c[0] > a.box.x + a.box.width + w) return;
        const double x = Snap(c[0], w);
        cairo_move_to(cr, x, a.box.y);
        cairo_line_to(cr, x, a.box.y + a.box.height);
      }
      SetColor(cr, item.color);
      SetStroke(cr, item.dash, w);
      cairo_set_line_cap(cr, CAIRO_LINE_CAP_BUTT);  // a round cap would poke through the frame
      cairo_stroke(cr);
      break;
    }
  }
}

void RenderAxes(cairo_t* cr, const Theme& t, const AxesState& a) {
  const Blocks blocks = MeasureBlocks(cr, t);
  const Rect& b = a.box;
  const double frame_w = std::max(1.0, std::round(t.s));

  // Grid, under the data.
  if (a.grid) {
    SetColor(cr, t.grid);
    SetStroke(cr, Dash::kSolid, frame_w);
    cairo_set_line_cap(cr, CAIRO_LINE_CAP_BUTT);
    for (double v : a.xticks.values) {
      const double x = Snap(DataToPixel(a, v, 0)[0], frame_w);
      cairo_move_to(cr, x, b.y);
      cairo_line_to(cr, x, b.y + b.height);
    }
    for (double v : a.yticks.values) {
      const double y = Snap(DataToPixel(a, 0, v)[1], frame_w);
      cairo_move_to(cr, b.x, y);
      cairo_line_to(cr, b.x + b.width, y);
    }
    cairo_stroke(cr);
  }

  // Data, clipped to the plot box.
  cairo_save(cr);
  cairo_rectangle(cr, b.x, b.y, b.width, b.height);
  cairo_clip(cr);
  for (const auto& item : a.items) DrawItem(cr, a, item, t);
  cairo_restore(cr);

  // Annotations: on top, may run a little past the box but not out of the panel's cell.
  cairo_save(cr);
  cairo_rectangle(cr, a.cell.x, a.cell.y, a.cell.width, a.cell.height);
  cairo_clip(cr);
  for (std::size_t i = 0; i < a.texts.size(); ++i) {
    if (!a.text_shown[i]) continue;  // outside the plot, or skipped for an overlap
    const detail::TextItem& txt = a.texts[i];
    UseFont(cr, AnnotationSize(txt, t));
    SetColor(cr, txt.style.color);
    const Point at = AnnotationAnchor(a, txt);
    DrawText(cr, txt.text, at[0], at[1], txt.style.halign, txt.style.valign);
  }
  cairo_restore(cr);

  // Frame and ticks.
  SetColor(cr, t.frame);
  SetStroke(cr, Dash::kSolid, frame_w);
  cairo_set_line_cap(cr, CAIRO_LINE_CAP_SQUARE);
  const double fx0 = Snap(b.x, frame_w), fx1 = Snap(b.x + b.width, frame_w);
  const double fy0 = Snap(b.y, frame_w), fy1 = Snap(b.y + b.height, frame_w);
  cairo_rectangle(cr, fx0, fy0, fx1 - fx0, fy1 - fy0);
  cairo_stroke(cr);
  cairo_set_line_cap(cr, CAIRO_LINE_CAP_BUTT);
  for (double v : a.xticks.values) {
    const double x = Snap(DataToPixel(a, v, 0)[0], frame_w);
    cairo_move_to(cr, x, fy1);
    cairo_line_to(cr, x, fy1 + t.tick_len);
  }
  for (double v : a.yticks.values) {
    const double y = Snap(DataToPixel(a, 0, v)[1], frame_w);
    cairo_move_to(cr, fx0, y);
    cairo_line_to(cr, fx0 - t.tick_len, y);
  }
  cairo_stroke(cr);

  SetColor(cr, t.text);
  UseFont(cr, t.tick_font);
  for (std::size_t i = 0; i < a.xticks.values.size(); ++i) {
    const double x = DataToPixel(a, a.xticks.values[i], 0)[0];
    DrawText(cr, a.xticks.labels[i], x, fy1 + t.tick_len + 0.4 * t.pad, HAlign::kCenter,
             VAlign::kTop);
  }
  for (std::size_t i = 0; i < a.yticks.values.size(); ++i) {
    const double y = DataToPixel(a, 0, a.yticks.values[i])[1];
    DrawText(cr, a.yticks.labels[i], fx0 - t.tick_len - 0.4 * t.pad, y, HAlign::kRight,
             VAlign::kMiddle);
  }

  // Axis labels and title are centred on the box (not the cell) so that they follow an
  // equal-aspect box, but shifted where needed to stay inside the cell, off the neighbours.
  const auto centre_in = [](double centre, double length, double lo, double hi) {
    return std::clamp(centre, lo + length / 2, std::max(lo + length / 2, hi - length / 2));
  };
  if (!a.xlabel.empty()) {
    UseFont(cr, t.label_font);
    const std::string s = Ellipsize(cr, a.xlabel, a.cell.width);
    const double x =
        centre_in(b.x + b.width / 2, Advance(cr, s), a.cell.x, a.cell.x + a.cell.width);
    const double y = fy1 + t.tick_len + 0.4 * t.pad + blocks.tick + 0.5 * t.pad;
    DrawText(cr, s, x, y, HAlign::kCenter, VAlign::kTop);
  }
  if (!a.ylabel.empty()) {
    UseFont(cr, t.label_font);
    // Not below the box: that corner belongs to the x tick labels.
    const double bottom = b.y + b.height;
    const std::string s = Ellipsize(cr, a.ylabel, bottom - a.cell.y);
    const double x =
        fx0 - t.tick_len - 0.4 * t.pad - a.ytick_label_width - 0.6 * t.pad - blocks.label;
    const double y = centre_in(b.y + b.height / 2, Advance(cr, s), a.cell.y, bottom);
    DrawText(cr, s, x, y, HAlign::kCenter, VAlign::kTop, -std::numbers::pi / 2);
  }
  if (const std::string title = ShownTitle(a); !title.empty()) {
    UseFont(cr, t.title_font, true);
    const std::string s = Ellipsize(cr, title, a.cell.width);
    const double x =
        centre_in(b.x + b.width / 2, Advance(cr, s), a.cell.x, a.cell.x + a.cell.width);
    const double y = b.y - a.legend_above_height - (a.legend_above_height > 0 ? 0.6 * t.pad : 0) -
                     0.8 * t.pad - Descent(cr);
    DrawText(cr, s, x, y, HAlign::kCenter, VAlign::kBottom);
  }

  // Legend.
  const auto entries = a.legend ? CollectLegend(a) : std::vector<LegendEntry>{};
  if (entries.empty()) return;
  switch (a.legend_position) {
    case LegendPosition::kOutsideRight: {
      const auto lb = MeasureLegend(cr, t, entries, 0.25 * a.cell.width, false, 0.0);
      DrawLegend(cr, t, entries, lb, b.x + b.width + t.pad, b.y, true);
      break;
    }
    case LegendPosition::kAbove: {
      const double w = std::max(a.cell.width - 4 * t.pad, 1.0);
      const auto lb = MeasureLegend(cr, t, entries, 0.5 * w, true, w);
      // Centred over the box when it fits, else starting at the cell's left edge.
      const double x = std::max(a.cell.x + t.pad, b.x + (b.width - lb.width) / 2);
      DrawLegend(cr, t, entries, lb, x, b.y - 0.6 * t.pad - lb.height, false);
      break;
    }
    default: {
      const auto lb = MeasureLegend(cr, t, entries, 0.45 * b.width, false, 0.0);
      const Point o = BestLegendOrigin(a, lb, 0.6 * t.pad, a.legend_position);
      DrawLegend(cr, t, entries, lb, o[0], o[1], true);
      break;
    }
  }
}

void RenderFigure(cairo_t* cr, const Theme& t, int width, int height, const std::string& title,
                  const std::vector<AxesState*>& axes) {
  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_paint(cr);
  if (!title.empty()) {
    UseFont(cr, t.figure_title_font, true);
    SetColor(cr, t.text);
    DrawText(cr, Ellipsize(cr, title, width - 2 * t.pad), width / 2.0, t.pad, HAlign::kCenter,
             VAlign::kTop);
  }
  for (const AxesState* a : axes) RenderAxes(cr, t, *a);
  (void)height;
}

std::string ErrnoText(int err) { return std::error_code(err, std::generic_category()).message(); }

cairo_status_t WriteToFile(void* closure, const unsigned char* data, unsigned int length) {
  return std::fwrite(data, 1, length, static_cast<std::FILE*>(closure)) == length
             ? CAIRO_STATUS_SUCCESS
             : CAIRO_STATUS_WRITE_ERROR;
}

// Opens `path` for writing, runs `write` with the FILE, and turns every failure (open, write,
// close) into a runtime_error naming the file; a half-written file is removed.
template <typename Write>
void WriteFile(const std::string& path, const char* what, Write write) {
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (f == nullptr) {
    throw std::runtime_error(std::string("plot: cannot open ") + what + " file '" + path +
                             "' for writing: " + ErrnoText(errno));
  }
  const cairo_status_t status = write(f);
  const int write_errno = errno;
  const bool closed = std::fclose(f) == 0;
  if (status != CAIRO_STATUS_SUCCESS || !closed) {
    std::remove(path.c_str());
    const std::string reason =
        status != CAIRO_STATUS_SUCCESS
            ? std::string(cairo_status_to_string(status)) + " (" + ErrnoText(write_errno) + ")"
            : ErrnoText(errno);
    throw std::runtime_error(std::string("plot: cannot write ") + what + " file '" + path +
                             "': " + reason);
  }
}

void CheckSurface(cairo_surface_t* s, const std::string& path) {
  if (cairo_surface_status(s) != CAIRO_STATUS_SUCCESS) {
    throw std::runtime_error("plot: cannot create the surface for '" + path +
                             "': " + cairo_status_to_string(cairo_surface_status(s)));
  }
}

void CheckWeights(const std::vector<double>& w, int n, const char* what) {
  if (static_cast<int>(w.size()) != n) {
    throw std::invalid_argument(std::string("plot: need one weight per ") + what);
  }
  for (double v : w) {
    if (!std::isfinite(v) || !(v > 0)) {
      throw std::invalid_argument(std::string("plot: ") + what + " weights must be positive");
    }
  }
}

void CheckSizes(std::span<const double> xs, std::span<const double> ys, const char* what) {
  if (xs.size() != ys.size()) {
    throw std::invalid_argument(std::string("plot: ") + what + ": xs has " +
                                std::to_string(xs.size()) + " values, ys " +
                                std::to_string(ys.size()));
  }
}

// "(a)", "(b)", ..., "(z)", "(aa)", "(ab)", ...: the i-th panel's letter (bijective base 26).
std::string PanelLetter(std::size_t i) {
  std::string s;
  for (std::size_t n = i + 1; n > 0; n = (n - 1) / 26) {
    s.insert(s.begin(), static_cast<char>('a' + (n - 1) % 26));
  }
  return "(" + s + ")";
}

Range CheckedRange(double lo, double hi, const char* axis) {
  if (!std::isfinite(lo) || !std::isfinite(hi) || !(lo < hi)) {
    throw std::invalid_argument(std::string("plot: ") + axis + " limits need finite lo < hi, got " +
                                std::to_string(lo) + ", " + std::to_string(hi));
  }
  return {lo, hi};
}

}  // namespace

// -----------------------------------------------------------------------------------------------
// Free functions

std::vector<double> NiceTicks(double lo, double hi, int max_count) {
  Range r{lo, hi};
  if (std::isfinite(lo) && std::isfinite(hi) && hi >= lo) {
    if (const auto widened = WidenedDegenerate(lo, hi)) r = *widened;
  }
  double step = 0.0;
  return TicksWithStep(r.lo, r.hi, max_count, &step);
}

std::array<std::array<double, 2>, 4> OrientedRectangle(double cx, double cy, double heading,
                                                       double length, double width) {
  const double c = std::cos(heading), s = std::sin(heading);
  const double hl = length / 2, hw = width / 2;
  const double local[4][2] = {{hl, -hw}, {hl, hw}, {-hl, hw}, {-hl, -hw}};
  std::array<std::array<double, 2>, 4> out{};
  for (int i = 0; i < 4; ++i) {
    out[static_cast<std::size_t>(i)] = {cx + c * local[i][0] - s * local[i][1],
                                        cy + s * local[i][0] + c * local[i][1]};
  }
  return out;
}

// -----------------------------------------------------------------------------------------------
// Axes

Color Axes::NextColor(const std::optional<Color>& requested) {
  if (requested) return *requested;
  return Color::Series(state_.next_color++);
}

void Axes::Line(std::span<const double> xs, std::span<const double> ys, LineStyle style) {
  CheckSizes(xs, ys, "Line");
  Item item;
  item.kind = Kind::kLine;
  item.xs.assign(xs.begin(), xs.end());
  item.ys.assign(ys.begin(), ys.end());
  item.color = NextColor(style.color);
  item.size = style.width;
  item.dash = style.dash;
  item.label = SanitizeText(style.label);
  state_.items.push_back(std::move(item));
  state_.laid_out = false;
}

void Axes::Scatter(std::span<const double> xs, std::span<const double> ys, MarkerStyle style) {
  CheckSizes(xs, ys, "Scatter");
  Item item;
  item.kind = Kind::kScatter;
  item.xs.assign(xs.begin(), xs.end());
  item.ys.assign(ys.begin(), ys.end());
  item.color = NextColor(style.color);
  item.size = style.radius;
  item.shape = style.shape;
  item.label = SanitizeText(style.label);
  state_.items.push_back(std::move(item));
  state_.laid_out = false;
}

void Axes::Polygon(std::span<const std::array<double, 2>> points, PolygonStyle style) {
  Item item;
  item.kind = Kind::kPolygon;
  for (const auto& p : points) {
    if (std::isfinite(p[0]) && std::isfinite(p[1])) {
      item.xs.push_back(p[0]);
      item.ys.push_back(p[1]);
    }
  }
  item.label = SanitizeText(style.label);
  item.color = style.stroke;
  item.dash = style.dash;
  item.polygon = std::move(style);
  state_.items.push_back(std::move(item));
  state_.laid_out = false;
}

void Axes::Polygon(std::span<const double> xs, std::span<const double> ys, PolygonStyle style) {
  CheckSizes(xs, ys, "Polygon");
  std::vector<std::array<double, 2>> points;
  for (std::size_t i = 0; i < xs.size(); ++i) points.push_back({xs[i], ys[i]});
  Polygon(points, std::move(style));
}

void Axes::HorizontalLine(double y, LineStyle style) {
  Item item;
  item.kind = Kind::kHorizontal;
  item.value = y;
  item.color = NextColor(style.color);
  item.size = style.width;
  item.dash = style.dash;
  item.label = SanitizeText(style.label);
  state_.items.push_back(std::move(item));
  state_.laid_out = false;
}

void Axes::VerticalLine(double x, LineStyle style) {
  HorizontalLine(x, std::move(style));
  state_.items.back().kind = Kind::kVertical;
}

void Axes::Text(double x, double y, std::string text, TextStyle style) {
  state_.texts.push_back(detail::TextItem{x, y, SanitizeText(text), style});
  state_.laid_out = false;
}

void Axes::SetTitle(std::string title) {
  state_.title = SanitizeText(title);
  state_.laid_out = false;
}

void Axes::SetXLabel(std::string label) {
  state_.xlabel = SanitizeText(label);
  state_.laid_out = false;
}

void Axes::SetYLabel(std::string label) {
  state_.ylabel = SanitizeText(label);
  state_.laid_out = false;
}

void Axes::SetXLimits(double lo, double hi) {
  state_.xlim = CheckedRange(lo, hi, "x");
  state_.laid_out = false;
}

void Axes::SetYLimits(double lo, double hi) {
  state_.ylim = CheckedRange(lo, hi, "y");
  state_.laid_out = false;
}

void Axes::AutoXLimits() {
  state_.xlim.reset();
  state_.laid_out = false;
}

void Axes::AutoYLimits() {
  state_.ylim.reset();
  state_.laid_out = false;
}

void Axes::SetEqualAspect(bool equal) {
  state_.equal_aspect = equal;
  state_.laid_out = false;
}

void Axes::SetGrid(bool on) {
  state_.grid = on;
  state_.laid_out = false;
}

void Axes::SetLegend(bool on, LegendPosition position) {
  state_.legend = on;
  state_.legend_position = position;
  state_.laid_out = false;
}

Range Axes::XLimits() const { return EffectiveX(state_); }
Range Axes::YLimits() const { return EffectiveY(state_); }

Rect Axes::PlotArea() const {
  if (!state_.laid_out) throw std::logic_error("plot: Axes::PlotArea needs Figure::Layout first");
  return state_.box;
}

std::array<double, 2> Axes::ToPixel(double x, double y) const {
  if (!state_.laid_out) throw std::logic_error("plot: Axes::ToPixel needs Figure::Layout first");
  return DataToPixel(state_, x, y);
}

std::vector<double> Axes::XTicks() const {
  if (!state_.laid_out) throw std::logic_error("plot: Axes::XTicks needs Figure::Layout first");
  return state_.xticks.values;
}

std::vector<double> Axes::YTicks() const {
  if (!state_.laid_out) throw std::logic_error("plot: Axes::YTicks needs Figure::Layout first");
  return state_.yticks.values;
}

std::string Axes::DrawnTitle() const {
  if (!state_.laid_out) throw std::logic_error("plot: Axes::DrawnTitle needs Figure::Layout first");
  return ShownTitle(state_);
}

std::vector<Rect> Axes::TextBoxes() const {
  if (!state_.laid_out) throw std::logic_error("plot: Axes::TextBoxes needs Figure::Layout first");
  std::vector<Rect> out;
  for (std::size_t i = 0; i < state_.texts.size(); ++i) {
    if (state_.text_shown[i]) out.push_back(state_.text_boxes[i]);
  }
  return out;
}

// -----------------------------------------------------------------------------------------------
// Figure

Figure::Figure(int width_px, int height_px, int rows, int cols)
    : width_(width_px), height_(height_px), rows_(rows), cols_(cols) {
  if (width_px <= 0 || height_px <= 0 || width_px > 32767 || height_px > 32767) {
    throw std::invalid_argument("plot: figure size must be 1..32767 px a side");
  }
  if (rows <= 0 || cols <= 0) throw std::invalid_argument("plot: figure grid must be >= 1 x 1");
  row_weights_.assign(static_cast<std::size_t>(rows), 1.0);
  col_weights_.assign(static_cast<std::size_t>(cols), 1.0);
}

Figure::Figure(Figure&&) noexcept = default;
Figure& Figure::operator=(Figure&&) noexcept = default;
Figure::~Figure() = default;

Axes& Figure::AddAxes(int row, int col, int rowspan, int colspan) {
  if (row < 0 || col < 0 || rowspan < 1 || colspan < 1 || row > rows_ - rowspan ||
      col > cols_ - colspan) {
    throw std::out_of_range("plot: axes at row " + std::to_string(row) + " col " +
                            std::to_string(col) + " span " + std::to_string(rowspan) + "x" +
                            std::to_string(colspan) + " is outside the " + std::to_string(rows_) +
                            "x" + std::to_string(cols_) + " grid");
  }
  axes_.push_back(std::unique_ptr<Axes>(new Axes()));
  auto& s = axes_.back()->state_;
  s.row = row, s.col = col, s.rowspan = rowspan, s.colspan = colspan;
  return *axes_.back();
}

void Figure::SetTitle(std::string title) { title_ = SanitizeText(title); }

void Figure::SetPanelLetters(bool on) { panel_letters_ = on; }

void Figure::SetRowWeights(std::vector<double> weights) {
  CheckWeights(weights, rows_, "row");
  row_weights_ = std::move(weights);
}

void Figure::SetColWeights(std::vector<double> weights) {
  CheckWeights(weights, cols_, "column");
  col_weights_ = std::move(weights);
}

void Figure::SetFontScale(double scale) {
  if (!std::isfinite(scale) || !(scale > 0)) {
    throw std::invalid_argument("plot: font scale must be positive");
  }
  font_scale_ = scale;
}

double Figure::FontScale() const {
  if (font_scale_) return *font_scale_;
  return std::clamp(std::sqrt(static_cast<double>(width_) * height_) / 1000.0, 0.8, 4.0);
}

std::vector<detail::AxesState*> Figure::States() {
  std::vector<detail::AxesState*> out;
  for (auto& a : axes_) out.push_back(&a->state_);
  return out;
}

void Figure::Layout() {
  // Letters in reading order, whatever order the panels were added in.
  std::vector<detail::AxesState*> order = States();
  std::stable_sort(order.begin(), order.end(), [](const auto* p, const auto* q) {
    return std::pair(p->row, p->col) < std::pair(q->row, q->col);
  });
  for (std::size_t i = 0; i < order.size(); ++i) {
    order[i]->letter = panel_letters_ ? PanelLetter(i) : std::string();
  }

  const Theme t = MakeTheme(FontScale());
  SurfacePtr surface(cairo_image_surface_create(CAIRO_FORMAT_RGB24, 1, 1));
  ContextPtr cr(cairo_create(surface.get()));

  double top = 0.5 * t.pad;
  if (!title_.empty()) {
    UseFont(cr.get(), t.figure_title_font, true);
    top = t.pad + TextHeight(cr.get()) + 0.5 * t.pad;
  }
  const double left = 0.5 * t.pad, right = width_ - 0.5 * t.pad, bottom = height_ - 0.5 * t.pad;
  const double col_gap = 1.5 * t.pad, row_gap = 0.5 * t.pad;

  auto split = [](double total, const std::vector<double>& w, double gap) {
    double sum = 0.0;
    for (double v : w) sum += v;
    const double avail = std::max(total - gap * static_cast<double>(w.size() - 1), 1.0);
    std::vector<double> out;
    for (double v : w) out.push_back(avail * v / sum);
    return out;
  };
  const std::vector<double> col_w = split(right - left, col_weights_, col_gap);
  std::vector<double> row_h = split(bottom - top, row_weights_, row_gap);

  auto place = [&] {
    for (auto& ax : axes_) {
      auto& s = ax->state_;
      double x = left, y = top, w = 0.0, h = 0.0;
      for (int c = 0; c < s.col; ++c) x += col_w[static_cast<std::size_t>(c)] + col_gap;
      for (int r = 0; r < s.row; ++r) y += row_h[static_cast<std::size_t>(r)] + row_gap;
      for (int c = s.col; c < s.col + s.colspan; ++c) w += col_w[static_cast<std::size_t>(c)];
      for (int r = s.row; r < s.row + s.rowspan; ++r) h += row_h[static_cast<std::size_t>(r)];
      w += col_gap * (s.colspan - 1);
      h += row_gap * (s.rowspan - 1);
      LayoutAxes(cr.get(), t, s, {x, y, w, h});
    }
  };
  place();

  // A row holding only equal-aspect panels that are flatter than the row (a corridor) gives the
  // height they do not use to the other rows, instead of leaving white bands around them.
  std::vector<bool> compact(row_h.size(), false);
  std::vector<double> new_h = row_h;
  double freed = 0.0;
  for (int r = 0; r < rows_; ++r) {
    double need = 0.0;
    bool any = false, all_flat = true;
    for (auto& ax : axes_) {
      const auto& s = ax->state_;
      if (r < s.row || r >= s.row + s.rowspan) continue;
      any = true;
      all_flat = all_flat && s.rowspan == 1 && s.equal_aspect;
      need = std::max(need, s.needed_height);
    }
    const auto ri = static_cast<std::size_t>(r);
    if (any && all_flat && need + 1.0 < row_h[ri]) {
      compact[ri] = true;
      freed += row_h[ri] - need;
      new_h[ri] = need;
    }
  }
  double other_weight = 0.0;
  for (std::size_t r = 0; r < row_h.size(); ++r) {
    if (!compact[r]) other_weight += row_weights_[r];
  }
  if (freed > 0.0 && other_weight > 0.0) {
    for (std::size_t r = 0; r < row_h.size(); ++r) {
      if (!compact[r]) new_h[r] += freed * row_weights_[r] / other_weight;
    }
    row_h = new_h;
    place();
  }
}

void Figure::SavePng(const std::string& path) {
  Layout();
  const Theme t = MakeTheme(FontScale());
  // RGB24: figures are opaque, and a PNG without alpha displays the same everywhere.
  SurfacePtr surface(cairo_image_surface_create(CAIRO_FORMAT_RGB24, width_, height_));
  CheckSurface(surface.get(), path);
  ContextPtr cr(cairo_create(surface.get()));
  RenderFigure(cr.get(), t, width_, height_, title_, States());
  cairo_surface_flush(surface.get());
  WriteFile(path, "PNG", [&](std::FILE* f) {
    return cairo_surface_write_to_png_stream(surface.get(), WriteToFile, f);
  });
}

void Figure::SaveSvg(const std::string& path) {
#if CAIRO_HAS_SVG_SURFACE
  Layout();
  const Theme t = MakeTheme(FontScale());
  WriteFile(path, "SVG", [&](std::FILE* f) {
    SurfacePtr surface(cairo_svg_surface_create_for_stream(WriteToFile, f, width_, height_));
    if (cairo_surface_status(surface.get()) != CAIRO_STATUS_SUCCESS) {
      return cairo_surface_status(surface.get());
    }
#if CAIRO_VERSION >= CAIRO_VERSION_ENCODE(1, 16, 0)
    // Default is pt, which makes viewers show the figure a third larger than the PNG.
    cairo_svg_surface_set_document_unit(surface.get(), CAIRO_SVG_UNIT_PX);
#endif
    {
      ContextPtr cr(cairo_create(surface.get()));
      RenderFigure(cr.get(), t, width_, height_, title_, States());
    }
    cairo_surface_finish(surface.get());  // the SVG is written here, errors show up here
    return cairo_surface_status(surface.get());
  });
#else
  throw std::runtime_error("plot: cannot write SVG file '" + path +
                           "': cairo was built without SVG support");
#endif
}

bool Figure::SvgSupported() {
#if CAIRO_HAS_SVG_SURFACE
  return true;
#else
  return false;
#endif
}

}  // namespace wardfleet::figures::plot
