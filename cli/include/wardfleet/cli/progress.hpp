#pragma once
// Progress lines for the command line's long runs (`wardfleet simulate`, docs/sim.md): one on
// standard error about every so often of wall time. The wall clock is the command's: it reads
// the time and passes it in, so that the throttle has no clock of its own and is tested with
// made-up times (tests/cli/progress_test.cpp).

#include <chrono>
#include <string>

#include "wardfleet/runs/ward_sim.hpp"

namespace wardfleet::cli {

/// Says when the next progress line is due: `every` after the start, then `every` after the line
/// before it (a slow stretch does not bring a burst of lines after it).
class ProgressThrottle {
 public:
  using Clock = std::chrono::steady_clock;

  /// Throws std::invalid_argument unless every > 0.
  ProgressThrottle(Clock::time_point start, Clock::duration every);

  /// True when a line is due at `now`; the next one is then due `every` after `now`.
  bool Due(Clock::time_point now);

 private:
  Clock::duration every_;
  Clock::time_point next_;
};

/// "simulate: t = 1200 / 7200 s, 12 of 30 jobs completed": the simulated time reached (whole
/// seconds), the time cap, and the jobs completed of those requested.
std::string SimulateProgressLine(const runs::WardSimProgress& p);

}  // namespace wardfleet::cli
