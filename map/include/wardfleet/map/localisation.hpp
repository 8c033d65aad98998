#pragma once
// Per-robot localisation (docs/server.md, "Localisation"): the robot's pose fused from the ISN
// detections that carry its id (position with its covariance, and the box heading, known only up
// to pi) and its wheel odometry (measured wheel speeds and steering angles through the rigid-body
// model, controller::BodyVelocityOf). An extended Kalman filter on [x, y, theta]; odometry is its
// input, detections its measurements.
//
// The heading's pi-ambiguity: the filter starts, from the first detection, with two hypotheses
// (the box heading and the box heading + pi), each an EKF of its own, and keeps the likelihood of
// each one's position innovations. As soon as the robot moves, the wrong hypothesis predicts it
// the wrong way and its likelihood collapses; it is dropped once the log-likelihood ratio exceeds
// LocaliserSettings::resolve_log_ratio. While both live, the more likely one is reported (a prior
// from the place the robot stands at breaks the tie while it stands still).
//
// Time: every argument is seconds on the server's clock (ClockOffset maps a sender's stamps).
// Detections are held for reorder_window seconds and applied in time order, so that the ISNs'
// different latencies do not reorder them; the estimate at any later time is the posterior
// predicted through the odometry received since. Deterministic, no clock of its own.

#include <Eigen/Core>
#include <cstdint>
#include <deque>
#include <optional>
#include <vector>

#include "wardfleet/controller/geometry.hpp"
#include "wardfleet/controller/settings.hpp"
#include "wardfleet/controller/types.hpp"

namespace wardfleet::map {

using controller::Pose2;
using controller::Vec2;

/// Maps a sender's clock (nanoseconds) to the server's (seconds) without synchronised clocks: the
/// offset is the least (arrival - stamp) over the last `window` observations, i.e. the sender's
/// clock offset plus the least transport latency seen (a message is never early). Deterministic.
class ClockOffset {
 public:
  explicit ClockOffset(std::size_t window = 200) : window_(window) {}
  /// A message stamped `stamp_ns` on the sender's clock arrived at `arrival` (server s).
  void Observe(std::int64_t stamp_ns, double arrival);
  /// `stamp_ns` on the server's clock; requires at least one observation.
  double ToServer(std::int64_t stamp_ns) const;
  bool known() const { return !offsets_.empty(); }
  double offset() const;  ///< s: server time = stamp + offset

 private:
  std::size_t window_;
  std::deque<double> offsets_;  // arrival - stamp, oldest first
};

/// What the robot's encoders say (RobotOdometry).
struct WheelState {
  double v_f = 0.0;      ///< m/s
  double v_r = 0.0;      ///< m/s
  double delta_f = 0.0;  ///< rad
  double delta_r = 0.0;  ///< rad
};

struct LocaliserSettings {
  /// rad; standard deviation of a detection's box heading; (0, pi].
  double heading_sigma = 0.1;
  /// m/s per sqrt(Hz) style white noise on the odometry-predicted velocity, each axis, added as
  /// (speed_noise^2 + (speed_noise_fraction * speed)^2) * dt to the position variance.
  double speed_noise = 0.03;
  double speed_noise_fraction = 0.05;
  /// rad/s; white noise on the predicted yaw rate, as yaw_rate_noise^2 * dt.
  double yaw_rate_noise = 0.05;
  /// Squared Mahalanobis distance of a position innovation beyond which the detection is not
  /// fused (chi-square, 2 dof: 25 is far beyond noise); (0, 1000].
  double gate_chi2 = 25.0;
  /// After this many gated-out detections in a row the filter starts again from the next one (the
  /// robot was moved by hand, or the filter diverged); >= 1.
  int max_rejections = 10;
  /// Log-likelihood ratio at which the less likely heading hypothesis is dropped; > 0.
  double resolve_log_ratio = 9.0;
  /// Log-likelihood given at the start to the hypothesis nearer the heading prior; >= 0.
  double prior_log_bonus = 3.0;
  /// s; detections are applied in time order once they are this much older than the newest one;
  /// [0, 1].
  double reorder_window = 0.06;
  /// s; odometry kept for predicting (older samples are forgotten); > reorder_window.
  double odometry_history = 2.0;
  /// s; an odometry sample older than this (relative to the time predicted to) is not
  /// extrapolated: the robot is taken to stand (its wheels' last report is stale); > 0.
  double max_extrapolation = 0.5;

