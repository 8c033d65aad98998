#include "wardfleet/figures/plot.hpp"

#include <cairo.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

// fontconfig (under cairo's toy text API) keeps its configuration for the life of the process
// and LeakSanitizer reports it at exit; that is not a leak of ours. Read only by LSan (sanitized
// builds); an unused function otherwise.
extern "C" const char* __lsan_default_suppressions() { return "leak:libfontconfig.so\n"; }

namespace wardfleet::figures::plot {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

// A fresh file path per test, so tests can run in parallel and leave nothing shared behind.
std::string TempPath(const std::string& ext) {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  const auto dir = std::filesystem::temp_directory_path() / "wardfleet_plot_test";
  std::filesystem::create_directories(dir);
  return (dir / (std::string(info->test_suite_name()) + "_" + info->name() + ext)).string();
}

struct Rgb {
  int r, g, b;
};

// A PNG read back through cairo, as anyone opening the file would see it.
class Image {
 public:
  explicit Image(const std::string& path)
      : surface_(cairo_image_surface_create_from_png(path.c_str()), cairo_surface_destroy) {}
  bool ok() const { return cairo_surface_status(surface_.get()) == CAIRO_STATUS_SUCCESS; }
  int width() const { return cairo_image_surface_get_width(surface_.get()); }
  int height() const { return cairo_image_surface_get_height(surface_.get()); }
  Rgb At(int x, int y) const {
    cairo_surface_flush(surface_.get());
    const unsigned char* data = cairo_image_surface_get_data(surface_.get());
    const int stride = cairo_image_surface_get_stride(surface_.get());
    // RGB24 and ARGB32 are both one native-endian 32-bit word per pixel; the figure is opaque,
    // so premultiplication does not matter.
    std::uint32_t px;
    std::memcpy(&px, data + y * stride + x * 4, sizeof px);
    return {static_cast<int>((px >> 16) & 0xFF), static_cast<int>((px >> 8) & 0xFF),
            static_cast<int>(px & 0xFF)};
  }
  Rgb At(const std::array<double, 2>& p) const {
    return At(static_cast<int>(std::floor(p[0])), static_cast<int>(std::floor(p[1])));
  }

