#include "wardfleet/server/run_stats.hpp"

#include <algorithm>
#include <cmath>

namespace wardfleet::server {

Percentiles Summarise(std::vector<double> values) {
  Percentiles p;
  p.count = values.size();
  if (values.empty()) return p;
  std::sort(values.begin(), values.end());
  const auto rank = [&](double q) {
    const auto k = static_cast<std::size_t>(std::ceil(q * static_cast<double>(values.size())));
    return values[std::clamp<std::size_t>(k, 1, values.size()) - 1];
  };
  p.median = rank(0.5);
  p.p99 = rank(0.99);
  p.max = values.back();
  return p;
}

void CommandStream::Published(double t) {
  if (count == 0) {
    first = t;
  } else {
    max_gap = std::max(max_gap, t - last);
  }
  last = t;
  ++count;
}

}  // namespace wardfleet::server
