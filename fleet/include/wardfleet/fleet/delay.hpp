#pragma once
// Command delay from the echoes in each robot's odometry (docs/server.md, "Delay"), without
// synchronised clocks.
//
// The server remembers when, on its own clock, it published each command (seq). A robot's
// odometry echoes the last command it applied (last_command_seq) and when, on the robot's clock
// (last_command_applied_ns); the odometry's own stamp (stamp_ns) is on the same clock, so
// age = stamp_ns - applied_ns is how long before the odometry was sent the command was applied,
// whatever the offset between the clocks. When the echo of seq N is first seen at server time
// t_seen:
//
//   t_seen - t_published(N) = downlink + (robot's wait before applying) + age + uplink
//   sample = (t_seen - t_published(N) - age) / 2
//
// i.e. half the round trip with the robot's own share (age) taken out: the one-way delay when the
// two directions are alike. The estimate is the median of the last `window` samples (robust to a
// late packet or a retransmission). Deterministic: times are arguments.

#include <cstdint>
#include <deque>
#include <map>
#include <optional>

namespace wardfleet::fleet {

class DelayEstimator {
 public:
  /// `window`: samples the median is taken over; `remembered`: publications kept (older ones are
  /// forgotten, and an echo of them gives no sample).
  explicit DelayEstimator(std::size_t window = 20, std::size_t remembered = 64);

  /// Command `seq` was published at `t` (server s).
  void Published(std::uint64_t seq, double t);
  /// Odometry seen at `t_seen` (server s) echoes `seq`, applied `age` seconds before the odometry
  /// was stamped. Returns the new sample when this is the first echo of a remembered seq,
  /// std::nullopt otherwise (seq 0, a repeat, an unknown or forgotten seq, a negative age).
  std::optional<double> OnEcho(std::uint64_t seq, double age, double t_seen);

  /// s; the median of the last samples; std::nullopt before the first.
  std::optional<double> delay() const;
  std::size_t samples() const { return samples_.size(); }
  long total_samples() const { return total_; }

 private:
  std::size_t window_;
  std::size_t remembered_;
  std::map<std::uint64_t, double> published_;  // seq -> t
  std::uint64_t last_echoed_ = 0;
  std::deque<double> samples_;
  long total_ = 0;
};

}  // namespace wardfleet::fleet