 private:
  std::unique_ptr<cairo_surface_t, decltype(&cairo_surface_destroy)> surface_;
};

bool IsRed(const Rgb& c) { return c.r > 200 && c.g < 60 && c.b < 60; }
bool IsBlue(const Rgb& c) { return c.b > 200 && c.r < 60 && c.g < 60; }
bool IsWhite(const Rgb& c) { return c.r > 250 && c.g > 250 && c.b > 250; }

int CountIf(const Image& img, int x0, int y0, int x1, int y1, bool (*pred)(const Rgb&)) {
  int n = 0;
  for (int y = std::max(0, y0); y < std::min(img.height(), y1); ++y) {
    for (int x = std::max(0, x0); x < std::min(img.width(), x1); ++x) n += pred(img.At(x, y));
  }
  return n;
}

TEST(PlotFigure, SavedPngHasTheRequestedSize) {
  Figure fig(321, 245);
  Axes& ax = fig.AddAxes();
  const std::vector<double> xs = {0, 1, 2}, ys = {0, 1, 4};
  ax.Line(xs, ys);
  const std::string path = TempPath(".png");
  fig.SavePng(path);
  ASSERT_TRUE(std::filesystem::exists(path));
  const Image img(path);
  ASSERT_TRUE(img.ok());
  EXPECT_EQ(img.width(), 321);
  EXPECT_EQ(img.height(), 245);
}

TEST(PlotFigure, RedLineAcrossTheMiddleIsWhereTheTransformSays) {
  Figure fig(400, 300);
  Axes& ax = fig.AddAxes();
  ax.SetXLimits(0, 10);
  ax.SetYLimits(0, 10);
  ax.SetGrid(false);
  const std::vector<double> xs = {0, 10}, ys = {5, 5};
  ax.Line(xs, ys, {.color = Color::Red(), .width = 3.0});
  const std::string path = TempPath(".png");
  fig.SavePng(path);
  const Image img(path);
  ASSERT_TRUE(img.ok());

  for (double x : {1.0, 2.5, 5.0, 7.5, 9.0}) {
    EXPECT_TRUE(IsRed(img.At(ax.ToPixel(x, 5)))) << "x = " << x;
  }
  // Nothing red away from the line, in particular not in the far corner.
  const auto above = ax.ToPixel(0, 7);
  EXPECT_EQ(CountIf(img, 0, 0, img.width(), static_cast<int>(above[1]), IsRed), 0);
  const auto below = ax.ToPixel(0, 3);
  EXPECT_EQ(CountIf(img, 0, static_cast<int>(below[1]), img.width(), img.height(), IsRed), 0);
  EXPECT_TRUE(IsWhite(img.At(img.width() - 2, img.height() - 2)));
  EXPECT_TRUE(IsWhite(img.At(1, 1)));
}

TEST(PlotFigure, LineIsBrokenAtNaN) {
  Figure fig(400, 300);
  Axes& ax = fig.AddAxes();
  ax.SetXLimits(0, 4);
  ax.SetYLimits(0, 10);
  const std::vector<double> xs = {0, 1, 2, 3, 4}, ys = {5, 5, kNaN, 5, 5};
  ax.Line(xs, ys, {.color = Color::Red(), .width = 3.0});
  const std::string path = TempPath(".png");
  EXPECT_NO_THROW(fig.SavePng(path));
  const Image img(path);
  ASSERT_TRUE(img.ok());
  EXPECT_TRUE(IsRed(img.At(ax.ToPixel(0.5, 5))));
  EXPECT_TRUE(IsRed(img.At(ax.ToPixel(3.5, 5))));
  EXPECT_FALSE(IsRed(img.At(ax.ToPixel(2.0, 5))));  // the gap
}

TEST(PlotFigure, EqualAspectMapsDataUnitsToEqualPixels) {
  Figure fig(800, 600);
  Axes& ax = fig.AddAxes();
  const std::array<std::array<double, 2>, 4> rect = {{{0, 0}, {10, 0}, {10, 1}, {0, 1}}};
  ax.Polygon(rect);
  ax.SetEqualAspect(true);
  fig.Layout();
  const auto a = ax.ToPixel(0, 0);
  const auto b = ax.ToPixel(10, 1);
  const double w = b[0] - a[0];
  const double h = a[1] - b[1];  // pixel y grows downwards
  ASSERT_GT(h, 0);
  EXPECT_NEAR(w / h, 10.0, 1e-9);
  // And it still uses the width it has: a 10 x 1 shape is limited by width, not height.
  EXPECT_GT(ax.PlotArea().width, 0.8 * 800);
}

TEST(PlotFigure, EqualAspectTallDataIsLimitedByHeight) {
  Figure fig(800, 600);
  Axes& ax = fig.AddAxes();
  ax.SetXLimits(0, 1);
  ax.SetYLimits(0, 4);
  ax.SetEqualAspect(true);
  fig.Layout();
  const Rect r = ax.PlotArea();
  EXPECT_NEAR(r.height / r.width, 4.0, 1e-9);
  EXPECT_GT(r.height, 0.8 * 600);
  // Centred horizontally in the space it did not need.
  EXPECT_GT(r.x, 200);
}

TEST(PlotFigure, FlatEqualAspectRowGivesItsSpareHeightToTheOtherRows) {
  Figure fig(1000, 800, 2, 1);
  Axes& corridor = fig.AddAxes(0, 0);
  corridor.SetXLimits(0, 40);
  corridor.SetYLimits(0, 5);
  corridor.SetEqualAspect(true);
  Axes& series = fig.AddAxes(1, 0);
  const std::vector<double> t = {0, 1, 2}, v = {0, 1, 0};
  series.Line(t, v);
  fig.Layout();
  const Rect c = corridor.PlotArea();
  const Rect s = series.PlotArea();
  EXPECT_NEAR(c.width / c.height, 8.0, 1e-9);
  // Without compaction each row would get < 400 px; the series panel gets the corridor's spare.
  EXPECT_GT(s.height, 450);
  EXPECT_GT(s.y, c.y + c.height);  // and the panels do not overlap
  EXPECT_LT(c.y + c.height, 800 - s.height);
}

TEST(PlotFigure, NonFiniteDataDoesNotThrowAndTheImageIsProduced) {
  Figure fig(500, 400, 1, 2);
  Axes& a = fig.AddAxes(0, 0);
  const std::vector<double> xs = {0, 1, kNaN, 3, kInf, 5, -kInf};
  const std::vector<double> ys = {1, kNaN, 2, 3, 4, 1e308, 2};
  a.Line(xs, ys, {.label = "line"});
  a.Scatter(xs, ys, {.label = "markers"});
  a.Polygon(xs, ys, {.label = "polygon"});
  a.HorizontalLine(kNaN);
  a.VerticalLine(kInf);
  a.Text(kNaN, 1, "nowhere");
  a.SetLegend(true);
  Axes& b = fig.AddAxes(0, 1);
  const std::vector<double> all_nan = {kNaN, kNaN};
  b.Line(all_nan, all_nan);
  const std::string path = TempPath(".png");
  EXPECT_NO_THROW(fig.SavePng(path));
  const Image img(path);
  ASSERT_TRUE(img.ok());
  EXPECT_EQ(img.width(), 500);
  for (const Axes* ax : {&a, &b}) {
    const Range x = ax->XLimits(), y = ax->YLimits();
    EXPECT_TRUE(std::isfinite(x.lo) && std::isfinite(x.hi) && x.lo < x.hi);
    EXPECT_TRUE(std::isfinite(y.lo) && std::isfinite(y.hi) && y.lo < y.hi);
  }
}

TEST(PlotAxes, AutoLimitsIgnoreNonFiniteValuesAndPadByFivePercent) {
  Figure fig(300, 200);
  Axes& ax = fig.AddAxes();
  const std::vector<double> xs = {0, kNaN, 10, 5};
  const std::vector<double> ys = {1, 100, kInf, 3};  // (NaN, 100) and (10, inf) are not points
  ax.Line(xs, ys);
  const std::vector<double> bad_x = {kNaN, 100, -kInf}, bad_y = {50, kNaN, 50};
  ax.Scatter(bad_x, bad_y);
  ax.VerticalLine(kInf);
  ax.HorizontalLine(kNaN);
  const Range x = ax.XLimits(), y = ax.YLimits();
  EXPECT_DOUBLE_EQ(x.lo, -0.25);
  EXPECT_DOUBLE_EQ(x.hi, 5.25);
  EXPECT_DOUBLE_EQ(y.lo, 0.9);
  EXPECT_DOUBLE_EQ(y.hi, 3.1);
}

TEST(PlotAxes, HorizontalLineCountsForTheYLimitsOnly) {
  Figure fig(300, 200);
  Axes& ax = fig.AddAxes();
  const std::vector<double> xs = {0, 10}, ys = {0, 1};
  ax.Line(xs, ys);
  ax.HorizontalLine(3.0);
  EXPECT_DOUBLE_EQ(ax.YLimits().hi, 3.15);
  EXPECT_DOUBLE_EQ(ax.XLimits().hi, 10.5);
}

TEST(PlotAxes, DegenerateDataGetsAUsableRange) {
  Figure fig(300, 200, 1, 3);
  Axes& empty = fig.AddAxes(0, 0);
  Axes& single = fig.AddAxes(0, 1);
  Axes& flat = fig.AddAxes(0, 2);
  const std::vector<double> one_x = {2}, one_y = {-3};
  single.Scatter(one_x, one_y);
  single.Line(one_x, one_y);
  const std::vector<double> xs = {1, 2, 3}, ys = {7, 7, 7};
  flat.Line(xs, ys);
  EXPECT_DOUBLE_EQ(empty.XLimits().lo, 0.0);
  EXPECT_DOUBLE_EQ(empty.XLimits().hi, 1.0);
  EXPECT_LT(single.XLimits().lo, 2.0);
  EXPECT_GT(single.XLimits().hi, 2.0);
  EXPECT_LT(flat.YLimits().lo, 7.0);
  EXPECT_GT(flat.YLimits().hi, 7.0);
  EXPECT_NO_THROW(fig.SavePng(TempPath(".png")));
}

TEST(PlotFigure, UnwritablePathThrowsNamingThePath) {
  Figure fig(200, 100);
  fig.AddAxes();
  const std::string png = "/nonexistent-wardfleet-dir/sub/figure.png";
  try {
    fig.SavePng(png);
    FAIL() << "SavePng did not throw";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(png), std::string::npos) << e.what();
  }
  if (Figure::SvgSupported()) {
    const std::string svg = "/nonexistent-wardfleet-dir/sub/figure.svg";
    try {
      fig.SaveSvg(svg);
      FAIL() << "SaveSvg did not throw";
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find(svg), std::string::npos) << e.what();
    }
  }
}

