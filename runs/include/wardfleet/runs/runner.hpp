#pragma once
// The deterministic closed loop of a scenario: the controller at T_s, the rigid-body plant of
// paper-scenarios.md integrated with RK4 between steps (inputs held), obstacles moving with CVTR,
// and everything paper-scenarios.md asks a run to report.

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "wardfleet/controller/mpc.hpp"
#include "wardfleet/runs/scenario.hpp"

namespace wardfleet::runs {

/// One controller step of a run, as the CSV of paper-scenarios.md lists it.
struct StepLog {
  double t = 0.0;                            ///< s, at the start of the step
  controller::State state;                   ///< zeta(k), true (plant)
  controller::Input input;                   ///< u(k) applied over [t, t + T_s]
  double speed_difference = 0.0;             ///< m/s, Eq. (18) on the plant at t
  double linearised_speed_difference = 0.0;  ///< m/s, Eq. (19) at the solution (0 on fallback)
  std::vector<double> obstacle_distances;    ///< m, footprint to each obstacle (NaN: not present)
  std::vector<double> wall_distances;        ///< m, footprint to each wall polyline
  double lateral_error = 0.0;                ///< m, C.G. from the reference, positive left
  double progress = 0.0;                     ///< m, arc length along the reference
  double compute_time_us = 0.0;              ///< wall time of the controller step
  controller::MpcStatus status = controller::MpcStatus::kOptimal;
  int num_candidates = 0;
  double chosen_shift = 0.0;  ///< m, lateral shift of the applied candidate
  int qp_iterations = 0;
};

struct TimingStats {
  double median = 0.0, p99 = 0.0, max = 0.0;  ///< microseconds
};
/// Median, p99 (linear interpolation between order statistics) and max; zeros when empty.
TimingStats Stats(std::vector<double> values);
/// The q-quantile (q in [0, 1]) of sorted values, linear between order statistics; 0 when empty.
double QuantileOfSorted(const std::vector<double>& sorted, double q);

struct RunSummary {
  std::string scenario;
  controller::Variant variant = controller::Variant::kProposed;
  bool collision = false;
  std::optional<double> collision_time;  ///< s, first overlap
  double min_clearance_obstacles = 0.0;  ///< m (checked every 10 ms of the plant)
  double min_clearance_walls = 0.0;      ///< m
  double lateral_rms = 0.0;              ///< m
  double lateral_max = 0.0;              ///< m
  double max_speed_difference = 0.0;     ///< m/s, |Eq. (18)| on the nonlinear plant, every 10 ms
  double max_linearised_speed_difference = 0.0;  ///< m/s, |Eq. (19)| at the solutions
  bool limits_held = true;                       ///< every input, rate and wheel-speed limit held
  std::vector<std::string> limit_violations;     ///< the first few, when not
  bool reached_end = false;
  double time_to_end = 0.0;  ///< s; the time the run stopped when the end was not reached
  int steps = 0;
  int fallback_steps = 0;
  TimingStats step_time_us;
};

struct RunOptions {
  /// Receives every QP solved (for --dump-qp); may be null.
  controller::QpObserver* qp_observer = nullptr;
  /// Called before each step with its index (lets an observer label what follows); may be empty.
  std::function<void(int step, double t)> on_step;
  /// Called with every controller input just before the step (the benchmark records them).
  std::function<void(const controller::MpcInput& input)> on_controller_input;
};

struct RunResult {
  Scenario scenario;
  std::vector<StepLog> steps;
  RunSummary summary;
  std::vector<Vec2> reference_points;  ///< the dense reference, for figures
};

/// The active obstacles at time t (CVTR-propagated from their appear state), as the controller
/// sees them; `index` receives each one's index in scenario.obstacles when given.
std::vector<controller::Obstacle> ObstaclesAt(const Scenario& scenario, double t,
                                              std::vector<int>* index = nullptr);

/// Runs the scenario to its end condition. Deterministic except for compute_time_us.
RunResult RunScenario(const Scenario& scenario, const RunOptions& options = {});

}  // namespace wardfleet::runs
