#include "wardfleet/runs/runner.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>

#include "wardfleet/controller/model.hpp"
#include "wardfleet/runs/reference_path.hpp"

namespace wardfleet::runs {

using controller::ConvexPolygon;
using controller::Input;
using controller::Obstacle;
using controller::Pose2;
using controller::State;

std::vector<Obstacle> ObstaclesAt(const Scenario& scenario, double t, std::vector<int>* index) {
  std::vector<Obstacle> out;
  if (index != nullptr) index->clear();
  for (std::size_t i = 0; i < scenario.obstacles.size(); ++i) {
    const ObstacleSpec& spec = scenario.obstacles[i];
    if (t < spec.appear_time || t >= spec.disappear_time) continue;
    const double dt = t - spec.appear_time;
    Obstacle o = spec.obstacle;
    o.pose = controller::PredictPose(spec.obstacle, dt);
    o.velocity = controller::PredictVelocity(spec.obstacle, dt);
    out.push_back(o);
    if (index != nullptr) index->push_back(static_cast<int>(i));
  }
  return out;
}

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Footprint distances to every obstacle (NaN when absent) and every wall polyline at time t.
struct Clearances {
  std::vector<double> obstacles, walls;
  double min_obstacle = std::numeric_limits<double>::infinity();
  double min_wall = std::numeric_limits<double>::infinity();
  bool overlap = false;
};

Clearances Measure(const Scenario& sc, const std::vector<std::vector<controller::Segment>>& walls,
                   const State& x, double t) {
  Clearances c;
  const ConvexPolygon footprint =
      ConvexPolygon::Rectangle(Pose2{x[controller::kX], x[controller::kY], x[controller::kTheta]},
                               sc.robot.length, sc.robot.width);
  c.obstacles.assign(sc.obstacles.size(), kNaN);
  std::vector<int> index;
  const std::vector<Obstacle> active = ObstaclesAt(sc, t, &index);
  for (std::size_t k = 0; k < active.size(); ++k) {
    const controller::DistanceResult d =
        controller::Distance(footprint, active[k].shape.Transformed(active[k].pose));
    c.obstacles[static_cast<std::size_t>(index[k])] = d.distance;
    c.min_obstacle = std::min(c.min_obstacle, d.distance);
    c.overlap |= d.overlap;
  }
  for (const auto& polyline : walls) {
    double best = std::numeric_limits<double>::infinity();
    for (const controller::Segment& s : polyline) {
      const controller::DistanceResult d = controller::Distance(footprint, s);
      best = std::min(best, d.distance);
      c.overlap |= d.overlap;
    }
    c.walls.push_back(best);
    c.min_wall = std::min(c.min_wall, best);
  }
  return c;
}

}  // namespace