TEST(PlotFigure, SavesSvg) {
  if (!Figure::SvgSupported()) GTEST_SKIP() << "cairo without SVG";
  Figure fig(300, 200);
  Axes& ax = fig.AddAxes();
  ax.SetTitle("svg");
  const std::vector<double> xs = {0, 1}, ys = {0, 1};
  ax.Line(xs, ys);
  const std::string path = TempPath(".svg");
  fig.SaveSvg(path);
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  EXPECT_NE(text.str().find("<svg"), std::string::npos);
  EXPECT_NE(text.str().find("viewBox=\"0 0 300 200\""), std::string::npos);
  // Sized in px like the PNG (cairo's default unit is pt, which shows the figure 4/3 larger).
  EXPECT_EQ(text.str().find("300pt"), std::string::npos);
}

TEST(PlotFigure, LongAndInvalidTextsStillLeaveAWorkingDrawing) {
  Figure fig(400, 300);
  Axes& ax = fig.AddAxes();
  const std::string long_text(3000, 'W');
  ax.SetTitle(long_text);
  ax.SetXLabel(long_text);
  ax.SetYLabel(long_text);
  // Invalid UTF-8 would put the cairo context into an error state, which draws nothing after it;
  // the figure title is drawn first of all.
  fig.SetTitle(long_text + "bad \xff\xfe utf-8 \xe2\x82");
  ax.Text(5, 5, "also bad \xc0\xaf");
  ax.SetXLimits(0, 10);
  ax.SetYLimits(0, 10);
  const std::vector<double> xs = {0, 10}, ys = {5, 5};
  ax.Line(xs, ys, {.color = Color::Red(), .width = 3.0, .label = long_text});
  ax.SetLegend(true, LegendPosition::kOutsideRight);
  const std::string path = TempPath(".png");
  ASSERT_NO_THROW(fig.SavePng(path));
  const Image img(path);
  ASSERT_TRUE(img.ok());
  EXPECT_TRUE(IsRed(img.At(ax.ToPixel(2, 5))));
  // The over-long legend label is shortened, so the plot box keeps a sane size...
  EXPECT_GT(ax.PlotArea().width, 200);
  EXPECT_GT(ax.PlotArea().height, 150);
  // ...and so is the figure title: it leaves the image's side margins white.
  const auto dark = [](const Rgb& c) { return c.r < 128; };
  EXPECT_EQ(CountIf(img, 0, 0, 3, 30, dark), 0);
  EXPECT_EQ(CountIf(img, img.width() - 3, 0, img.width(), 30, dark), 0);
}

