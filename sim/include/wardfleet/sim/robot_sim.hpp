#pragma once
// A simulated robot for `wardfleet sim` (docs/sim.md): the firmware that takes the server's
// commands (validity, ordering, the watchdog) and the plant it drives (the rigid-body model of
// controller/model.hpp with actuator limits and encoder noise). Deterministic and free of DDS and
// clocks: every time is an argument. Times are seconds; the firmware's are on the robot's own
// clock, the plant's on the simulator's process clock (SimRobot converts with the robot's clock
// offset).

#include <cstdint>
#include <optional>
#include <random>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "wardfleet/controller/geometry.hpp"
#include "wardfleet/controller/robot_catalogue.hpp"
#include "wardfleet/controller/settings.hpp"
#include "wardfleet/controller/types.hpp"
#include "wardfleet/map/facility.hpp"

namespace wardfleet::sim {

// The kinds are the catalogue's (controller/robot_catalogue.hpp).
using controller::ParseRobotKind;
using controller::RobotKind;
using controller::ToString;

/// What the firmware is doing (a subset of the IDL's RobotMode).
enum class Mode { kIdle, kDriving, kWatchdogBraking };
/// "idle", "driving", "watchdog_braking".
std::string_view ToString(Mode mode);
/// The inverse of ToString; std::nullopt for an unknown name.
std::optional<Mode> ParseMode(std::string_view text);

/// A robot's physical and firmware parameters.
struct RobotParams {
  RobotKind kind = RobotKind::kBed;
  controller::VehicleGeometry geometry;  ///< footprint and l_f, l_r
  /// m/s^2, > 0: what the watchdog brakes both wheels at. It may exceed the MPC's comfort limit.
  double emergency_deceleration = 1.5;
  double max_acceleration = 1.0;  ///< m/s^2, > 0: commanded |a_f|, |a_r| are clamped to it
  /// m/s^2, >= max_acceleration: a commanded |a| above it is not clamped but rejected (a broken
  /// sender, not a controller at its limit).
  double reject_acceleration = 10.0;
  double steering_rate = 2.6;                ///< rad/s, > 0: 0.26 rad per 0.1 s
  double max_steering = 1.5707963267948966;  ///< rad, (0, pi/2]: |delta| limit; above: rejected
  /// m/s, <= 0. The catalogue's robots (either_end_leads) drive backwards as fast as forwards:
  /// -max_wheel_speed. The controller keeps its own bound (Eq. 25's eta_min, -0.1 m/s) for the
  /// end that leads.
  double min_wheel_speed = -0.1;
  /// Its drive modules are alike at both ends: it says so in its RobotInfo (either_end_leads).
  bool either_end_leads = false;
  double max_wheel_speed = 1.4;            ///< m/s, > 0
  double encoder_noise = 0.01;             ///< m/s, >= 0: standard deviation of measured speeds
  double watchdog_timeout = 0.3;           ///< s, > 0: brake this long after the last valid command
  std::uint32_t max_valid_for_ms = 10000;  ///< a command's valid_for_ms in [1, this], else rejected

