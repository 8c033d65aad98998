#include "wardfleet/cli/progress.hpp"

#include <cstdio>
#include <stdexcept>

namespace wardfleet::cli {

ProgressThrottle::ProgressThrottle(Clock::time_point start, Clock::duration every)
    : every_(every), next_(start + every) {
  if (every <= Clock::duration::zero()) {
    throw std::invalid_argument("ProgressThrottle: every must be positive, got " +
                                std::to_string(std::chrono::duration<double>(every).count()) +
                                " s");
  }
}

bool ProgressThrottle::Due(Clock::time_point now) {
  if (now < next_) return false;
  next_ = now + every_;
  return true;
}

std::string SimulateProgressLine(const runs::WardSimProgress& p) {
  char line[128];
  std::snprintf(line, sizeof line, "simulate: t = %.0f / %.0f s, %d of %d jobs completed", p.t,
                p.duration, p.jobs_completed, p.jobs_requested);
  return line;
}

}  // namespace wardfleet::cli
