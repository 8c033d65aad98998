#include "wardfleet/fleet/standstill_watch.hpp"

#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace wardfleet::fleet {

namespace {

constexpr double kMoved = 0.3;  // m

}  // namespace

FleetEvent AsEvent(const Standstill& s) {
  return FleetEvent{s.t, s.robot_id, s.job_id, s.what, /*alarm=*/true};
}

StandstillWatch::StandstillWatch(double deadlock_time) : deadlock_time_(deadlock_time) {
  if (!(deadlock_time > 0.0) || !std::isfinite(deadlock_time)) {
    throw std::invalid_argument(
        "StandstillWatch: deadlock_time = " + std::to_string(deadlock_time) +
        " is not a positive number of seconds");
  }
}

std::vector<Standstill> StandstillWatch::Update(
    Time now, const JobManager& manager, const Coordinator& coordinator,
    const std::map<std::string, controller::Pose2>& poses, const std::set<std::string>& offline) {
  const double t = Seconds(now);
  const std::map<std::string, ManagedRobot>& robots = manager.robots();
  // Who each queued robot waits for: the robot it is refused a section for (a holder, a
  // better-ranked waiter, or one standing in it), or the one going to or standing at its place.
  std::map<std::string, std::string> waits_for;
  for (const auto& [id, m] : robots) {
    if (manager.traffic().Waiting(id)) {
      waits_for[id] = manager.traffic().KeptOutBy(id);
    } else if (m.pending()) {
      for (const auto& [oid, om] : robots) {
        if (oid == id) continue;
        const map::Place* at = manager.StandingAt(om);
        if ((om.destination() == m.destination() && !om.pending()) ||
            (at != nullptr && at->name == m.destination())) {
          waits_for[id] = oid;
          break;
        }
      }
    }
  }
  // A queued robot whose waits lead back to itself waits for ever: a deadlock like any other.
  auto in_cycle = [&](const std::string& id) {
    std::string at = id;
    for (std::size_t k = 0; k <= robots.size(); ++k) {
      auto it = waits_for.find(at);
      if (it == waits_for.end() || it->second.empty()) return false;
      at = it->second;
      if (at == id) return true;
    }
    return false;
  };
  std::vector<Standstill> out;
  for (const auto& [id, m] : robots) {
    const auto pose = poses.find(id);
    if (pose == poses.end()) continue;
    const controller::Pose2& p = pose->second;
    auto [it, added] = watched_.try_emplace(id);
    Watched& w = it->second;
    if (added) {
      w.still_pose = p;
      w.still_since = t;
    }
    const bool off = offline.count(id) > 0;
    // Queued: waiting for its destination to be free, or at its wait pose for a chain of narrow
    // sections (held by a robot that is watched itself): not a deadlock, but a wait longer than
    // deadlock_time is counted as a long wait.
    const std::optional<RobotView> view = coordinator.Robot(id);
    const bool queued =
        !off && !in_cycle(id) &&
        (m.pending() ||
         (manager.traffic().Waiting(id) && view &&
          (view->activity == Activity::kArrived || view->activity == Activity::kIdle)));
    if (!queued) {
      w.queued_since = -1.0;
      w.wait_counted = false;
    } else if (w.queued_since < 0.0) {
      w.queued_since = t;
    } else if (t - w.queued_since > deadlock_time_ && !w.wait_counted) {
      w.wait_counted = true;
      ++long_waits_;
    }
    const bool should_move = !queued && !off && m.mode() != RobotMode::kPaused && Driving(m.leg());
    if (!should_move || std::hypot(p.x - w.still_pose.x, p.y - w.still_pose.y) > kMoved) {
      w.still_pose = p;
      w.still_since = t;
      w.counted = false;
    } else if (!w.counted && t - w.still_since > deadlock_time_) {
      w.counted = true;
      ++standstills_;
      out.push_back(
          {now, id, m.job_id, event::Standstill{deadlock_time_, m.leg(), m.destination()}});
    }
  }
  return out;
}

}  // namespace wardfleet::fleet