TEST(PlotAxes, TextIsDrawnNextToItsAnchor) {
  Figure fig(400, 300);
  Axes& ax = fig.AddAxes();
  ax.SetXLimits(0, 10);
  ax.SetYLimits(0, 10);
  ax.Text(5, 5, "HHHH", {.color = Color::Hex(0x0000FF), .size = 20});
  fig.SavePng(TempPath(".png"));
  const Image img(TempPath(".png"));
  ASSERT_TRUE(img.ok());
  const auto p = ax.ToPixel(5, 5);
  const int x = static_cast<int>(p[0]), y = static_cast<int>(p[1]);
  // kLeft / kBottom: the text is right of and above the anchor, nowhere else.
  EXPECT_GT(CountIf(img, x, y - 20, x + 60, y, IsBlue), 20);
  EXPECT_EQ(CountIf(img, x - 60, y - 20, x - 2, y + 20, IsBlue), 0);
  EXPECT_EQ(CountIf(img, x, y + 2, x + 60, y + 30, IsBlue), 0);
}

TEST(PlotAxes, DashedHorizontalLineHasGaps) {
  Figure fig(400, 300);
  Axes& ax = fig.AddAxes();
  ax.SetXLimits(0, 10);
  ax.SetYLimits(0, 10);
  ax.SetGrid(false);
  ax.HorizontalLine(5, {.color = Color::Red(), .width = 2.0, .dash = Dash::kDashed});
  fig.SavePng(TempPath(".png"));
  const Image img(TempPath(".png"));
  ASSERT_TRUE(img.ok());
  const Rect box = ax.PlotArea();
  const int y = static_cast<int>(ax.ToPixel(0, 5)[1]);
  int red = 0, white = 0;
  for (int x = static_cast<int>(box.x) + 2; x < static_cast<int>(box.x + box.width) - 2; ++x) {
    red += IsRed(img.At(x, y));
    white += IsWhite(img.At(x, y));
  }
  EXPECT_GT(red, 0.3 * box.width);
  EXPECT_GT(white, 0.1 * box.width);
}

