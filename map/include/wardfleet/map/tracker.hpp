#pragma once
// Tracking of moving objects (people, beds, carts, robots) from the detections of the ceiling
// infrastructure sensor nodes (ISNs), and their output as the controller's CVTR obstacles.
// docs/tracker.md has the model, the noise values, the gating, the lifecycle and the measured
// accuracy.
//
// In brief: every track is an IMM of two extended Kalman filters (a quiet and a manoeuvring noise
// level) on the constant velocity and turn rate (CVTR) model with the exact closed-form
// prediction. Frames are applied one ISN frame at a time in stamp order (a short reorder buffer
// absorbs the ISNs' latency), each frame by chi-square gating on the position innovation and an
// optimal assignment (assignment.hpp) of its detections to the tracks.

#include <Eigen/Core>
#include <array>
#include <span>
#include <string_view>
#include <vector>

#include "wardfleet/controller/geometry.hpp"
#include "wardfleet/controller/obstacle.hpp"

namespace wardfleet::map {

using controller::Vec2;

/// What an ISN says an object is.
enum class ObjectClass : int { kPerson = 0, kBed = 1, kCart = 2, kRobot = 3, kOther = 4 };
inline constexpr int kNumObjectClasses = 5;
const char* ToString(ObjectClass object_class);

/// One object seen by one ISN in one frame. World frame, SI units.
struct Detection {
  ObjectClass object_class = ObjectClass::kOther;
  Vec2 position = Vec2::Zero();  ///< m, centre of the oriented box
  /// rad; the box's long axis, known only up to pi (the tracker resolves the ambiguity). Read for
  /// the classes whose box heading is meaningful (TrackerSettings::box_heading_valid), ignored
  /// (but still required finite) for the others, e.g. people.
  double heading = 0.0;
  double length = 0.5;  ///< m, box extent along `heading`; > 0
  double width = 0.5;   ///< m, box extent across it; > 0
  /// m^2, covariance of `position`; symmetric positive definite (the ISNs give about 0.03 m
  /// standard deviation).
  Eigen::Matrix2d position_covariance = Eigen::Matrix2d::Identity() * 0.03 * 0.03;
  /// The robot's id (>= 0) when the ISN identified a robot of ours, else -1. A detection with an
  /// id goes to that robot's track directly, whatever its class.
  int robot_id = -1;
};

/// The process noise of one class of objects: an IMM of two CVTR filters that differ only in the
/// level of their white-noise inputs. The quiet filter gives precise speeds while an object moves
/// steadily or stands; the manoeuvring one follows starts, stops and turns.
struct MotionNoise {
  /// Power spectral density of the white world-frame acceleration (each axis) of the quiet filter,
  /// m^2/s^3; (0, 100].
  double quiet_accel_psd = 0.005;
  /// The same for the manoeuvring filter, m^2/s^3; [quiet_accel_psd, 100].
  double maneuver_accel_psd = 1.0;
  /// PSD of the white turn acceleration of the quiet filter, rad^2/s^3; (0, 100].
  double quiet_turn_psd = 0.005;
  /// The same for the manoeuvring filter, rad^2/s^3; [quiet_turn_psd, 100].
  double maneuver_turn_psd = 0.5;
  /// rad/s; the turn-rate estimate is clamped to +-max_turn_rate and its standard deviation capped
  /// there (while an object stands its turn rate is unobservable); (0, 10].
  double max_turn_rate = 2.0;

  /// Throws std::invalid_argument naming `owner`.field and the value.
  void Validate(std::string_view owner) const;
};

/// Every tuning value of the tracker, with the unit and valid range of each field. Defaults are
/// the values docs/tracker.md was measured with.
struct TrackerSettings {
  // --- Motion model ----------------------------------------------------------------------------
  /// Used for ObjectClass::kPerson and kOther (MotionNoise's defaults).
  MotionNoise person{};
  /// Used for beds, carts and robots: smoother, and slower to turn.
  MotionNoise vehicle{.quiet_accel_psd = 0.003,
                      .maneuver_accel_psd = 1.0,
                      .quiet_turn_psd = 0.01,
                      .maneuver_turn_psd = 0.5,
                      .max_turn_rate = 1.0};
  /// s; mean time an object stays in steady motion before a manoeuvre (IMM switching); (0, 1000].
  double quiet_mean_duration = 10.0;
  /// s; mean duration of a manoeuvre; (0, 1000].
  double maneuver_mean_duration = 1.0;
  /// Probability of the manoeuvring filter when a track is born; [0, 1].
  double initial_maneuver_probability = 0.5;
  /// m/s; standard deviation of each velocity component of a new track (born at zero velocity);
  /// (0, 10].
  double initial_speed_sigma = 1.0;
  /// rad/s; standard deviation of the turn rate when a track is born; (0, 10].
  double initial_turn_rate_sigma = 0.3;

