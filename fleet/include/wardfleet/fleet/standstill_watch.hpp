#pragma once
// The measure of a deadlock, for `wardfleet simulate` and `wardfleet serve` alike
// (docs/sim.md, "Ward simulation"). A robot meant to drive that has not moved 0.3 m for
// deadlock_time counts once as a standstill. A robot queued for its place or for a chain of narrow
// sections is not meant to drive, unless it is in a cycle of such waits; a queue wait longer than
// deadlock_time counts as a long wait instead. Core code: no clock, no threads.

#include <map>
#include <set>
#include <string>
#include <vector>

#include "wardfleet/controller/geometry.hpp"
#include "wardfleet/fleet/coordinator.hpp"
#include "wardfleet/fleet/job_manager.hpp"

namespace wardfleet::fleet {

/// A standstill as it is counted.
struct Standstill {
  Time t;
  std::string robot_id;
  std::string job_id;  ///< may be empty
  /// Describe(AsEvent(s)): "deadlock: not moved for 60 s while to_pickup bay_10".
  event::Standstill what;
};
/// The standstill as a fleet event (an alarm: staff should look).
FleetEvent AsEvent(const Standstill& s);

class StandstillWatch {
 public:
  /// Throws std::invalid_argument unless deadlock_time (s) is positive and finite.
  explicit StandstillWatch(double deadlock_time = 60.0);

  /// At time `now`, after a cycle of the manager and the coordinator: every robot of the manager
  /// that has a pose in `poses` (its true or its reported pose) and is not in `offline`. Returns
  /// the standstills counted now.
  std::vector<Standstill> Update(Time now, const JobManager& manager,
                                 const Coordinator& coordinator,
                                 const std::map<std::string, controller::Pose2>& poses,
                                 const std::set<std::string>& offline);

  int standstills() const { return standstills_; }
  int long_waits() const { return long_waits_; }

 private:
  struct Watched {
    controller::Pose2 still_pose;  ///< where it was when it last moved 0.3 m
    double still_since = 0.0;
    bool counted = false;        ///< this standstill is counted already
    double queued_since = -1.0;  ///< s; waiting for a place or a section since (-1: not)
    bool wait_counted = false;   ///< this wait is counted as a long wait already
  };
  double deadlock_time_;
  std::map<std::string, Watched> watched_;
  int standstills_ = 0;
  int long_waits_ = 0;
};

}  // namespace wardfleet::fleet