TEST(PlotAxes, LegendAvoidsTheData) {
  // Data fills the top third; the legend must go to the bottom, which is empty.
  Figure fig(600, 400);
  Axes& ax = fig.AddAxes();
  ax.SetXLimits(0, 10);
  ax.SetYLimits(0, 10);
  ax.SetGrid(false);
  std::vector<double> xs, ys;
  for (int i = 0; i <= 100; ++i) {
    xs.push_back(i * 0.1);
    ys.push_back(7.75 + 1.75 * std::sin(i * 0.7));
  }
  ax.Line(xs, ys, {.color = Color::Red(), .label = "a rather long legend label"});
  ax.SetLegend(true);
  fig.SavePng(TempPath(".png"));
  const Image img(TempPath(".png"));
  ASSERT_TRUE(img.ok());
  // The legend sample is the only red below y = 5.
  const auto mid = ax.ToPixel(0, 5);
  EXPECT_GT(CountIf(img, 0, static_cast<int>(mid[1]), img.width(), img.height(), IsRed), 10);
}

TEST(PlotAxes, ToPixelNeedsAFreshLayout) {
  Figure fig(300, 200);
  Axes& ax = fig.AddAxes();
  EXPECT_THROW(ax.ToPixel(0, 0), std::logic_error);
  fig.Layout();
  EXPECT_NO_THROW(ax.ToPixel(0, 0));
  const std::vector<double> xs = {0, 1}, ys = {0, 1};
  ax.Line(xs, ys);  // changes the limits, so the old transform would be wrong
  EXPECT_THROW(ax.PlotArea(), std::logic_error);
}

TEST(PlotApi, MisuseThrows) {
  EXPECT_THROW(Figure(0, 100), std::invalid_argument);
  EXPECT_THROW(Figure(100, 100, 0, 1), std::invalid_argument);
  Figure fig(300, 200, 2, 2);
  EXPECT_THROW(fig.AddAxes(2, 0), std::out_of_range);
  EXPECT_THROW(fig.AddAxes(0, 1, 1, 2), std::out_of_range);
  EXPECT_THROW(fig.SetRowWeights({1.0}), std::invalid_argument);
  EXPECT_THROW(fig.SetColWeights({1.0, -1.0}), std::invalid_argument);
  EXPECT_THROW(fig.SetFontScale(0.0), std::invalid_argument);
  Axes& ax = fig.AddAxes(1, 0, 1, 2);
  const std::vector<double> two = {0, 1}, three = {0, 1, 2};
  EXPECT_THROW(ax.Line(two, three), std::invalid_argument);
  EXPECT_THROW(ax.SetXLimits(1, 1), std::invalid_argument);
  EXPECT_THROW(ax.SetYLimits(0, kNaN), std::invalid_argument);
}