  // --- Association -----------------------------------------------------------------------------
  /// Gate on the squared Mahalanobis distance of the position innovation (chi-square, 2 degrees of
  /// freedom): 13.8 keeps 99.9 % of true detections; (0, 100].
  double gate_chi2 = 13.8;
  /// 1/m^2; expected density of false detections and new objects in one frame. A detection is
  /// assignable to a track only if the likelihood of the pair, N(innovation; 0, S), exceeds it:
  /// the gate of an uncertain (coasting) track shrinks, in Mahalanobis terms, below gate_chi2, so
  /// that it does not pick up clutter far from where it was last seen; (0, 100].
  double clutter_density = 0.02;
  /// m; an unassigned detection starts a track only if it is farther than this from every track's
  /// predicted position and outside every track's gate, so that a detection that just missed its
  /// track's gate does not start a duplicate; [0, 5].
  double birth_exclusion_radius = 0.3;

  // --- Lifecycle -------------------------------------------------------------------------------
  /// M of the M-of-N confirmation: a tentative track is confirmed once it has `confirm_hits`
  /// detections within `confirm_window` seconds (the window, not a count of frames, because an
  /// object is seen by one to three ISNs at 10 Hz each); [1, 50].
  int confirm_hits = 5;
  double confirm_window = 0.5;  ///< s; (0, 10]
  /// s; a tentative track with no detection for this long is deleted; (0, 60].
  double tentative_max_unseen = 0.3;
  /// s; a confirmed track is reported as coasting after this long without a detection;
  /// (0, confirmed_max_unseen].
  double coast_after = 0.25;
  /// s; a confirmed track with no detection for this long is deleted; (0, 60].
  double confirmed_max_unseen = 1.0;
  /// m; a track is deleted as soon as the standard deviation of its position along the worst
  /// direction exceeds this; (0, 100].
  double max_position_sigma = 0.5;

  // --- Heading ---------------------------------------------------------------------------------
  /// m/s; the motion-derived heading is used at or above this speed. Below it, the heading is held
  /// at its last well-observed value, the reported turn rate is zero and no box heading is fused
  /// into the motion filter (at 3 cm position noise the speed of a standing object reads
  /// 0.03-0.06 m/s); (0, 5].
  double motion_heading_min_speed = 0.2;
  /// For each ObjectClass (indexed by its value): whether the box heading of its detections means
  /// something. People's does not.
  std::array<bool, kNumObjectClasses> box_heading_valid{false, true, true, true, false};
  /// Fuse the box heading (pi-ambiguity resolved against the motion heading) as a measurement of
  /// the direction of motion, for classes with a valid box heading, when moving. Off for vehicles
  /// that crab (move sideways to their body axis).
  bool fuse_box_heading = true;
  /// rad; standard deviation of a box heading measurement; (0, pi].
  double box_heading_sigma = 0.1;
  /// Gate on the squared normalised box-heading innovation (chi-square, 1 degree of freedom):
  /// 6.63 keeps 99 %; a body turned farther from the direction of motion is not fused; (0, 100].
  double box_heading_gate_chi2 = 6.63;
  /// rad^2/s; random-walk PSD of the body orientation filter (the obstacle's box heading);
  /// (0, 100].
  double body_heading_psd = 0.05;
  /// Weight of a new detection in the running mean of a track's box length and width; (0, 1].
  double box_size_smoothing = 0.1;

  // --- Time ------------------------------------------------------------------------------------
  /// s; frames are held back and applied in stamp order once the newest stamp seen is this much
  /// later than theirs (or on AdvanceTo); a frame older than the last applied one is dropped. Must
  /// cover the spread of the ISNs' latencies (20-50 ms); 0 applies every frame on arrival; [0, 1].
  double reorder_window = 0.06;

