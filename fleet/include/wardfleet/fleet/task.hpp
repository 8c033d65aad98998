#pragma once
// A robot's task as the lifecycle tracks it (JobManager): its mode and, within it, its leg.

namespace wardfleet::fleet {

/// What a robot is doing, as the fleet sees it.
enum class RobotMode {
  kIdle,      ///< no job (it may be driving home)
  kWorking,   ///< doing a job, returning a cancelled job's load, or going where GoTo sent it
  kCharging,  ///< driving to a charger or charging there
  kPaused,    ///< paused by staff (or by an emergency stop): held still
  kError,     ///< the robot reports a fault: held still, its job taken back
  kOffline,   ///< no report for longer than offline_timeout
};
/// "idle", "working", "charging", "paused", "error", "offline".
const char* ToString(RobotMode mode);

/// Where a robot is going, within its mode.
enum class Leg {
  kNone,        ///< standing where it is
  kHome,        ///< to its home (parking) place
  kToPickup,    ///< its job's pickup
  kAtPickup,    ///< waiting at the pickup for "aboard" / "loaded"
  kToDropoff,   ///< its job's drop-off
  kAtDropoff,   ///< waiting at the drop-off for "handed over" / "unloaded"
  kReturnLoad,  ///< a cancelled job's patient or load, back to the pickup
  kAtReturn,    ///< waiting there for staff to take the patient or load off
  kToCharger,   ///< to a free charger
  kCharge,      ///< at a charger until charged
  kBackOff,     ///< resolving a deadlock: to a place off the others' way, then its leg again
  kGoTo,        ///< to the place JobManager::GoTo sent it to (`serve --goal`, the tour, staff)
};
/// "none", "home", "to_pickup", "at_pickup", "to_dropoff", "at_dropoff", "return_load",
/// "at_return", "to_charger", "charge", "back_off", "go_to".
const char* ToString(Leg leg);

/// Whether a robot on this leg drives (to a place or on a back-off) rather than stands or waits.
bool Driving(Leg leg);

}  // namespace wardfleet::fleet