TEST(PlotTicks, NiceTicksAreMultiplesOfOneTwoOrFive) {
  EXPECT_EQ(NiceTicks(0, 10, 5), (std::vector<double>{0, 2, 4, 6, 8, 10}));
  EXPECT_EQ(NiceTicks(-0.27, 0.93, 6), (std::vector<double>{-0.2, 0, 0.2, 0.4, 0.6, 0.8}));
  const auto t = NiceTicks(1234.5, 98765.4, 8);
  ASSERT_GE(t.size(), 2u);
  for (double v : t) {
    EXPECT_GE(v, 1234.5);
    EXPECT_LE(v, 98765.4);
    EXPECT_EQ(std::fmod(v, 10000.0), 0.0) << v;
  }
  EXPECT_TRUE(NiceTicks(2, 1, 5).empty());
  EXPECT_TRUE(NiceTicks(kNaN, 1, 5).empty());
  EXPECT_TRUE(NiceTicks(0, kInf, 5).empty());
}

// Ticks strictly increasing, distinct, at least 3 of them.
void ExpectSeveralTicks(const std::vector<double>& t, const std::string& what) {
  EXPECT_GE(t.size(), 3u) << what;
  for (std::size_t i = 1; i < t.size(); ++i) EXPECT_LT(t[i - 1], t[i]) << what << " at " << i;
}

// Issue 15: the steering panel's axis had the one tick 0 (-25..30 deg with room for 2 ticks: a
// step of 50). Whatever the range, an axis gets at least 3 ticks.
TEST(PlotTicks, EveryRangeGetsAtLeastThreeTicks) {
  // Normal ranges with little room.
  ExpectSeveralTicks(NiceTicks(-25, 30, 2), "-25..30, room for 2");
  EXPECT_EQ(NiceTicks(-25, 30, 2), (std::vector<double>{-20, 0, 20}));  // step 50 -> 20
  ExpectSeveralTicks(NiceTicks(-12, 3, 1), "-12..3, room for 1");
  ExpectSeveralTicks(NiceTicks(0, 1, 0), "0..1, no room");
  ExpectSeveralTicks(NiceTicks(0.31, 0.52, 2), "0.31..0.52");
  for (double v : NiceTicks(0.31, 0.52, 2)) {
    EXPECT_GE(v, 0.31);
    EXPECT_LE(v, 0.52);
  }
  // Zero ranges: widened as the automatic limits are (+-0.5 at 0, +-10% elsewhere).
  ExpectSeveralTicks(NiceTicks(0, 0, 5), "0..0");
  ExpectSeveralTicks(NiceTicks(0, 0, 2), "0..0, room for 2");
  EXPECT_EQ(NiceTicks(0, 0, 2), (std::vector<double>{-0.5, 0, 0.5}));
  ExpectSeveralTicks(NiceTicks(7, 7, 2), "7..7");
  ExpectSeveralTicks(NiceTicks(-3e-20, -3e-20, 4), "-3e-20..-3e-20");
  // Tiny ranges: resolvable ones keep their own range; one too narrow for distinct multiples far
  // from zero is widened like a zero range rather than left without ticks.
  ExpectSeveralTicks(NiceTicks(0, 1e-9, 2), "0..1e-9");
  for (double v : NiceTicks(0, 1e-9, 2)) EXPECT_LE(v, 1e-9);
  ExpectSeveralTicks(NiceTicks(1.0, 1.0 + 1e-9, 2), "1..1+1e-9");
  ExpectSeveralTicks(NiceTicks(1.0, 1.0 + 1e-15, 5), "1..1+1e-15");
  ExpectSeveralTicks(NiceTicks(1e16, 1e16 + 2, 5), "1e16..1e16+2");
}

