#pragma once
// Checks of every message the server takes in (docs/server.md, "Validation"): a message with a
// non-finite or out-of-range field is dropped before anything uses it. Each check returns the
// first offending field and why, so that the caller can count drops by reason and log them.

#include <optional>
#include <string>

#include "wardfleet/proto/topics.hpp"

namespace wardfleet::server {

/// Why a message was rejected: `field` names the field as the IDL spells it (a sequence element
/// with its index, "detections[3].x"), `reason` what is wrong with its value.
struct Invalid {
  std::string field;
  std::string reason;
  /// "<field>: <reason>".
  std::string ToString() const { return field + ": " + reason; }
};

/// Limits the checks use (SI units). A value outside them is physically impossible for the
/// robots and sensors of a ward, so the message is taken to be corrupt.
struct ValidationLimits {
  double max_wheel_speed = 5.0;      ///< m/s, |v_f|, |v_r|
  double max_steering = 3.2;         ///< rad, |delta_f|, |delta_r| (a little over pi)
  double max_coordinate = 1.0e4;     ///< m, |x|, |y|, |z| of positions and points
  double max_extent = 30.0;          ///< m, lengths and widths of robots and detected boxes
  double max_variance = 100.0;       ///< m^2, a detection's position variances
  double max_deceleration = 20.0;    ///< m/s^2, a robot's emergency deceleration
};

std::optional<Invalid> Check(const wardfleet_msg_RobotInfo& msg, const ValidationLimits& limits = {});
std::optional<Invalid> Check(const wardfleet_msg_RobotOdometry& msg,
                             const ValidationLimits& limits = {});
/// Every detection of the frame is checked; one bad detection rejects the whole frame (the ISN
/// that produced it cannot be trusted for that frame).
std::optional<Invalid> Check(const wardfleet_msg_IsnDetections& msg,
                             const ValidationLimits& limits = {});
std::optional<Invalid> Check(const wardfleet_msg_IsnCloud& msg, const ValidationLimits& limits = {});
std::optional<Invalid> Check(const wardfleet_msg_FleetState& msg,
                             const ValidationLimits& limits = {});
/// Job requests and commands (docs/jobs.md, "The DDS interface"): ids, actor and places not empty,
/// enums within their IDL range, booleans 0 or 1, a time present only with its flag and then
/// finite (Unix s in [0, 1e11]). What a request means (an unknown place, a passed deadline) is the
/// job manager's check, not this one.
std::optional<Invalid> Check(const wardfleet_msg_JobRequest& msg,
                             const ValidationLimits& limits = {});
std::optional<Invalid> Check(const wardfleet_msg_JobCommand& msg,
                             const ValidationLimits& limits = {});
/// What the clients read.
std::optional<Invalid> Check(const wardfleet_msg_JobReply& msg,
                             const ValidationLimits& limits = {});
std::optional<Invalid> Check(const wardfleet_msg_JobStatus& msg,
                             const ValidationLimits& limits = {});
std::optional<Invalid> Check(const wardfleet_msg_FleetAlarm& msg,
                             const ValidationLimits& limits = {});

}  // namespace wardfleet::server
