// The figures of a scenario run: the panels of the paper's Fig. 6 and 7, and Fig. 8's comparison.

#include "wardfleet/figures/figures.hpp"

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "wardfleet/figures/plot.hpp"
#include "wardfleet/runs/report.hpp"

namespace wardfleet::figures {

namespace {

using controller::Vec2;
using plot::Color;
using plot::LineStyle;
using plot::PolygonStyle;
using runs::ObstaclesAt;
using runs::ObstacleSpec;
using runs::RunResult;
using runs::RunSummary;
using runs::Scenario;
using runs::StepLog;

constexpr double kFootprintEvery = 2.0;  // s between drawn footprints
constexpr double kDeg = 180.0 / M_PI;

std::vector<double> Column(const RunResult& run, auto&& f) {
  std::vector<double> v;
  v.reserve(run.steps.size());
  for (const StepLog& s : run.steps) v.push_back(f(s));
  return v;
}

std::string Seconds(double t) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "%.0f s", t);
  return buf;
}

// Where a moving obstacle was at time t.
struct TimeMark {
  double x = 0.0, y = 0.0;
  double t = 0.0;
};

// Walls, the reference, obstacles (static once; moving ones at the footprint times with their
// track). Returns the moving obstacles' time marks, for LabelObstacles once the robots' own time
// labels are in: where labels crowd, the robot's are the ones kept (plot::TextStyle,
// skip_if_overlapping).
std::vector<TimeMark> DrawWorld(plot::Axes& ax, const RunResult& run) {
  const Scenario& sc = run.scenario;
  for (const auto& wall : sc.walls) {
    std::vector<double> xs, ys;
    for (const Vec2& p : wall) {
      xs.push_back(p.x());
      ys.push_back(p.y());
    }
    ax.Line(xs, ys, LineStyle{.color = Color::Black(), .width = 2.5, .label = ""});
  }
  std::vector<double> rx, ry;
  for (const Vec2& p : run.reference_points) {
    rx.push_back(p.x());
    ry.push_back(p.y());
  }
  ax.Line(
      rx, ry,
      LineStyle{
          .color = Color::Grey(), .width = 1.0, .dash = plot::Dash::kDashed, .label = "reference"});
  const double t_end = run.steps.empty() ? 0.0 : run.steps.back().t;
  std::vector<TimeMark> marks;
  bool labelled = false;
  for (std::size_t i = 0; i < sc.obstacles.size(); ++i) {
    const ObstacleSpec& o = sc.obstacles[i];
    const bool moving = o.obstacle.velocity.norm() > 0.0 || o.obstacle.turn_rate != 0.0;
    const PolygonStyle style{.fill = Color::Green().WithAlpha(moving ? 0.15 : 0.45),
                             .stroke = Color::Green(),
                             .stroke_width = 1.0,
                             .label = labelled ? "" : "obstacles"};
    labelled = true;
    auto draw_at = [&](double t, bool label_time) {
      std::vector<int> index;
      const std::vector<controller::Obstacle> active = ObstaclesAt(sc, t, &index);
      for (std::size_t k = 0; k < active.size(); ++k) {
        if (index[k] != static_cast<int>(i)) continue;
        const controller::ConvexPolygon poly = active[k].shape.Transformed(active[k].pose);
        std::vector<std::array<double, 2>> pts;
        for (const Vec2& v : poly.vertices()) pts.push_back({v.x(), v.y()});
        ax.Polygon(pts, style);
        if (label_time) marks.push_back({active[k].pose.x, active[k].pose.y, t});
      }
    };
    if (!moving) {
      draw_at(std::max(o.appear_time, 0.0), false);
      continue;
    }
    std::vector<double> tx, ty;
    for (double t = o.appear_time; t <= std::min(t_end, o.disappear_time); t += 0.1) {
      std::vector<int> index;
      const std::vector<controller::Obstacle> active = ObstaclesAt(sc, t, &index);
      for (std::size_t k = 0; k < active.size(); ++k) {
        if (index[k] == static_cast<int>(i)) {
          tx.push_back(active[k].pose.x);
          ty.push_back(active[k].pose.y);
        }
      }
    }
    ax.Line(tx, ty, LineStyle{.color = Color::Green(), .width = 1.0, .dash = plot::Dash::kDotted});
    for (double t = std::ceil(o.appear_time / kFootprintEvery) * kFootprintEvery; t <= t_end;
         t += kFootprintEvery) {
      draw_at(t, true);
    }
  }
  return marks;
}

void LabelObstacles(plot::Axes& ax, const std::vector<TimeMark>& marks) {
  for (const TimeMark& m : marks) {
    ax.Text(m.x, m.y, Seconds(m.t),
            plot::TextStyle{.color = Color::Green(), .offset_x = 8.0, .skip_if_overlapping = true});
  }
}