double QuantileOfSorted(const std::vector<double>& v, double q) {
  if (v.empty()) return 0.0;
  const double pos = q * static_cast<double>(v.size() - 1);
  const std::size_t lo = static_cast<std::size_t>(std::floor(pos));
  const std::size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (pos - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

TimingStats Stats(std::vector<double> v) {
  TimingStats s;
  if (v.empty()) return s;
  std::sort(v.begin(), v.end());
  s.median = QuantileOfSorted(v, 0.5);
  s.p99 = QuantileOfSorted(v, 0.99);
  s.max = v.back();
  return s;
}

RunResult RunScenario(const Scenario& scenario, const RunOptions& options) {
  const controller::MpcSettings& settings = scenario.controller;
  controller::MpcController mpc(scenario.robot, settings);
  mpc.set_qp_observer(options.qp_observer);
  const ReferencePath path(scenario.reference);
  const double ts = settings.sample_time;
  const int window = settings.horizon_steps + settings.lookahead_steps;
  std::vector<controller::ReferencePoint> reference(static_cast<std::size_t>(window));
  const std::vector<controller::Segment> wall_segments = scenario.WallSegments();
  std::vector<std::vector<controller::Segment>> wall_polylines;
  for (const auto& polyline : scenario.walls) {
    std::vector<controller::Segment> segs;
    for (std::size_t i = 0; i + 1 < polyline.size(); ++i)
      segs.push_back({polyline[i], polyline[i + 1]});
    wall_polylines.push_back(std::move(segs));
  }

  RunResult run;
  run.scenario = scenario;
  run.reference_points = path.points();
  RunSummary& sum = run.summary;
  sum.scenario = scenario.name;
  sum.variant = settings.variant;
  sum.min_clearance_obstacles = std::numeric_limits<double>::infinity();
  sum.min_clearance_walls = std::numeric_limits<double>::infinity();

  State x = scenario.start_state;
  Input u_prev = scenario.start_input;
  double progress = path.Project(Vec2(x[0], x[1]), 0.0);
  double lateral_sq = 0.0;
  std::vector<double> times;
  const int substeps = scenario.plant.substeps;
  const int check_every = std::max(1, substeps / 10);  // 10 ms at the default 1 ms sub-steps
  auto violation = [&](const std::string& what) {
    sum.limits_held = false;
    if (sum.limit_violations.size() < 5) sum.limit_violations.push_back(what);
  };
  constexpr double kTol = 1e-6;

  const int max_steps = static_cast<int>(std::ceil(scenario.end.max_time / ts - 1e-9));
  for (int k = 0; k < max_steps; ++k) {
    const double t = k * ts;
    if (options.on_step) options.on_step(k, t);
    path.Window(progress, ts, reference);
    const std::vector<Obstacle> obstacles = ObstaclesAt(scenario, t);
    const controller::MpcInput in{x, u_prev, reference, obstacles, wall_segments};
    if (options.on_controller_input) options.on_controller_input(in);
    const auto start = std::chrono::steady_clock::now();
    const controller::MpcResult& r = mpc.Step(in);
    const auto stop = std::chrono::steady_clock::now();
    const Input u = r.command;

    StepLog log;
    log.t = t;
    log.state = x;
    log.input = u;
    log.speed_difference = controller::SpeedDifference(
        x[controller::kVf], x[controller::kVr], u[controller::kDeltaF], u[controller::kDeltaR]);
    log.linearised_speed_difference = r.linearised_speed_difference;
    const Clearances c = Measure(scenario, wall_polylines, x, t);
    log.obstacle_distances = c.obstacles;
    log.wall_distances = c.walls;
    log.progress = progress;
    log.lateral_error = path.LateralOffset(Vec2(x[0], x[1]), progress);
    log.compute_time_us = std::chrono::duration<double, std::micro>(stop - start).count();
    log.status = r.status;
    log.num_candidates = static_cast<int>(r.candidates.size());
    log.chosen_shift =
        r.chosen_candidate >= 0 ? r.candidates[r.chosen_candidate].lateral_shift : 0.0;
    log.qp_iterations = r.qp_iterations;
    run.steps.push_back(log);
    times.push_back(log.compute_time_us);
    lateral_sq += log.lateral_error * log.lateral_error;
    sum.lateral_max = std::max(sum.lateral_max, std::abs(log.lateral_error));
    if (controller::IsFallback(r.status)) ++sum.fallback_steps;
    if (r.status == controller::MpcStatus::kOptimal) {
      sum.max_linearised_speed_difference =
          std::max(sum.max_linearised_speed_difference, std::abs(r.linearised_speed_difference));
    }

    // Limits: Eq. (23) rates, Eq. (24) inputs; Eq. (25) speeds are checked on the plant below.
    for (int i = 0; i < controller::kNumInputs; ++i) {
      std::ostringstream os;
      if (!(u[i] >= settings.u_min[i] - kTol && u[i] <= settings.u_max[i] + kTol)) {
        os << "t=" << t << " s: u[" << i << "] = " << u[i] << " outside [" << settings.u_min[i]
           << ", " << settings.u_max[i] << "]";
        violation(os.str());
      }
      const double du = u[i] - u_prev[i];
      if (!(du >= settings.du_min[i] - kTol && du <= settings.du_max[i] + kTol)) {
        os << "t=" << t << " s: du[" << i << "] = " << du << " outside [" << settings.du_min[i]
           << ", " << settings.du_max[i] << "]";
        violation(os.str());
      }
    }

    // Plant: RK4 with the input held; collisions, clearances, speeds and the speed difference
    // are checked every check_every sub-steps.
    const double h = ts / substeps;
    for (int done = 0; done < substeps;) {
      const int chunk = std::min(check_every, substeps - done);
      x = controller::IntegrateRk4(scenario.robot, x, u, h * chunk, chunk);
      done += chunk;
      const double tc = t + h * done;
      const Clearances cc = Measure(scenario, wall_polylines, x, tc);
      sum.min_clearance_obstacles = std::min(sum.min_clearance_obstacles, cc.min_obstacle);
      sum.min_clearance_walls = std::min(sum.min_clearance_walls, cc.min_wall);
      if (cc.overlap && !sum.collision) {
        sum.collision = true;
        sum.collision_time = tc;
      }
      sum.max_speed_difference = std::max(
          sum.max_speed_difference,
          std::abs(controller::SpeedDifference(x[controller::kVf], x[controller::kVr],
                                               u[controller::kDeltaF], u[controller::kDeltaR])));
      for (int w : {controller::kVf, controller::kVr}) {
        if (!(x[w] >= settings.wheel_speed_min - kTol && x[w] <= settings.wheel_speed_max + kTol)) {
          std::ostringstream os;
          os << "t=" << tc << " s: wheel speed " << (w == controller::kVf ? "v_f" : "v_r") << " = "
             << x[w] << " outside [" << settings.wheel_speed_min << ", " << settings.wheel_speed_max
             << "]";
          violation(os.str());
        }
      }
    }
    u_prev = u;
    if (!x.allFinite()) break;  // cannot happen with the rigid-body plant; never loop on NaN
    progress = path.Project(Vec2(x[0], x[1]), progress);
    if (scenario.end.reach_reference_end && progress >= path.length()) {
      sum.reached_end = true;
      sum.time_to_end = t + ts;
      break;
    }
  }
  sum.steps = static_cast<int>(run.steps.size());
  if (!sum.reached_end) sum.time_to_end = sum.steps * ts;
  sum.lateral_rms = sum.steps > 0 ? std::sqrt(lateral_sq / sum.steps) : 0.0;
  sum.step_time_us = Stats(times);
  return run;
}

}  // namespace wardfleet::runs
