#pragma once
// `wardfleet sim`: the simulated ward as its own DDS participant (docs/sim.md). Robots (firmware
// and plant, robot_sim.hpp), ceiling ISNs (detections and clouds) and people (people.hpp), in real
// time on the steady clock, talking to the server over the topics of proto/topics.hpp exactly as
// real ones would: RobotInfo and RobotOdometry out, ControlCommand in, IsnDetections and IsnCloud
// out. No pose is published: the server localises robots from detections and odometry.

#include <atomic>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "wardfleet/map/facility.hpp"
#include "wardfleet/sim/robot_sim.hpp"

namespace wardfleet::sim {

/// --silence-isn ID@SECONDS: the ISN stops publishing at that time (s after the start).
struct IsnSilence {
  std::string isn_id;
  double at = 0.0;
};
/// Parses "ID@SECONDS"; throws std::invalid_argument naming the text.
IsnSilence ParseIsnSilence(std::string_view text);

struct WardSimOptions {
  std::uint32_t domain = 0;  ///< DDS domain id
  /// Cyclone XML configuration for the domain (e.g. proto::LoopbackConfig); empty: CYCLONEDDS_URI
  /// or Cyclone's defaults.
  std::string dds_config;
  map::Facility facility;  ///< the ward
  int robots = -1;         ///< PlanRobots' count (-1: as many as robot_specs, or 3)
  std::vector<RobotSpec> robot_specs;
  int people = 2;          ///< >= 0
  std::uint64_t seed = 1;  ///< every random draw (clock offsets, noise, people, latencies)
  double duration = 0.0;   ///< s, > 0; 0: until stopped
  std::string truth_path;  ///< empty: no truth log
  std::vector<IsnSilence> silences;
  /// Pixels per side of each ISN's depth image for its cloud (IsnSensorSettings; 48 ISNs at 2 Hz
  /// on a shared machine: 40 gives about one return per 12 cm on the floor).
  int cloud_pixels = 40;
  double max_clock_offset = 30.0;  ///< s: each robot's clock is offset by U(-this, this)
};

/// Throws std::invalid_argument naming the option: a negative count, an unknown ISN in a silence,
/// a bad duration, what PlanRobots refuses.
void Validate(const WardSimOptions& options);

/// Runs the ward until `stop` becomes true or `duration` has passed; returns 0. Throws
/// std::invalid_argument for bad options (Validate), std::runtime_error when DDS fails or the truth
/// log cannot be written.
int RunWardSim(const WardSimOptions& options, const std::atomic<bool>& stop);

}  // namespace wardfleet::sim