// The same through a figure: short panels (the scenario figure's rows) with all-zero, tiny,
// constant and ordinary data each get at least 3 ticks on both axes, inside their limits.
TEST(PlotAxes, EveryPanelOfAFigureHasAtLeastThreeTicks) {
  Figure fig(1800, 1500, 4, 2);
  fig.SetRowWeights({1.6, 1.0, 1.0, 1.0});
  const std::vector<double> t = {0, 10, 20, 30, 42};
  const std::vector<std::vector<double>> data = {{0, 0, 0, 0, 0},                // zero
                                                 {0, 1e-13, -2e-13, 0, 1e-13},   // tiny around 0
                                                 {1, 1 + 1e-14, 1, 1, 1},        // tiny far from 0
                                                 {7, 7, 7, 7, 7},                // constant
                                                 {-25, 30, -10, 4, 0},           // steering [deg]
                                                 {0.31, 0.52, 0.4, 0.5, 0.33},   // ordinary
                                                 {-1e-6, 3e-6, 0, 1e-6, 2e-6}};  // small
  // Rows 1 to 3 two panels each, the last one across row 0.
  const std::array<std::array<int, 3>, 7> cells = {
      {{1, 0, 1}, {1, 1, 1}, {2, 0, 1}, {2, 1, 1}, {3, 0, 1}, {3, 1, 1}, {0, 0, 2}}};
  std::vector<Axes*> axes;
  for (std::size_t i = 0; i < data.size(); ++i) {
    Axes& ax = fig.AddAxes(cells[i][0], cells[i][1], 1, cells[i][2]);
    ax.Line(t, data[i]);
    ax.SetTitle("panel");
    axes.push_back(&ax);
  }
  fig.Layout();
  for (std::size_t i = 0; i < axes.size(); ++i) {
    const std::string what = "panel " + std::to_string(i);
    for (const bool y : {false, true}) {
      const std::vector<double> ticks = y ? axes[i]->YTicks() : axes[i]->XTicks();
      const Range lim = y ? axes[i]->YLimits() : axes[i]->XLimits();
      ExpectSeveralTicks(ticks, what + (y ? " y" : " x"));
      for (double v : ticks) {
        EXPECT_GE(v, lim.lo - 1e-9 * (lim.hi - lim.lo)) << what;
        EXPECT_LE(v, lim.hi + 1e-9 * (lim.hi - lim.lo)) << what;
      }
    }
  }
  EXPECT_NO_THROW(fig.SavePng(TempPath(".png")));
}

bool BoxesOverlap(const Rect& p, const Rect& q) {
  return p.x < q.x + q.width && q.x < p.x + p.width && p.y < q.y + q.height && q.y < p.y + p.height;
}

// Issue 15: the time labels along a path printed over each other. Labels that may be skipped are
// kept only where they are clear of every label drawn: the boxes drawn never overlap, the first
// one is kept, and a label that may not be skipped is always drawn.
TEST(PlotAxes, SkippableLabelsNeverOverlap) {
  Figure fig(600, 300);
  Axes& ax = fig.AddAxes();
  ax.SetXLimits(0, 100);
  ax.SetYLimits(-10, 10);
  const std::vector<double> xs = {0, 100}, ys = {0, 0};
  ax.Line(xs, ys);
  // A robot at 1 m/s labelled every second: 100 labels in 600 px, a few px apart.
  for (int i = 0; i < 100; ++i) {
    ax.Text(i, 0.05 * (i % 3), std::to_string(i) + " s",
            {.offset_y = -4.0, .skip_if_overlapping = true});
  }
  // And where it stopped, every label at the same point.
  for (int i = 0; i < 20; ++i) {
    ax.Text(80, 5, std::to_string(100 + i) + " s", {.skip_if_overlapping = true});
  }
  ax.Text(50, 0, "must show", {.halign = HAlign::kCenter});
  fig.Layout();
  const std::vector<Rect> boxes = ax.TextBoxes();
  ASSERT_GE(boxes.size(), 4u);
  EXPECT_LT(boxes.size(), 60u);
  for (std::size_t i = 0; i < boxes.size(); ++i) {
    EXPECT_GT(boxes[i].width, 0.0);
    EXPECT_GT(boxes[i].height, 0.0);
    for (std::size_t j = i + 1; j < boxes.size(); ++j) {
      EXPECT_FALSE(BoxesOverlap(boxes[i], boxes[j])) << "boxes " << i << " and " << j;
    }
  }
  // The first label (0 s, at the left edge) and the one at the stop (100 s) are kept.
  const auto p0 = ax.ToPixel(0, 0);
  EXPECT_TRUE(std::any_of(boxes.begin(), boxes.end(),
                          [&](const Rect& b) { return std::abs(b.x - p0[0]) < 1.0; }));
  const auto stop = ax.ToPixel(80, 5);
  EXPECT_EQ(std::count_if(boxes.begin(), boxes.end(),
                          [&](const Rect& b) { return std::abs(b.x - stop[0]) < 1.0; }),
            1);
  // The one that may not be skipped: centred on x = 50.
  const auto mid = ax.ToPixel(50, 0);
  EXPECT_TRUE(std::any_of(boxes.begin(), boxes.end(), [&](const Rect& b) {
    return std::abs(b.x + b.width / 2 - mid[0]) < 1.0;
  }));
  EXPECT_NO_THROW(fig.SavePng(TempPath(".png")));
}

