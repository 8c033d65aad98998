#include "wardfleet/fleet/delay.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

namespace wardfleet::fleet {

DelayEstimator::DelayEstimator(std::size_t window, std::size_t remembered)
    : window_(window), remembered_(remembered) {
  if (window_ == 0) throw std::invalid_argument("DelayEstimator: window = 0, must be >= 1");
  if (remembered_ == 0) throw std::invalid_argument("DelayEstimator: remembered = 0, must be >= 1");
}

void DelayEstimator::Published(std::uint64_t seq, double t) {
  published_[seq] = t;
  while (published_.size() > remembered_) published_.erase(published_.begin());
}

std::optional<double> DelayEstimator::OnEcho(std::uint64_t seq, double age, double t_seen) {
  if (seq == 0 || seq <= last_echoed_ || !(age >= 0) || !std::isfinite(t_seen)) return std::nullopt;
  const auto it = published_.find(seq);
  if (it == published_.end()) return std::nullopt;
  last_echoed_ = seq;
  const double sample = std::max(0.0, (t_seen - it->second - age) / 2.0);
  // Publications up to this one will not be echoed first any more.
  published_.erase(published_.begin(), std::next(it));
  samples_.push_back(sample);
  while (samples_.size() > window_) samples_.pop_front();
  ++total_;
  return sample;
}

std::optional<double> DelayEstimator::delay() const {
  if (samples_.empty()) return std::nullopt;
  std::vector<double> v(samples_.begin(), samples_.end());
  const std::size_t mid = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(mid), v.end());
  if (v.size() % 2 == 1) return v[mid];
  const double upper = v[mid];
  const double lower = *std::max_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(mid));
  return 0.5 * (lower + upper);
}

}  // namespace wardfleet::fleet