void DrawRobot(plot::Axes& ax, const RunResult& run, Color color, const std::string& label,
               bool time_labels) {
  ax.Line(Column(run, [](const StepLog& s) { return s.state[0]; }),
          Column(run, [](const StepLog& s) { return s.state[1]; }),
          LineStyle{.color = color, .width = 2.0, .label = label});
  double next = 0.0;
  for (const StepLog& s : run.steps) {
    if (s.t + 1e-9 < next) continue;
    next += kFootprintEvery;
    const auto pts = plot::OrientedRectangle(s.state[0], s.state[1], s.state[2],
                                             run.scenario.robot.length, run.scenario.robot.width);
    ax.Polygon(pts,
               PolygonStyle{.fill = color.WithAlpha(0.08), .stroke = color, .stroke_width = 1.0});
    if (time_labels) {
      ax.Text(s.state[0], s.state[1], Seconds(s.t),
              plot::TextStyle{
                  .color = color, .size = 0.0, .offset_y = -4.0, .skip_if_overlapping = true});
    }
  }
  if (run.summary.collision) {
    const double tc = *run.summary.collision_time;
    for (const StepLog& s : run.steps) {
      if (s.t + 0.1 >= tc) {
        ax.Scatter(std::vector<double>{s.state[0]}, std::vector<double>{s.state[1]},
                   plot::MarkerStyle{.color = Color::Red(),
                                     .radius = 8.0,
                                     .shape = plot::Marker::kCross,
                                     .label = "collision"});
        break;
      }
    }
  }
}

// The +-bound of Eq. (19) as dotted red lines.
void DrawSpeedDifferenceBound(plot::Axes& ax, double bound) {
  const LineStyle style{.color = Color::Red(), .width = 1.0, .dash = plot::Dash::kDotted};
  LineStyle labelled = style;
  labelled.label = "bound";
  ax.HorizontalLine(bound, labelled);
  ax.HorizontalLine(-bound, style);
}

std::string Title(const RunResult& run) {
  const RunSummary& s = run.summary;
  char buf[192];
  std::snprintf(buf, sizeof buf, "%s (%s): %s, %s %.1f s", s.scenario.c_str(),
                controller::ToString(s.variant), s.collision ? "COLLISION" : "no collision",
                s.reached_end ? "end at" : "stopped at", s.time_to_end);
  return buf;
}

std::string MotionTitle(const RunResult& run) {
  const RunSummary& s = run.summary;
  char buf[192];
  std::snprintf(buf, sizeof buf,
                "motion, footprint every 2 s: clearance %.2f m to obstacles (green), %.2f m "
                "to walls; max |speed difference| %.3f m/s",
                s.min_clearance_obstacles, s.min_clearance_walls, s.max_speed_difference);
  return buf;
}

}  // namespace