  /// Throws std::invalid_argument naming the field and value.
  void Validate() const;
};

/// The fused estimate at a time.
struct PoseEstimate {
  double t = 0.0;          ///< s, server clock
  Pose2 pose;              ///< C.G. position and body heading
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Identity();
  WheelState wheels;       ///< the latest odometry (what the robot measures now)
  bool heading_resolved = false;  ///< one heading hypothesis left
  /// Two hypotheses left and nothing to choose between them: the filter started without a
  /// heading prior (the robot stood at no place) and the robot has not moved since (HeadingProbe).
  bool heading_ambiguous = false;
};

struct LocaliserStats {
  long detections_fused = 0;
  long detections_gated = 0;  ///< outside the gate: not fused
  long detections_late = 0;   ///< older than the posterior: not fused
  long restarts = 0;          ///< filter started again after max_rejections
  long odometry = 0;
};

class RobotLocaliser {
 public:
  /// Throws std::invalid_argument for invalid geometry or settings.
  explicit RobotLocaliser(const controller::VehicleGeometry& geometry,
                          LocaliserSettings settings = {});

  /// Wheel odometry measured at `t`.
  void AddOdometry(double t, const WheelState& wheels);
  /// A detection of this robot at `t`: position, its covariance, the box heading (pi-ambiguous).
  /// `heading_prior`, used only for the first detection (and a restart), breaks the tie between
  /// the two headings while the robot stands (e.g. the heading of the place it stands at).
  void AddDetection(double t, const Vec2& position, const Eigen::Matrix2d& covariance,
                    double box_heading, std::optional<double> heading_prior = std::nullopt);
  /// Applies the held detections stamped up to now - reorder_window, then predicts the posterior
  /// through the odometry to that time (so a robot no ISN sees is dead-reckoned).
  void AdvanceTo(double now);

  bool initialised() const { return !hypotheses_.empty(); }
  /// The estimate at `t` (>= the posterior's time; an earlier t gives the posterior itself):
  /// the posterior predicted through the odometry. Requires initialised().
  PoseEstimate EstimateAt(double t) const;
  /// s, server clock, of the last detection fused (or started from).
  double last_fix() const { return last_fix_; }
  std::optional<double> last_odometry() const;
  const LocaliserStats& stats() const { return stats_; }

 private:
  struct Hypothesis {
    Eigen::Vector3d x = Eigen::Vector3d::Zero();
    Eigen::Matrix3d P = Eigen::Matrix3d::Identity();
    double log_likelihood = 0.0;
  };
  struct Fix {
    double t;
    Vec2 position;
    Eigen::Matrix2d covariance;
    double box_heading;
    std::optional<double> heading_prior;
  };
  struct Odo {
    double t;
    WheelState wheels;
  };

  void Apply(const Fix& fix);
  void Start(const Fix& fix);
  // Predicts `h` from t0 to t1 through the odometry.
  void Predict(Hypothesis& h, double t0, double t1) const;
  const WheelState* WheelsAt(double t, double t_to) const;

  controller::VehicleGeometry geometry_;
  LocaliserSettings settings_;
  std::vector<Hypothesis> hypotheses_;  // 0, 1 or 2
  double posterior_t_ = 0.0;
  double last_fix_ = 0.0;
  double newest_fix_ = -1e300;
  int rejections_ = 0;
  bool prior_ = false;  // the filter started with a heading prior
  std::vector<Fix> pending_;  // sorted by t
  std::deque<Odo> odometry_;  // sorted by t
  LocaliserStats stats_;
};

/// The state the robot will have `dt` seconds from `start` if it keeps the input in force (the
/// last command: wheel accelerations and steering angles), by the rigid-body model (RK4); the wheel
/// speeds stay within [v_min, v_max]. What the server starts each MPC from (docs/server.md).
controller::State PredictForward(const controller::VehicleGeometry& geometry,
                                 const controller::State& start, const controller::Input& in_force,
                                 double dt, double v_min, double v_max);

}  // namespace wardfleet::map