  /// Throws std::invalid_argument naming the field and value when a value is out of range.
  void Validate() const;
};

enum class TrackStatus {
  kTentative,  ///< not yet confirmed; not an obstacle
  kConfirmed,  ///< confirmed and seen within coast_after
  kCoasting,   ///< confirmed, unseen for more than coast_after: predicted only
};
const char* ToString(TrackStatus status);

/// Indices into Track::state.
enum TrackStateIndex : int {
  kTrackX = 0,
  kTrackY = 1,
  kTrackHeading = 2,
  kTrackSpeed = 3,
  kTrackTurnRate = 4
};
/// [x (m), y (m), heading (rad, direction of motion), speed (m/s, >= 0), turn rate (rad/s)].
using TrackState = Eigen::Matrix<double, 5, 1>;
using TrackCovariance = Eigen::Matrix<double, 5, 5>;

/// A track as reported, predicted to the stamp it was asked for.
struct Track {
  int id = 0;                                      ///< unique within the tracker, never reused
  ObjectClass object_class = ObjectClass::kOther;  ///< the majority class of its detections
  TrackStatus status = TrackStatus::kTentative;
  int robot_id = -1;  ///< the robot's id when a detection identified it, else -1
  /// CVTR state. The heading is the direction of motion while speed >= motion_heading_min_speed;
  /// below that it is held at its last well-observed value (for a class with a valid box heading:
  /// the body orientation, pointed along the last motion) and its variance reads pi^2/3
  /// (unobservable).
  TrackState state = TrackState::Zero();
  /// Covariance of `state` (the filter's velocity covariance mapped to heading and speed).
  TrackCovariance covariance = TrackCovariance::Identity();
  Vec2 velocity = Vec2::Zero();  ///< m/s, world frame (what the filter estimates)
  /// rad; body orientation from the box headings (classes with a valid box heading), pointing
  /// along the motion when moving; otherwise equal to the state's heading.
  double body_heading = 0.0;
  double length = 0.5;       ///< m, running mean of the box lengths
  double width = 0.5;        ///< m, running mean of the box widths
  double stamp = 0.0;        ///< s, the time `state` refers to
  double first_seen = 0.0;   ///< s, stamp of its first detection
  double last_update = 0.0;  ///< s, stamp of its last detection
  int hits = 0;              ///< detections assigned to it
  /// Probability of the manoeuvring filter of the IMM at `last_update`.
  double maneuver_probability = 0.0;
};

/// What ProcessFrame did with a frame.
enum class FrameStatus {
  kAccepted,     ///< applied, or held in the reorder buffer to be applied in stamp order
  kDroppedLate,  ///< older than a frame already applied: not used
};

/// Counters since construction.
struct TrackerStats {
  long frames_applied = 0;
  long frames_dropped_late = 0;
  long detections_assigned = 0;  ///< to an existing track
  long tracks_born = 0;
  long tracks_confirmed = 0;
  long tracks_deleted = 0;
};

/// Which tracks ToObstacles returns.
enum class RobotTracks {
  kInclude,  ///< every confirmed track
  kExclude,  ///< leave out the tracks of identified robots (the fleet predicts those itself)
};

class Tracker {
 public:
  /// Throws std::invalid_argument when `settings` fail Validate().
  explicit Tracker(TrackerSettings settings = {});

  /// Takes one ISN frame: every detection that ISN made at `stamp` (s). The frame is applied at
  /// once when reorder_window is 0, else held until a frame stamped at least reorder_window later
  /// arrives (or AdvanceTo passes it); held frames are applied in stamp order, ties in arrival
  /// order. Returns kDroppedLate, and uses nothing of the frame, when `stamp` is older than the
  /// last applied frame (the filters cannot go back in time).
  /// Throws std::invalid_argument naming the ISN (and the detection's index) when `stamp` is not
  /// finite or a detection has a non-finite value, a class outside ObjectClass, a length or width
  /// that is not positive, a position covariance that is not symmetric positive definite, a
  /// robot_id below -1, or the same robot_id as an earlier detection of the frame. Nothing of a
  /// frame that throws is used.
  FrameStatus ProcessFrame(int isn_id, double stamp, std::span<const Detection> detections);