  /// The catalogue's robot of `kind` (controller::Spec: geometry and emergency braking) with
  /// this struct's firmware defaults.
  static RobotParams Of(RobotKind kind);
  static RobotParams Bed() { return Of(RobotKind::kBed); }
  static RobotParams Cart() { return Of(RobotKind::kCart); }
  /// Throws std::invalid_argument naming the field and value.
  void Validate() const;
};

/// A ControlCommand as the firmware sees it.
struct Command {
  std::uint64_t seq = 0;
  double a_f = 0.0;      ///< m/s^2
  double a_r = 0.0;      ///< m/s^2
  double delta_f = 0.0;  ///< rad
  double delta_r = 0.0;  ///< rad
  std::uint32_t valid_for_ms = 0;
};

enum class Verdict {
  kApplied,     ///< in force from its receipt
  kStale,       ///< seq not greater than the last applied one: discarded
  kInvalid,     ///< a non-finite or out-of-range field: rejected
  kSuperseded,  ///< a newer command came in the same batch: never applied (no backlog replay)
};

/// What the firmware asks of the drives for one instant.
struct ActuatorDemand {
  Mode mode = Mode::kIdle;
  /// Brake both wheels to a standstill at the emergency deceleration (watchdog), or hold a
  /// standstill (idle); a_f, a_r are then unused.
  bool brake = true;
  double a_f = 0.0;  ///< m/s^2, before the actuators' clamp
  double a_r = 0.0;
  /// Steering targets; when hold_steering, the drives keep the angles they have.
  bool hold_steering = true;
  double delta_f = 0.0;
  double delta_r = 0.0;
};

/// The robot's command handling, as real firmware does it. Times: seconds on the robot's clock.
///
/// - A command is in force from its receipt for valid_for_ms (on this clock), or until a newer one.
/// - Only commands whose seq is greater than the last applied one are applied; others are counted
///   (stale) and dropped. Of a batch taken at once only the newest is considered: no replay of a
///   backlog after a reconnect.
/// - A command with a non-finite field, |a| > reject_acceleration, |delta| > max_steering or
///   valid_for_ms outside [1, max_valid_for_ms] is rejected (counted), with the reason.
/// - After a command's validity ends the wheels get no acceleration (speeds and steering held).
/// - Watchdog: watchdog_timeout after the receipt of the last valid command (a validity longer
///   than that is cut short by it), the robot brakes at its emergency deceleration to a standstill
///   with its steering held, in kWatchdogBraking, until a new valid command puts it back in
///   kDriving.
/// - Before its first command the robot is kIdle, holding still.
class Firmware {
 public:
  /// Throws std::invalid_argument for bad params.
  explicit Firmware(const RobotParams& params);

  /// Takes one command received at `now`. `why`, when given, gets the reason of a rejection.
  Verdict Receive(const Command& command, double now, std::string* why = nullptr);
  /// Takes a batch received at once: the newest (highest seq) is Received, the others are
  /// superseded. Returns the newest one's verdict; an empty batch is kSuperseded.
  Verdict ReceiveNewest(std::span<const Command> batch, double now, std::string* why = nullptr);
  /// What the drives should do at `now` (and the mode, updated).
  ActuatorDemand Demand(double now);

  Mode mode() const { return mode_; }
  /// The last command applied; nullopt before the first.
  const std::optional<Command>& last_command() const { return last_; }
  /// When the last applied command was received (robot clock); meaningful once last_command().
  double last_applied_time() const { return last_receipt_; }
  /// The longest time between the receipts of two consecutive valid commands, counting the current
  /// wait since the last one; 0 before the first command.
  double LongestCommandGap(double now) const;

  int applied() const { return applied_; }
  int stale() const { return stale_; }
  int invalid() const { return invalid_; }
  int superseded() const { return superseded_; }

 private:
  RobotParams params_;
  Mode mode_ = Mode::kIdle;
  std::optional<Command> last_;
  double last_receipt_ = 0.0;
  double longest_gap_ = 0.0;
  int applied_ = 0, stale_ = 0, invalid_ = 0, superseded_ = 0;
};

/// What the robot reports in its odometry.
struct OdometryReading {
  double stamp = 0.0;  ///< s, robot clock
  double v_f = 0.0;    ///< m/s, measured (encoder noise)
  double v_r = 0.0;
  double delta_f = 0.0;  ///< rad, measured
  double delta_r = 0.0;
  Mode mode = Mode::kIdle;
  double battery = 1.0;  ///< [0, 1]
  std::uint64_t last_command_seq = 0;
  double last_command_applied = 0.0;  ///< s, robot clock; 0 before the first command
};

/// One robot: its firmware and its plant, on its own clock (process time + clock_offset).
///
/// The plant integrates controller::IntegrateRk4 (rigid body) in 1 ms sub-steps with the inputs
/// the firmware and the actuators give: accelerations clamped to max_acceleration and to what keeps
/// the wheel speeds in [min_wheel_speed, max_wheel_speed]; steering moving towards its target at
/// steering_rate and clamped to max_steering; braking at emergency_deceleration to exactly zero.
/// The battery drains linearly (1e-5 per second plus 1e-4 per metre driven).
class SimRobot {
 public:
  static constexpr double kSubstep = 0.001;  ///< s

