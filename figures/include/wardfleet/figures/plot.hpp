#pragma once
// Small 2D plotting on cairo for the figures of the paper reproduction: trajectory panels
// (corridor walls, obstacles, robot footprints with time labels, equal aspect) and time-series
// panels (lines, dashed constraint bounds, legends).
//
// A Figure owns a grid of Axes. An Axes only records what is drawn, in data coordinates; nothing
// is rasterised until SavePng/SaveSvg, so limits, ticks, margins and the legend position can
// depend on all of the data, and the same figure can be written to both formats.
//
// Robustness contract: data never makes drawing fail. Non-finite values are skipped (a line is
// broken at them), empty or zero-range data get sensible limits, over-long texts are shortened
// with an ellipsis and invalid UTF-8 is replaced. Only API misuse (mismatched spans, bad limits,
// bad grid cells) and I/O errors throw.
//
// Pixel coordinates: origin at the top-left corner of the image, x right, y down, in pixels of the
// PNG (one SVG user unit = one pixel).

#include <array>
#include <cstddef>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace wardfleet::figures::plot {

/// An RGBA colour, components in [0, 1].
struct Color {
  double r = 0.0;
  double g = 0.0;
  double b = 0.0;
  double a = 1.0;

  /// From 0xRRGGBB.
  static constexpr Color Hex(unsigned rgb, double alpha = 1.0) {
    return {static_cast<double>((rgb >> 16) & 0xFFu) / 255.0,
            static_cast<double>((rgb >> 8) & 0xFFu) / 255.0,
            static_cast<double>(rgb & 0xFFu) / 255.0, alpha};
  }
  constexpr Color WithAlpha(double alpha) const { return {r, g, b, alpha}; }

  static constexpr Color Black() { return Hex(0x000000); }
  static constexpr Color White() { return Hex(0xFFFFFF); }
  static constexpr Color Grey() { return Hex(0x808080); }
  static constexpr Color DarkGrey() { return Hex(0x404040); }
  static constexpr Color LightGrey() { return Hex(0xD0D0D0); }
  /// Pure red; for tests and for things that must shout. Prefer Vermillion in figures.
  static constexpr Color Red() { return Hex(0xFF0000); }
  // The Okabe-Ito colours (colour-blind safe).
  static constexpr Color Orange() { return Hex(0xE69F00); }
  static constexpr Color SkyBlue() { return Hex(0x56B4E9); }
  static constexpr Color Green() { return Hex(0x009E73); }
  static constexpr Color Yellow() { return Hex(0xF0E442); }
  static constexpr Color Blue() { return Hex(0x0072B2); }
  static constexpr Color Vermillion() { return Hex(0xD55E00); }
  static constexpr Color Purple() { return Hex(0xCC79A7); }

  /// The i-th colour of the series cycle (Okabe-Ito without yellow, which is unreadable on white;
  /// repeats after 7): blue, vermillion, green, purple, orange, sky blue, black.
  static constexpr Color Series(std::size_t i) {
    constexpr unsigned kCycle[] = {0x0072B2, 0xD55E00, 0x009E73, 0xCC79A7,
                                   0xE69F00, 0x56B4E9, 0x000000};
    return Hex(kCycle[i % (sizeof(kCycle) / sizeof(kCycle[0]))]);
  }
};

enum class Dash { kSolid, kDashed, kDotted, kDashDot };

struct LineStyle {
  /// Unset: the next colour of the axes' Color::Series cycle.
  std::optional<Color> color = std::nullopt;
  double width = 1.5;  ///< px (at font scale 1; see Figure::SetFontScale)
  Dash dash = Dash::kSolid;
  std::string label = {};  ///< legend entry; empty: not in the legend
};

enum class Marker { kCircle, kSquare, kCross };

struct MarkerStyle {
  /// Unset: the next colour of the axes' Color::Series cycle.
  std::optional<Color> color = std::nullopt;
  double radius = 3.0;  ///< px (at font scale 1)
  Marker shape = Marker::kCircle;
  std::string label = {};
};

struct PolygonStyle {
  Color fill = Color::Blue().WithAlpha(0.25);  ///< alpha 0: not filled
  Color stroke = Color::Blue();
  double stroke_width = 1.0;  ///< px (at font scale 1); 0: no outline
  Dash dash = Dash::kSolid;
  std::string label = {};
};

enum class HAlign { kLeft, kCenter, kRight };
enum class VAlign { kTop, kMiddle, kBottom };

/// A text annotation anchored at a data point. The alignment says which point of the text's box
/// sits at the anchor (kBottom: the baseline); the offset then moves it in pixels, +y up, so that
/// a label can sit beside a marker without touching it.
struct TextStyle {
  Color color = Color::DarkGrey();
  double size = 0.0;  ///< px; 0: the figure's annotation size
  HAlign halign = HAlign::kLeft;
  VAlign valign = VAlign::kBottom;
  double offset_x = 0.0;  ///< px, +x right
  double offset_y = 0.0;  ///< px, +y up
  /// Left out when its box would overlap the box of another annotation: of the axes' texts, every
  /// one without this is drawn, then those with it in the order they were added, each only if it
  /// is clear of all drawn so far. For labels that may be thinned out, such as time marks along a
  /// path: the ones that fit are kept, the first ones first.
  bool skip_if_overlapping = false;
};

