#include "wardfleet/map/isn_health.hpp"

#include <cmath>
#include <stdexcept>

namespace wardfleet::map {

IsnHealth::IsnHealth(const map::Facility& facility, double start, double silence_timeout)
    : silence_timeout_(silence_timeout) {
  if (!(silence_timeout > 0) || !std::isfinite(silence_timeout)) {
    throw std::invalid_argument("IsnHealth: silence_timeout = " + std::to_string(silence_timeout) +
                                ", must be positive");
  }
  for (const map::IsnMount& mount : facility.isns) {
    Isn isn;
    isn.coverage = mount.FloorCoverage();
    isn.last_heard = start;
    isns_.emplace(mount.id, std::move(isn));
  }
}

bool IsnHealth::Heard(const std::string& isn_id, double t) {
  const auto it = isns_.find(isn_id);
  if (it == isns_.end()) return false;
  if (!first_heard_) {
    first_heard_ = t;
    // Those not heard yet are counted from now: the sensors may start after the server.
    for (auto& [id, isn] : isns_) isn.last_heard = t;
  }
  it->second.last_heard = std::max(it->second.last_heard, t);
  it->second.heard = true;
  return true;
}

std::vector<IsnChange> IsnHealth::Update(double now) {
  std::vector<IsnChange> changes;
  if (!first_heard_) return changes;
  for (auto& [id, isn] : isns_) {
    const bool silent = now - isn.last_heard > silence_timeout_;
    if (silent != isn.silent) {
      isn.silent = silent;
      changes.push_back(IsnChange{id, silent, isn.last_heard});
    }
  }
  return changes;
}

bool IsnHealth::IsSilent(const std::string& isn_id) const {
  const auto it = isns_.find(isn_id);
  return it != isns_.end() && it->second.silent;
}

std::vector<std::string> IsnHealth::Silent() const {
  std::vector<std::string> out;
  for (const auto& [id, isn] : isns_) {
    if (isn.silent) out.push_back(id);
  }
  return out;
}

bool IsnHealth::IsBlind(const Vec2& p) const {
  bool in_silent = false;
  for (const auto& [id, isn] : isns_) {
    if (!map::PolygonContains(isn.coverage, p)) continue;
    if (!isn.silent) return false;
    in_silent = true;
  }
  return in_silent;
}

std::span<const Vec2> IsnHealth::Coverage(const std::string& isn_id) const {
  const auto it = isns_.find(isn_id);
  if (it == isns_.end()) return {};
  return it->second.coverage;
}

double IsnHealth::SpeedLimit(const Vec2& position, std::span<const Vec2> route_window,
                             double blind_speed) const {
  bool any_silent = false;
  for (const auto& [id, isn] : isns_) any_silent = any_silent || isn.silent;
  if (!any_silent) return std::numeric_limits<double>::infinity();
  if (IsBlind(position)) return blind_speed;
  for (const Vec2& p : route_window) {
    if (IsBlind(p)) return blind_speed;
  }
  return std::numeric_limits<double>::infinity();
}

}  // namespace wardfleet::map