  /// Throws std::invalid_argument for bad params, an empty id or a non-finite start pose.
  SimRobot(std::string id, const RobotParams& params, const controller::Pose2& start,
           double clock_offset, std::uint64_t seed, double battery = 1.0);

  const std::string& id() const { return id_; }
  const RobotParams& params() const { return params_; }
  double clock_offset() const { return clock_offset_; }
  /// The robot's clock at process time t.
  double Clock(double t) const { return t + clock_offset_; }
  double time() const { return time_; }  ///< s, process clock: how far the plant has run

  /// Queues a batch of commands received at process time `receipt` (>= time()); the firmware
  /// takes it (ReceiveNewest) at the sub-step of its receipt during the next Advance.
  void Deliver(std::vector<Command> batch, double receipt);
  /// Runs the plant to process time `t` in kSubstep steps. Returns the verdicts and reasons of the
  /// batches it delivered to the firmware, in order.
  struct Delivery {
    Verdict verdict;
    std::string why;
    std::uint64_t seq;
  };
  std::vector<Delivery> Advance(double t);

  controller::Pose2 pose() const;
  double v_f() const { return x_(controller::kVf); }
  double v_r() const { return x_(controller::kVr); }
  double delta_f() const { return delta_f_; }
  double delta_r() const { return delta_r_; }
  double battery() const { return battery_; }
  double distance_driven() const { return distance_; }
  const Firmware& firmware() const { return firmware_; }
  /// The odometry message now: measured wheel speeds with encoder noise (from the robot's own
  /// seeded generator), steering angles, mode, battery, the command echo.
  OdometryReading Measure();

 private:
  void Substep();

  std::string id_;
  RobotParams params_;
  double clock_offset_;
  Firmware firmware_;
  controller::State x_;
  double delta_f_ = 0.0, delta_r_ = 0.0;
  double time_ = 0.0;
  double battery_;
  double distance_ = 0.0;
  struct Pending {
    double receipt;
    std::vector<Command> batch;
  };
  std::vector<Pending> pending_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> noise_;
};

/// A robot asked for on the command line: ID=KIND@PLACE.
struct RobotSpec {
  std::string id;
  RobotKind kind = RobotKind::kBed;
  std::string place;
};
/// Parses "ID=KIND@PLACE" (KIND bed or cart); throws std::invalid_argument naming the text and
/// what is wrong (an empty or over-64-character id, an unknown kind, no place).
RobotSpec ParseRobotSpec(std::string_view text);

/// A robot placed in the ward.
struct RobotSetup {
  std::string id;
  RobotParams params;
  std::string place;
  controller::Pose2 start;
  /// Whether an ISN sees the start (Facility::SeenByIsn): a server localises no robot that
  /// starts where none does.
  bool seen = true;
};
/// The robots of a run: `specs` as given (each place must exist in the facility), then default
/// robots up to `count` in all (count < 0: as many as specs, or 3 when there are none): ids
/// robot_1, robot_2, ... not already taken, kinds bed, cart, bed, bed, cart, bed, ... (cart at
/// every third from the second), each at a distinct place not yet taken, chosen in this order:
/// places an ISN sees before places none sees, then outside the rooms (or a lift lobby) before
/// inside them, then parking and chargers before the rest, then file order. Throws
/// std::invalid_argument naming an unknown place (with the closest names), a repeated id or place,
/// or too few free places.
std::vector<RobotSetup> PlanRobots(const map::Facility& facility, int count,
                                   std::span<const RobotSpec> specs);

}  // namespace wardfleet::sim
