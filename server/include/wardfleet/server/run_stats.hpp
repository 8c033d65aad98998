#pragma once
// Figures the server keeps while it runs and writes at exit (docs/server.md, "Stats file"): the
// cycle's work times and each robot's command stream. Deterministic: times are arguments.

#include <vector>

namespace wardfleet::server {

struct Percentiles {
  double median = 0.0;
  double p99 = 0.0;
  double max = 0.0;
  std::size_t count = 0;
};
/// Nearest-rank median, 99th percentile and maximum; all 0 for no values.
Percentiles Summarise(std::vector<double> values);

/// One robot's command stream as published.
struct CommandStream {
  long count = 0;
  double first = 0.0;    ///< s, server clock, first command
  double last = 0.0;     ///< s, last command
  double max_gap = 0.0;  ///< s, longest time between two consecutive commands
  /// Commands per second from the first to the last (0 with fewer than two).
  double rate() const { return count >= 2 && last > first ? (count - 1) / (last - first) : 0.0; }
  void Published(double t);
};

}  // namespace wardfleet::server