/// Where the legend goes. kBest picks the inside position that covers the least data. The two
/// outside positions take space from the plot area instead of covering it: kOutsideRight is a
/// column right of the plot, kAbove a row (wrapped when needed) between the title and the plot,
/// which suits wide, flat panels such as a corridor.
enum class LegendPosition {
  kBest,
  kUpperRight,
  kUpperLeft,
  kLowerLeft,
  kLowerRight,
  kOutsideRight,
  kAbove
};

struct Range {
  double lo = 0.0;
  double hi = 1.0;
};

/// Pixels, origin top-left.
struct Rect {
  double x = 0.0;
  double y = 0.0;
  double width = 0.0;
  double height = 0.0;
};

/// "Nice" tick values (multiples of 1, 2 or 5 x 10^k) inside [lo, hi]: up to about `max_count`
/// of them, but never fewer than 3, so that every axis reads whatever its range. A zero or
/// vanishing range (hi - lo below 1e-12 of the values) is first widened the way the automatic
/// limits widen it: to the value +-10%, or +-0.5 around 0. Empty when lo, hi are not finite or
/// hi < lo.
std::vector<double> NiceTicks(double lo, double hi, int max_count);

/// The four corners, counter-clockwise, of the rectangle centred at (cx, cy) with `length` along
/// `heading` (rad from +x) and `width` across it: a robot footprint or a rotated obstacle.
std::array<std::array<double, 2>, 4> OrientedRectangle(double cx, double cy, double heading,
                                                       double length, double width);

namespace detail {
// What an Axes records; internal, in the header only because Axes holds it by value.

// One drawn thing. A plain tagged struct rather than a std::variant: GCC 12 reports false
// -Wmaybe-uninitialized warnings (fatal under -Werror) when moving variants of these types.
struct Item {
  enum class Kind { kLine, kScatter, kPolygon, kHorizontal, kVertical };
  Kind kind = Kind::kLine;
  std::vector<double> xs, ys;  // line points, marker positions or polygon vertices
  double value = 0.0;          // kHorizontal: y, kVertical: x
  Color color;                 // line, marker or rule colour
  double size = 1.5;           // line width or marker radius, px at font scale 1
  Dash dash = Dash::kSolid;
  Marker shape = Marker::kCircle;
  PolygonStyle polygon;  // kPolygon
  std::string label;
};
struct TextItem {
  double x = 0.0, y = 0.0;
  std::string text;
  TextStyle style;
};

struct Ticks {
  std::vector<double> values;
  std::vector<std::string> labels;
};

struct AxesState {
  std::vector<Item> items;      // drawn in insertion order: the caller controls what is on top
  std::vector<TextItem> texts;  // drawn after all items, so labels stay readable
  std::string title, xlabel, ylabel;
  std::string letter;  // "(c)", set by Figure::Layout when the figure letters its panels
  std::optional<Range> xlim, ylim;
  bool equal_aspect = false;
  bool grid = true;
  bool legend = false;
  LegendPosition legend_position = LegendPosition::kBest;
  std::size_t next_color = 0;
  int row = 0, col = 0, rowspan = 1, colspan = 1;

  // Written by Figure::Layout; `laid_out` is cleared by every change to the axes.
  bool laid_out = false;
  Rect cell, box;
  Range x, y;
  Ticks xticks, yticks;
  double ytick_label_width = 0.0;
  double needed_height = 0.0;  // of the cell, for an equal-aspect box
  double legend_outside_width = 0.0, legend_above_height = 0.0;
  std::vector<bool> text_shown;  // per text: inside the plot and not skipped for an overlap
  std::vector<Rect> text_boxes;  // per text: its box in pixels
};
}  // namespace detail

/// One panel. Obtained from Figure::AddAxes; lives as long as the figure.
class Axes {
 public:
  Axes(const Axes&) = delete;
  Axes& operator=(const Axes&) = delete;

  /// A polyline through (xs[i], ys[i]), broken at points with a non-finite coordinate (an isolated
  /// point is drawn as a dot). Throws std::invalid_argument when the spans differ in size.
  void Line(std::span<const double> xs, std::span<const double> ys, LineStyle style = {});
  /// Markers at (xs[i], ys[i]); points with a non-finite coordinate are skipped.
  void Scatter(std::span<const double> xs, std::span<const double> ys, MarkerStyle style = {});
  /// A closed polygon; vertices with a non-finite coordinate are dropped.
  void Polygon(std::span<const std::array<double, 2>> points, PolygonStyle style = {});
  void Polygon(std::span<const double> xs, std::span<const double> ys, PolygonStyle style = {});
  /// A line across the whole plot at y (a constraint bound); y counts for the auto y-limits.
  void HorizontalLine(double y, LineStyle style = {});
  /// A line across the whole plot at x (an event time); x counts for the auto x-limits.
  void VerticalLine(double x, LineStyle style = {});
  /// An annotation at a data point, drawn on top of everything. Does not affect the limits.
  void Text(double x, double y, std::string text, TextStyle style = {});