TEST(PlotAxes, LabelsThatMayNotBeSkippedAreAllDrawn) {
  Figure fig(400, 300);
  Axes& ax = fig.AddAxes();
  ax.SetXLimits(0, 10);
  ax.SetYLimits(0, 10);
  for (int i = 0; i < 5; ++i) ax.Text(5, 5, "same place");
  ax.Text(50, 5, "outside the plot");
  fig.Layout();
  EXPECT_EQ(ax.TextBoxes().size(), 5u);
}

// Issue 15: two panels of the scenario figure were both "(d)". Lettered by the figure, panels get
// (a), (b), ... in reading order whatever order they were added in, each letter once.
TEST(PlotFigure, PanelLettersFollowTheReadingOrderAndAreUnique) {
  Figure fig(800, 900, 3, 2);
  fig.SetPanelLetters(true);
  Axes& bottom_right = fig.AddAxes(2, 1);
  Axes& top = fig.AddAxes(0, 0, 1, 2);
  Axes& middle_left = fig.AddAxes(1, 0);
  Axes& bottom_left = fig.AddAxes(2, 0);
  Axes& middle_right = fig.AddAxes(1, 1);
  top.SetTitle("motion");
  middle_left.SetTitle("heading");
  middle_right.SetTitle("speeds");
  bottom_left.SetTitle("inputs");
  // bottom_right has no title: the letter alone.
  fig.Layout();
  EXPECT_EQ(top.DrawnTitle(), "(a) motion");
  EXPECT_EQ(middle_left.DrawnTitle(), "(b) heading");
  EXPECT_EQ(middle_right.DrawnTitle(), "(c) speeds");
  EXPECT_EQ(bottom_left.DrawnTitle(), "(d) inputs");
  EXPECT_EQ(bottom_right.DrawnTitle(), "(e)");
  fig.SetPanelLetters(false);
  fig.Layout();
  EXPECT_EQ(top.DrawnTitle(), "motion");
  EXPECT_EQ(bottom_right.DrawnTitle(), "");
}

TEST(PlotGeometry, OrientedRectangleCornersAreCounterClockwise) {
  const auto r = OrientedRectangle(1.0, 2.0, std::acos(0.0), 4.0, 2.0);  // heading +y
  // Front (+y) right (+x) corner first.
  EXPECT_NEAR(r[0][0], 2.0, 1e-12);
  EXPECT_NEAR(r[0][1], 4.0, 1e-12);
  double area2 = 0.0;
  for (std::size_t i = 0; i < 4; ++i) {
    const auto& a = r[i];
    const auto& b = r[(i + 1) % 4];
    area2 += a[0] * b[1] - b[0] * a[1];
  }
  EXPECT_NEAR(area2 / 2, 8.0, 1e-12);  // positive: counter-clockwise
}

TEST(PlotFigure, TinyFigureStillRenders) {
  Figure fig(8, 6, 3, 3);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) {
      Axes& ax = fig.AddAxes(r, c);
      ax.SetTitle("title");
      ax.SetEqualAspect(r == c);
      const std::vector<double> xs = {0, 1}, ys = {0, 1};
      ax.Line(xs, ys, {.label = "x"});
      ax.SetLegend(true, r == 0 ? LegendPosition::kOutsideRight : LegendPosition::kAbove);
    }
  }
  const std::string path = TempPath(".png");
  ASSERT_NO_THROW(fig.SavePng(path));
  const Image img(path);
  ASSERT_TRUE(img.ok());
  EXPECT_EQ(img.width(), 8);
}

}  // namespace
}  // namespace wardfleet::figures::plot