void WriteRunFigure(const RunResult& run, const std::filesystem::path& path) {
  plot::Figure fig(1800, 1500, 4, 2);
  fig.SetTitle(Title(run));
  fig.SetPanelLetters(true);
  fig.SetRowWeights({1.6, 1.0, 1.0, 1.0});
  const auto t = Column(run, [](const StepLog& s) { return s.t; });
  const controller::MpcSettings& limits = run.scenario.controller;

  plot::Axes& world = fig.AddAxes(0, 0, 1, 2);
  world.SetTitle(MotionTitle(run));
  world.SetXLabel("X [m]");
  world.SetYLabel("Y [m]");
  world.SetEqualAspect(true);
  const std::vector<TimeMark> marks = DrawWorld(world, run);
  DrawRobot(world, run, Color::Blue(), "robot C.G.", true);
  LabelObstacles(world, marks);
  world.SetLegend(true, plot::LegendPosition::kOutsideRight);

  plot::Axes& heading = fig.AddAxes(1, 0);
  heading.SetTitle("heading");
  heading.SetXLabel("t [s]");
  heading.SetYLabel("theta [deg]");
  heading.Line(t, Column(run, [](const StepLog& s) { return s.state[2] * kDeg; }),
               LineStyle{.color = Color::Blue(), .label = "theta"});

  plot::Axes& speeds = fig.AddAxes(1, 1);
  speeds.SetTitle("wheel speeds");
  speeds.SetXLabel("t [s]");
  speeds.SetYLabel("[m/s]");
  speeds.Line(t, Column(run, [](const StepLog& s) { return s.state[3]; }),
              LineStyle{.color = Color::Blue(), .label = "v_f"});
  speeds.Line(t, Column(run, [](const StepLog& s) { return s.state[4]; }),
              LineStyle{.color = Color::Orange(), .dash = plot::Dash::kDashed, .label = "v_r"});
  speeds.HorizontalLine(
      limits.wheel_speed_max,
      LineStyle{
          .color = Color::Red(), .width = 1.0, .dash = plot::Dash::kDotted, .label = "limit"});
  speeds.SetLegend(true);

  plot::Axes& accel = fig.AddAxes(2, 0);
  accel.SetTitle("inputs: wheel accelerations");
  accel.SetXLabel("t [s]");
  accel.SetYLabel("[m/s^2]");
  accel.Line(t, Column(run, [](const StepLog& s) { return s.input[0]; }),
             LineStyle{.color = Color::Blue(), .label = "a_f"});
  accel.Line(t, Column(run, [](const StepLog& s) { return s.input[1]; }),
             LineStyle{.color = Color::Orange(), .dash = plot::Dash::kDashed, .label = "a_r"});
  accel.SetLegend(true);

  plot::Axes& steer = fig.AddAxes(2, 1);
  steer.SetTitle("inputs: steering angles");
  steer.SetXLabel("t [s]");
  steer.SetYLabel("[deg]");
  steer.Line(t, Column(run, [](const StepLog& s) { return s.input[2] * kDeg; }),
             LineStyle{.color = Color::Blue(), .label = "delta_f"});
  steer.Line(t, Column(run, [](const StepLog& s) { return s.input[3] * kDeg; }),
             LineStyle{.color = Color::Orange(), .dash = plot::Dash::kDashed, .label = "delta_r"});
  steer.SetLegend(true);

  plot::Axes& diff = fig.AddAxes(3, 0);
  diff.SetTitle("wheel speed difference v_f cos(delta_f) - v_r cos(delta_r)");
  diff.SetXLabel("t [s]");
  diff.SetYLabel("[m/s]");
  diff.Line(t, Column(run, [](const StepLog& s) { return s.speed_difference; }),
            LineStyle{.color = Color::Blue(), .label = "plant"});
  diff.Line(t, Column(run, [](const StepLog& s) { return s.linearised_speed_difference; }),
            LineStyle{.color = Color::Purple(),
                      .width = 1.0,
                      .dash = plot::Dash::kDashed,
                      .label = "linearised, Eq. (19)"});
  DrawSpeedDifferenceBound(diff, limits.speed_difference_bound);
  diff.SetLegend(true);

  plot::Axes& lateral = fig.AddAxes(3, 1);
  lateral.SetTitle("lateral deviation and the candidate way round in use");
  lateral.SetXLabel("t [s]");
  lateral.SetYLabel("[m]");
  lateral.Line(t, Column(run, [](const StepLog& s) { return s.lateral_error; }),
               LineStyle{.color = Color::Blue(), .label = "from the reference"});
  lateral.Line(t, Column(run, [](const StepLog& s) { return s.chosen_shift; }),
               LineStyle{.color = Color::Green(),
                         .width = 1.0,
                         .dash = plot::Dash::kDashed,
                         .label = "candidate shift"});
  lateral.SetLegend(true);
  fig.SavePng(path.string());
}

void WriteComparisonFigure(const std::vector<const RunResult*>& runs,
                           const std::filesystem::path& path) {
  if (runs.empty()) return;
  plot::Figure fig(1800, 1400, 3, 1);
  fig.SetTitle(runs.front()->summary.scenario +
               ": the controller variants compared (the panels of "
               "the paper's Fig. 8)");
  fig.SetRowWeights({1.6, 1.0, 1.0});
  fig.SetPanelLetters(true);
  plot::Axes& world = fig.AddAxes(0, 0);
  world.SetTitle("motion, footprints every 2 s");
  world.SetXLabel("X [m]");
  world.SetYLabel("Y [m]");
  world.SetEqualAspect(true);
  const std::vector<TimeMark> marks = DrawWorld(world, *runs.front());
  plot::Axes& diff = fig.AddAxes(1, 0);
  diff.SetTitle("wheel speed difference");
  diff.SetXLabel("t [s]");
  diff.SetYLabel("[m/s]");
  plot::Axes& heading = fig.AddAxes(2, 0);
  heading.SetTitle("heading");
  heading.SetXLabel("t [s]");
  heading.SetYLabel("[deg]");
  const Color colors[] = {Color::Blue(), Color::Vermillion(), Color::Purple(), Color::Orange()};
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const RunResult& run = *runs[i];
    const Color c = colors[i % 4];
    std::string label = controller::ToString(run.summary.variant);
    if (run.summary.collision) label += ", collision";
    if (!run.summary.reached_end) label += ", stopped";
    DrawRobot(world, run, c, label, i == 0);
    const auto t = Column(run, [](const StepLog& s) { return s.t; });
    diff.Line(t, Column(run, [](const StepLog& s) { return s.speed_difference; }),
              LineStyle{.color = c, .label = label});
    heading.Line(t, Column(run, [](const StepLog& s) { return s.state[2] * kDeg; }),
                 LineStyle{.color = c, .label = label});
  }
  LabelObstacles(world, marks);
  DrawSpeedDifferenceBound(diff, runs.front()->scenario.controller.speed_difference_bound);
  world.SetLegend(true, plot::LegendPosition::kOutsideRight);
  diff.SetLegend(true);
  heading.SetLegend(true);
  fig.SavePng(path.string());
}

}  // namespace wardfleet::figures