  void SetTitle(std::string title);
  void SetXLabel(std::string label);
  void SetYLabel(std::string label);
  /// Fixed limits. Throws std::invalid_argument unless lo < hi, both finite.
  void SetXLimits(double lo, double hi);
  void SetYLimits(double lo, double hi);
  /// Back to automatic limits: the finite data range plus 5% each side.
  void AutoXLimits();
  void AutoYLimits();
  /// One data unit is as long in x as in y. The plot box shrinks to the data's shape (it is never
  /// filled with empty data range), and Figure::Layout gives the height a flat equal-aspect row
  /// does not need to the other rows.
  void SetEqualAspect(bool equal);
  void SetGrid(bool on);
  void SetLegend(bool on, LegendPosition position = LegendPosition::kBest);

  /// The limits that will be drawn: the fixed ones, or automatic from the finite data.
  Range XLimits() const;
  Range YLimits() const;

  /// After Figure::Layout (or a Save), with no change since: the plot box in image pixels, and
  /// the image pixel of a data point. Throw std::logic_error otherwise.
  Rect PlotArea() const;
  std::array<double, 2> ToPixel(double x, double y) const;
  /// After Figure::Layout, as PlotArea: the tick values drawn on each axis.
  std::vector<double> XTicks() const;
  std::vector<double> YTicks() const;
  /// After Figure::Layout, as PlotArea: the pixel boxes of the annotations that will be drawn, in
  /// the order they were added (texts outside the plot, or skipped for an overlap, are not in it).
  std::vector<Rect> TextBoxes() const;
  /// After Figure::Layout, as PlotArea: the title as drawn, with the panel's letter when the
  /// figure letters its panels ("(c) heading").
  std::string DrawnTitle() const;

 private:
  friend class Figure;
  Axes() = default;
  Color NextColor(const std::optional<Color>& requested);

  detail::AxesState state_;
};

/// A width x height pixel image holding a rows x cols grid of Axes.
class Figure {
 public:
  /// Throws std::invalid_argument unless width, height, rows and cols are positive (and the image
  /// at most 32767 px a side, cairo's limit).
  Figure(int width_px, int height_px, int rows = 1, int cols = 1);
  Figure(Figure&&) noexcept;
  Figure& operator=(Figure&&) noexcept;
  ~Figure();

  /// A panel covering rows [row, row + rowspan) and columns [col, col + colspan). Throws
  /// std::out_of_range when that is not inside the grid. The reference stays valid as long as the
  /// figure.
  Axes& AddAxes(int row = 0, int col = 0, int rowspan = 1, int colspan = 1);

  void SetTitle(std::string title);
  /// On: every panel's title starts with its letter, (a), (b), (c), ... in reading order (by the
  /// row, then the column, of its top-left cell; panels in the same cell in the order added), so
  /// that no two panels share a letter and none is skipped. Default off.
  void SetPanelLetters(bool on);
  /// Relative row heights / column widths; default all 1. Throws std::invalid_argument unless
  /// there is one positive finite weight per row (column).
  void SetRowWeights(std::vector<double> weights);
  void SetColWeights(std::vector<double> weights);
  /// Multiplies every font size, line width, marker size and margin. Default: from the image
  /// size, sqrt(width * height) / 1000 clamped to [0.8, 4], so that a 1600 x 1200 figure stays
  /// readable when scaled down into a paper column and a small one stays legible.
  /// Throws std::invalid_argument unless positive and finite.
  void SetFontScale(double scale);
  double FontScale() const;

  /// Computes limits, ticks, margins and plot boxes of all axes (the saves do it themselves);
  /// call it to use Axes::ToPixel / PlotArea.
  void Layout();

  /// Write the figure. Throw std::runtime_error naming the path when the file cannot be written;
  /// SaveSvg also when cairo was built without SVG support (see SvgSupported).
  void SavePng(const std::string& path);
  void SaveSvg(const std::string& path);
  static bool SvgSupported();

 private:
  std::vector<detail::AxesState*> States();

  int width_ = 0, height_ = 0, rows_ = 1, cols_ = 1;
  std::string title_;
  bool panel_letters_ = false;
  std::vector<double> row_weights_, col_weights_;
  std::optional<double> font_scale_;
  std::vector<std::unique_ptr<Axes>> axes_;  // unique_ptr: AddAxes hands out stable references
};

}  // namespace wardfleet::figures::plot
