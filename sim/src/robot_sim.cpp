#include "wardfleet/sim/robot_sim.hpp"

#include <algorithm>
#include <cmath>
#include <set>
#include <sstream>
#include <stdexcept>

#include "wardfleet/controller/checks.hpp"
#include "wardfleet/controller/model.hpp"

namespace wardfleet::sim {

using controller::Require;

namespace {

// The firmware's range check of one command field; empty when fine.
std::string CheckField(const char* name, double value, double limit) {
  if (!std::isfinite(value)) return std::string(name) + " is " + controller::FormatNumber(value);
  if (std::abs(value) > limit) {
    return std::string(name) + " = " + controller::FormatNumber(value) + " is beyond +-" +
           controller::FormatNumber(limit);
  }
  return {};
}

const Command& Newest(std::span<const Command> batch) {
  return *std::max_element(batch.begin(), batch.end(),
                           [](const Command& a, const Command& b) { return a.seq < b.seq; });
}

}  // namespace

std::string_view ToString(Mode mode) {
  switch (mode) {
    case Mode::kIdle:
      return "idle";
    case Mode::kDriving:
      return "driving";
    case Mode::kWatchdogBraking:
      return "watchdog_braking";
  }
  return "?";
}

std::optional<Mode> ParseMode(std::string_view text) {
  for (Mode m : {Mode::kIdle, Mode::kDriving, Mode::kWatchdogBraking}) {
    if (ToString(m) == text) return m;
  }
  return std::nullopt;
}

RobotParams RobotParams::Of(RobotKind kind) {
  const controller::RobotSpec& spec = controller::Spec(kind);
  RobotParams p;
  p.kind = kind;
  p.geometry = spec.geometry;
  p.emergency_deceleration = spec.emergency_deceleration;
  p.either_end_leads = spec.either_end_leads && controller::EitherEndMayLead(spec.geometry);
  if (p.either_end_leads) p.min_wheel_speed = -p.max_wheel_speed;  // its drives are alike
  return p;
}

void RobotParams::Validate() const {
  constexpr const char* kOwner = "RobotParams";
  geometry.Validate();
  Require(emergency_deceleration > 0 && std::isfinite(emergency_deceleration), kOwner,
          "emergency_deceleration", emergency_deceleration, "(0, inf)");
  Require(max_acceleration > 0 && std::isfinite(max_acceleration), kOwner, "max_acceleration",
          max_acceleration, "(0, inf)");
  Require(reject_acceleration >= max_acceleration && std::isfinite(reject_acceleration), kOwner,
          "reject_acceleration", reject_acceleration, "[max_acceleration, inf)");
  Require(steering_rate > 0 && std::isfinite(steering_rate), kOwner, "steering_rate", steering_rate,
          "(0, inf)");
  Require(max_steering > 0 && max_steering <= 1.5707963267948966, kOwner, "max_steering",
          max_steering, "(0, pi/2]");
  Require(min_wheel_speed <= 0 && std::isfinite(min_wheel_speed), kOwner, "min_wheel_speed",
          min_wheel_speed, "(-inf, 0]");
  Require(max_wheel_speed > 0 && std::isfinite(max_wheel_speed), kOwner, "max_wheel_speed",
          max_wheel_speed, "(0, inf)");
  Require(encoder_noise >= 0 && std::isfinite(encoder_noise), kOwner, "encoder_noise",
          encoder_noise, "[0, inf)");
  Require(watchdog_timeout > 0 && std::isfinite(watchdog_timeout), kOwner, "watchdog_timeout",
          watchdog_timeout, "(0, inf)");
  Require(max_valid_for_ms >= 1, kOwner, "max_valid_for_ms", max_valid_for_ms, "[1, 2^32)");
}

Firmware::Firmware(const RobotParams& params) : params_(params) { params_.Validate(); }

Verdict Firmware::Receive(const Command& c, double now, std::string* why) {
  std::string reason;
  for (const std::string& r : {CheckField("a_f", c.a_f, params_.reject_acceleration),
                               CheckField("a_r", c.a_r, params_.reject_acceleration),
                               CheckField("delta_f", c.delta_f, params_.max_steering),
                               CheckField("delta_r", c.delta_r, params_.max_steering)}) {
    if (reason.empty()) reason = r;
  }
  if (reason.empty() && (c.valid_for_ms < 1 || c.valid_for_ms > params_.max_valid_for_ms)) {
    reason = "valid_for_ms = " + std::to_string(c.valid_for_ms) + " is outside [1, " +
             std::to_string(params_.max_valid_for_ms) + "]";
  }
  if (!reason.empty()) {
    ++invalid_;
    if (why) *why = "command " + std::to_string(c.seq) + ": " + reason;
    return Verdict::kInvalid;
  }
  const std::uint64_t last_seq = last_ ? last_->seq : 0;
  if (c.seq <= last_seq) {
    ++stale_;
    if (why) {
      *why = "command " + std::to_string(c.seq) + " is not newer than " + std::to_string(last_seq);
    }
    return Verdict::kStale;
  }
  if (last_) longest_gap_ = std::max(longest_gap_, now - last_receipt_);
  last_ = c;
  last_receipt_ = now;
  mode_ = Mode::kDriving;
  ++applied_;
  return Verdict::kApplied;
}

Verdict Firmware::ReceiveNewest(std::span<const Command> batch, double now, std::string* why) {
  if (batch.empty()) return Verdict::kSuperseded;
  superseded_ += static_cast<int>(batch.size()) - 1;
  return Receive(Newest(batch), now, why);
}

ActuatorDemand Firmware::Demand(double now) {
  ActuatorDemand d;
  if (!last_) {
    mode_ = Mode::kIdle;
    return d;  // holding still
  }
  const double age = now - last_receipt_;
  if (age >= params_.watchdog_timeout) {
    mode_ = Mode::kWatchdogBraking;
    d.mode = mode_;
    return d;
  }
  mode_ = Mode::kDriving;
  d.mode = mode_;
  d.brake = false;
  if (age < last_->valid_for_ms * 1e-3) {
    d.a_f = last_->a_f;
    d.a_r = last_->a_r;
    d.hold_steering = false;
    d.delta_f = last_->delta_f;
    d.delta_r = last_->delta_r;
  }
  return d;
}

double Firmware::LongestCommandGap(double now) const {
  if (!last_) return 0.0;
  return std::max(longest_gap_, now - last_receipt_);
}

SimRobot::SimRobot(std::string id, const RobotParams& params, const controller::Pose2& start,
                   double clock_offset, std::uint64_t seed, double battery)
    : id_(std::move(id)),
      params_(params),
      clock_offset_(clock_offset),
      firmware_(params),
      battery_(battery),
      rng_(seed),
      noise_(0.0, params.encoder_noise) {
  if (id_.empty()) throw std::invalid_argument("SimRobot: empty robot id");
  if (!std::isfinite(start.x) || !std::isfinite(start.y) || !std::isfinite(start.heading)) {
    throw std::invalid_argument("SimRobot " + id_ + ": non-finite start pose");
  }
  x_ << start.x, start.y, start.heading, 0.0, 0.0;
}

void SimRobot::Deliver(std::vector<Command> batch, double receipt) {
  pending_.push_back({std::max(receipt, time_), std::move(batch)});
}

std::vector<SimRobot::Delivery> SimRobot::Advance(double t) {
  std::vector<Delivery> deliveries;
  std::stable_sort(pending_.begin(), pending_.end(),
                   [](const Pending& a, const Pending& b) { return a.receipt < b.receipt; });
  std::size_t next = 0;
  // Whole sub-steps up to t (with a tolerance, so that 10 ms ticks make 10 steps each).
  while (time_ + kSubstep <= t + 1e-9) {
    while (next < pending_.size() && pending_[next].receipt <= time_ + 1e-12) {
      Delivery d{Verdict::kSuperseded, {}, 0};
      if (!pending_[next].batch.empty()) d.seq = Newest(pending_[next].batch).seq;
      d.verdict = firmware_.ReceiveNewest(pending_[next].batch, Clock(time_), &d.why);
      deliveries.push_back(std::move(d));
      ++next;
    }
    Substep();
  }
  pending_.erase(pending_.begin(), pending_.begin() + static_cast<std::ptrdiff_t>(next));
  return deliveries;
}

void SimRobot::Substep() {
  const double h = kSubstep;
  const ActuatorDemand demand = firmware_.Demand(Clock(time_));
  double a[2];
  const double v[2] = {x_(controller::kVf), x_(controller::kVr)};
  for (int i = 0; i < 2; ++i) {
    if (demand.brake) {
      // To exactly zero, at most the emergency deceleration.
      a[i] = -std::clamp(v[i] / h, -params_.emergency_deceleration, params_.emergency_deceleration);
    } else {
      const double commanded = i == 0 ? demand.a_f : demand.a_r;
      a[i] = std::clamp(commanded, -params_.max_acceleration, params_.max_acceleration);
      a[i] = std::clamp(a[i], (params_.min_wheel_speed - v[i]) / h,
                        (params_.max_wheel_speed - v[i]) / h);
    }
  }
  if (!demand.brake && !demand.hold_steering) {
    const double step = params_.steering_rate * h;
    const double target_f = std::clamp(demand.delta_f, -params_.max_steering, params_.max_steering);
    const double target_r = std::clamp(demand.delta_r, -params_.max_steering, params_.max_steering);
    delta_f_ += std::clamp(target_f - delta_f_, -step, step);
    delta_r_ += std::clamp(target_r - delta_r_, -step, step);
  }
  controller::Input u;
  u << a[0], a[1], delta_f_, delta_r_;
  const double x0 = x_(controller::kX), y0 = x_(controller::kY);
  x_ = controller::IntegrateRk4(params_.geometry, x_, u, h, 1);
  // Round-off must not push a wheel past its limits or through zero when braking.
  for (int i = 0; i < 2; ++i) {
    const int k = i == 0 ? controller::kVf : controller::kVr;
    if (demand.brake && v[i] * x_(k) <= 0.0) x_(k) = 0.0;
    x_(k) = std::clamp(x_(k), params_.min_wheel_speed, params_.max_wheel_speed);
  }
  const double moved = std::hypot(x_(controller::kX) - x0, x_(controller::kY) - y0);
  distance_ += moved;
  battery_ = std::max(0.0, battery_ - 1e-5 * h - 1e-4 * moved);
  time_ += h;
}

controller::Pose2 SimRobot::pose() const {
  return {x_(controller::kX), x_(controller::kY), controller::WrapAngle(x_(controller::kTheta))};
}

OdometryReading SimRobot::Measure() {
  OdometryReading r;
  r.stamp = Clock(time_);
  const bool noisy = params_.encoder_noise > 0.0;
  r.v_f = v_f() + (noisy ? noise_(rng_) : 0.0);
  r.v_r = v_r() + (noisy ? noise_(rng_) : 0.0);
  r.delta_f = delta_f_;
  r.delta_r = delta_r_;
  r.mode = firmware_.mode();
  r.battery = battery_;
  if (const auto& last = firmware_.last_command()) {
    r.last_command_seq = last->seq;
    r.last_command_applied = firmware_.last_applied_time();
  }
  return r;
}

RobotSpec ParseRobotSpec(std::string_view text) {
  const std::string quoted = "--robot '" + std::string(text) + "'";
  const auto eq = text.find('=');
  const auto at = text.find('@', eq == std::string_view::npos ? 0 : eq);
  if (eq == std::string_view::npos || at == std::string_view::npos) {
    throw std::invalid_argument(quoted + ": expected ID=KIND@PLACE, e.g. robot_1=bed@parking_01");
  }
  RobotSpec spec;
  spec.id = std::string(text.substr(0, eq));
  spec.place = std::string(text.substr(at + 1));
  if (spec.id.empty()) throw std::invalid_argument(quoted + ": empty robot id");
  if (spec.id.size() > 64) {
    throw std::invalid_argument(quoted + ": robot id '" + spec.id + "' is " +
                                std::to_string(spec.id.size()) + " characters, more than 64");
  }
  if (spec.place.empty()) throw std::invalid_argument(quoted + ": no place after '@'");
  try {
    spec.kind = ParseRobotKind(text.substr(eq + 1, at - eq - 1));
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(quoted + ": " + e.what());
  }
  return spec;
}

std::vector<RobotSetup> PlanRobots(const map::Facility& facility, int count,
                                   std::span<const RobotSpec> specs) {
  std::vector<RobotSetup> robots;
  std::set<std::string> ids, places;
  for (const RobotSpec& spec : specs) {
    const map::Place* place = facility.FindPlace(spec.place);
    if (!place) {
      throw std::invalid_argument("robot '" + spec.id + "': unknown place '" + spec.place +
                                  "' in facility '" + facility.name +
                                  "' (`wardfleet map places` lists them)");
    }
    if (!ids.insert(spec.id).second) {
      throw std::invalid_argument("robot id '" + spec.id + "' is given twice");
    }
    if (!places.insert(place->name).second) {
      throw std::invalid_argument("robot '" + spec.id + "': place '" + place->name +
                                  "' already has a robot");
    }
    robots.push_back({spec.id, RobotParams::Of(spec.kind), place->name, place->pose,
                      facility.SeenByIsn(controller::Vec2(place->pose.x, place->pose.y))});
  }
  const int wanted = count >= 0 ? count : (specs.empty() ? 3 : static_cast<int>(specs.size()));
  if (wanted < static_cast<int>(robots.size())) {
    throw std::invalid_argument("--robots " + std::to_string(count) + " is fewer than the " +
                                std::to_string(robots.size()) + " robots given with --robot");
  }
  // Free places, in tiers, each in file order: where an ISN sees the robot (the server localises
  // a robot only from detections) before where none does; outside the rooms (or at a lift lobby)
  // before inside them (a robot must leave a room first); parking and chargers before the rest.
  const auto tier = [&](const map::Place& p) {
    const bool depot = p.kind == map::PlaceKind::kParking || p.kind == map::PlaceKind::kCharger;
    const bool outside = p.room.empty() || p.kind == map::PlaceKind::kElevatorLobby;
    return (facility.SeenByIsn(controller::Vec2(p.pose.x, p.pose.y)) ? 0 : 4) + (outside ? 0 : 2) +
           (depot ? 0 : 1);
  };
  std::vector<const map::Place*> free;
  for (const map::Place& p : facility.places) {
    if (!places.count(p.name)) free.push_back(&p);
  }
  std::stable_sort(free.begin(), free.end(),
                   [&](const map::Place* a, const map::Place* b) { return tier(*a) < tier(*b); });
  std::size_t next_place = 0;
  for (int n = 1; static_cast<int>(robots.size()) < wanted; ++n) {
    const std::string id = "robot_" + std::to_string(n);
    if (ids.count(id)) continue;
    if (next_place >= free.size()) {
      throw std::invalid_argument("facility '" + facility.name + "' has " +
                                  std::to_string(facility.places.size()) + " places, too few for " +
                                  std::to_string(wanted) + " robots");
    }
    const map::Place* place = free[next_place++];
    const RobotKind kind = (n - 1) % 3 == 1 ? RobotKind::kCart : RobotKind::kBed;
    ids.insert(id);
    robots.push_back({id, RobotParams::Of(kind), place->name, place->pose,
                      facility.SeenByIsn(controller::Vec2(place->pose.x, place->pose.y))});
  }
  return robots;
}

}  // namespace wardfleet::sim
