#pragma once
// What the benchmarks share: thread CPU time (the machines here are shared; wall time would
// measure the neighbours) and percentiles of per-call samples.

#include <time.h>

#include <algorithm>
#include <cstddef>
#include <vector>

namespace wardfleet::bench {

inline double ThreadCpuMs() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e3 + static_cast<double>(ts.tv_nsec) * 1e-6;
}

/// The q-quantile (q in [0, 1]) of the samples, nearest rank; q = 1 is the maximum.
inline double Percentile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  const auto i = static_cast<std::size_t>(q * static_cast<double>(v.size() - 1) + 0.5);
  return v[std::min(i, v.size() - 1)];
}

}  // namespace wardfleet::bench