  /// Applies the held frames stamped up to `now - reorder_window` (the ISNs have had that long to
  /// deliver everything older) and deletes the tracks that are stale at that time. Call it every
  /// cycle, so that held frames are applied and tracks die when the ISNs fall silent. Throws
  /// std::invalid_argument when `now` is not finite.
  void AdvanceTo(double now);

  /// Every live track, predicted to `stamp` (s) with the CVTR model (a track whose state is newer
  /// than `stamp` is returned as it is). Tracks that would be deleted by `stamp` (unseen too long,
  /// too uncertain) are left out even if AdvanceTo has not yet removed them. Ordered by id.
  std::vector<Track> Tracks(double stamp) const;

  /// The confirmed (and coasting) tracks as the controller's obstacles, predicted to `stamp`:
  /// id = track id; an oriented box of the track's mean length and width at its body heading for
  /// classes with a valid box heading, else a square of the larger of the two along the motion
  /// heading; the world-frame velocity and the turn rate (zero below motion_heading_min_speed).
  std::vector<controller::Obstacle> ToObstacles(double stamp,
                                                RobotTracks robots = RobotTracks::kInclude) const;

  const TrackerSettings& settings() const { return settings_; }
  const TrackerStats& stats() const { return stats_; }
  /// Number of live tracks (tentative ones included) as of the last applied frame.
  int num_tracks() const { return static_cast<int>(tracks_.size()); }

 private:
  // The filter works on [x, y, vx, vy, omega] (world-frame velocity vector; the same CVTR model,
  // but no singularity at rest, docs/tracker.md); Report() maps it to Track::state.
  using FilterState = Eigen::Matrix<double, 5, 1>;
  using FilterCovariance = Eigen::Matrix<double, 5, 5>;
  static constexpr int kNumModes = 2;  // 0: quiet, 1: manoeuvring
  struct ModeEstimate {
    FilterState x = FilterState::Zero();
    FilterCovariance P = FilterCovariance::Identity();
  };
  struct TrackData {
    int id = 0;
    int robot_id = -1;
    bool confirmed = false;
    std::array<ModeEstimate, kNumModes> modes{};
    std::array<double, kNumModes> mode_probability{};
    double stamp = 0.0;  // of `modes`: the last detection (the filter is only stepped on updates)
    double first_seen = 0.0;
    std::array<int, kNumObjectClasses> class_votes{};
    std::vector<double> recent_hits;  // stamps of the last confirm_hits detections
    int hits = 0;
    double length = 0.5, width = 0.5;
    bool has_body_heading = false;  // body orientation filter (classes with a valid box heading)
    double body_heading = 0.0, body_heading_variance = 0.0;
    double held_heading = 0.0;  // last well-observed direction of motion
    ObjectClass Class() const;
  };
  struct Prediction {
    std::array<ModeEstimate, kNumModes> modes{};  // each mode's prediction from the mixed start
    std::array<double, kNumModes> probability{};  // predicted mode probabilities
    ModeEstimate combined;
  };
  struct Frame {
    int isn_id = 0;
    double stamp = 0.0;
    std::vector<Detection> detections;
  };

  void ApplyFrame(const Frame& frame);
  void ReleaseFrames(double up_to);
  void DeleteStale(double stamp);
  Prediction Predict(const TrackData& track, double stamp) const;
  void Update(TrackData& track, const Prediction& prediction, const Detection& detection,
              double stamp);
  TrackData NewTrack(const Detection& detection, double stamp) const;
  void StartTrack(const Detection& detection, double stamp);
  Track Report(const TrackData& track, const Prediction& prediction, double stamp) const;
  bool IsStale(const TrackData& track, const Prediction& prediction, double stamp) const;
  const MotionNoise& NoiseFor(ObjectClass object_class) const;

  TrackerSettings settings_;
  TrackerStats stats_;
  std::vector<TrackData> tracks_;
  std::vector<Frame> pending_;  // held frames, sorted by stamp (stable)
  double newest_stamp_;         // newest frame stamp seen
  double applied_until_;        // stamp of the last applied frame; older frames are late
  int next_id_ = 1;
};

}  // namespace wardfleet::map
