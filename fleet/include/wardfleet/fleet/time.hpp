#pragma once
// The fleet's one time type (issue 16). Every time the core takes or gives is a moment on the
// fleet clock: seconds since the Unix epoch, counted steadily within a run (rmf_traffic's
// Time/Duration, with a double count so that a simulated clock of k * 0.1 s is exact as before).
//
// The core has no clock: the caller says what time it is. The serve process counts its steady
// clock from the Unix time of its start (`Server::FleetTime`, server/src/serve.cpp), so that job
// histories stay in Unix time across restarts while a cycle's time never jumps with the wall
// clock; the in-process runs start their simulated clock at 0 (the job histories of a simulation
// begin at the epoch).
// Durations are seconds: `Duration` where a type helps, `double` seconds (SI) inside a module.
#include <chrono>
#include <ratio>

namespace wardfleet::fleet {

/// The clock's type only: it has no now(), by design (the core reads no clock).
struct FleetClock {
  using rep = double;
  using period = std::ratio<1>;
  using duration = std::chrono::duration<double>;
  using time_point = std::chrono::time_point<FleetClock>;
  static constexpr bool is_steady = true;
};

using Duration = FleetClock::duration;
using Time = FleetClock::time_point;

/// The moment `seconds` after the epoch.
constexpr Time TimeAt(double seconds) { return Time(Duration(seconds)); }
/// Seconds since the epoch: what the job store records and the wire carries.
constexpr double Seconds(Time t) { return t.time_since_epoch().count(); }
/// A duration in seconds.
constexpr double Seconds(Duration d) { return d.count(); }

}  // namespace wardfleet::fleet
