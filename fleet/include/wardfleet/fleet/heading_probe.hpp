#pragma once
// The heading probe (docs/server.md, "Heading probe"). An ISN sees a robot's box, whose heading is
// known only up to pi; the localiser tells the two apart from motion, or, while the robot stands,
// from the heading of the place it stands at. A robot that stands anywhere else (a server started
// or restarted while robots stood in a corridor) could face either way: routed with the wrong
// one, it turns in place the wrong way, or drives off backwards. Before such a robot gets a route,
// the server moves it straight along its own axis by a few centimetres (the same motion under
// either heading, up to its direction), which the localiser's detections resolve at once.
//
// Deterministic, no clock of its own: the caller passes the times, the measured wheel speeds and
// whether the axis is clear (ProbeSweep, checked against the map and the others).

#include "wardfleet/controller/geometry.hpp"
#include "wardfleet/controller/types.hpp"
#include "wardfleet/map/localisation.hpp"

namespace wardfleet::fleet {

struct HeadingProbeSettings {
  double distance = 0.15;         ///< m the robot moves along its axis; (0, 0.5]
  double speed = 0.1;             ///< m/s at most; (0, 0.3]
  double acceleration = 0.2;      ///< m/s^2, speeding up and braking; (0, 1]
  double wall_clearance = 0.05;   ///< m the swept footprint (ProbeSweep) keeps from walls; >= 0
  double others_clearance = 0.5;  ///< m it keeps from other robots and people; >= 0
  double max_wait = 20.0;         ///< s it waits for a clear axis before giving up; > 0
  /// Throws std::invalid_argument naming the field and value.
  void Validate() const;
};

/// The area a probe may sweep: the robot's footprint (length x width centred on `pose`) stretched
/// by `distance` both ways along its axis, since which way "forward" is is what it finds out.
controller::ConvexPolygon ProbeSweep(const controller::Pose2& pose, double length, double width,
                                     double distance);

/// One robot's probe: wait for a clear axis, move forward by `distance` (both wheels alike, wheels
/// straight), stop. The caller ends it as soon as the localiser resolves the heading.
class HeadingProbe {
 public:
  enum class Phase {
    kWaiting,  ///< at rest, the axis not clear: holding still
    kMoving,   ///< moving (or braking at the end)
    kDone,     ///< moved the distance and stopped
    kGaveUp,   ///< waited max_wait without a clear axis
  };

  /// Throws std::invalid_argument for invalid settings.
  explicit HeadingProbe(double t_start, HeadingProbeSettings settings = {});

  /// The command for the period [t, t + period): `wheels` the measured speeds now, `clear`
  /// whether ProbeSweep is clear now. Once moving it goes on (the sweep was clear for the whole
  /// move when it began) unless `clear` turns false, when it brakes and waits again.
  controller::Input Command(double t, double period, const map::WheelState& wheels, bool clear);

  Phase phase() const { return phase_; }
  bool finished() const { return phase_ == Phase::kDone || phase_ == Phase::kGaveUp; }
  double travelled() const { return travelled_; }  ///< m, along the axis, from the odometry
  const HeadingProbeSettings& settings() const { return s_; }

 private:
  HeadingProbeSettings s_;
  Phase phase_ = Phase::kWaiting;
  double waiting_since_;
  double travelled_ = 0.0;
};

const char* ToString(HeadingProbe::Phase phase);

}  // namespace wardfleet::fleet
