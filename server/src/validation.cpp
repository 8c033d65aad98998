#include "wardfleet/server/validation.hpp"

#include <cmath>
#include <cstdio>
#include <cstring>
#include <string_view>
#include <type_traits>

#include "wardfleet/proto/dds.hpp"

namespace wardfleet::server {

namespace {

std::string Num(double v) {
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

// A finite value within [lo, hi], else why not.
std::optional<std::string> Range(double v, double lo, double hi) {
  if (std::isnan(v)) return "is NaN";
  if (std::isinf(v)) return std::string("is ") + (v > 0 ? "+inf" : "-inf");
  if (v < lo || v > hi) return "is " + Num(v) + ", outside [" + Num(lo) + ", " + Num(hi) + "]";
  return std::nullopt;
}

// A finite value in (0, hi].
std::optional<std::string> Positive(double v, double hi) {
  if (auto r = Range(v, 0.0, hi)) return r;
  if (v <= 0.0) return "is " + Num(v) + ", not positive";
  return std::nullopt;
}

// An enum field as the integer that came off the wire. A sender can put any value there, and
// loading one outside the enumerators as the enum type is undefined behaviour (UBSan's -fsanitize=
// enum flags it), so the bytes are read as the underlying integer and only that is compared.
template <typename Enum>
long long Raw(const Enum& field) {
  std::underlying_type_t<Enum> raw;
  static_assert(sizeof raw == sizeof field);
  std::memcpy(&raw, &field, sizeof raw);
  return static_cast<long long>(raw);
}

std::optional<Invalid> Field(std::string field, std::optional<std::string> why) {
  if (!why) return std::nullopt;
  return Invalid{std::move(field), std::move(*why)};
}

std::optional<Invalid> Id(std::string field, const char (&id)[proto::kMaxIdLength + 1]) {
  // The id must be NUL-terminated within its 65 bytes and not empty.
  bool terminated = false;
  for (char c : id) {
    if (c == '\0') {
      terminated = true;
      break;
    }
  }
  if (!terminated) return Invalid{std::move(field), "is not NUL-terminated"};
  if (id[0] == '\0') return Invalid{std::move(field), "is empty"};
  return std::nullopt;
}

// A bounded text field (char[N + 1]): NUL-terminated within its array; may be empty.
template <std::size_t N>
std::optional<Invalid> Text(std::string field, const char (&text)[N]) {
  for (char c : text) {
    if (c == '\0') return std::nullopt;
  }
  return Invalid{std::move(field), "is not NUL-terminated"};
}

// A boolean as the byte that came off the wire (loading one other than 0 or 1 as bool is UB).
std::optional<Invalid> Bool(std::string field, const bool& b) {
  unsigned char raw;
  static_assert(sizeof raw == sizeof b);
  std::memcpy(&raw, &b, sizeof raw);
  if (raw > 1) return Invalid{std::move(field), "is " + std::to_string(raw) + ", not a boolean"};
  return std::nullopt;
}

// An enum's wire value (Raw) within [lo, hi], its enumerators' range.
std::optional<Invalid> Enum(std::string field, long long value, long long lo, long long hi,
                            const char* type) {
  if (value >= lo && value <= hi) return std::nullopt;
  return Invalid{std::move(field), "is " + std::to_string(value) + ", not a " + type};
}

// An optional time (Unix s): finite and within [0, 1e11] when present.
// A Unix time in [0, 1e11] s, or with `relative` an offset from the job's submission in
// [-1e9, 1e9] s (about 31 years either way).
std::optional<Invalid> OptionalTime(const std::string& flag, const bool& has,
                                    const std::string& relative_flag, const bool& relative,
                                    const std::string& field, double t) {
  if (auto b = Bool(flag, has)) return b;
  if (auto b = Bool(relative_flag, relative)) return b;
  if (!has) return std::nullopt;
  return relative ? Field(field, Range(t, -1.0e9, 1.0e9)) : Field(field, Range(t, 0.0, 1.0e11));
}
// A Unix time in [0, 1e11] s (a job's status: its times are resolved).
std::optional<Invalid> OptionalTime(const std::string& flag, const bool& has,
                                    const std::string& field, double t) {
  static constexpr bool kAbsolute = false;
  return OptionalTime(flag, has, flag, kAbsolute, field, t);
}

#define WARDFLEET_CHECK(expr)            \
  do {                                   \
    if (auto invalid = (expr)) return invalid; \
  } while (false)

}  // namespace

std::optional<Invalid> Check(const wardfleet_msg_RobotInfo& m, const ValidationLimits& lim) {
  WARDFLEET_CHECK(Id("robot_id", m.robot_id));
  if (const long long kind = Raw(m.kind);
      kind != wardfleet_msg_ROBOT_BED && kind != wardfleet_msg_ROBOT_CART) {
    return Invalid{"kind", "is " + std::to_string(kind) + ", not a RobotKind"};
  }
  WARDFLEET_CHECK(Field("length", Positive(m.length, lim.max_extent)));
  WARDFLEET_CHECK(Field("width", Positive(m.width, lim.max_extent)));
  WARDFLEET_CHECK(Field("l_f", Positive(m.l_f, lim.max_extent)));
  WARDFLEET_CHECK(Field("l_r", Positive(m.l_r, lim.max_extent)));
  WARDFLEET_CHECK(
      Field("emergency_deceleration", Positive(m.emergency_deceleration, lim.max_deceleration)));
  return std::nullopt;
}

std::optional<Invalid> Check(const wardfleet_msg_RobotOdometry& m, const ValidationLimits& lim) {
  WARDFLEET_CHECK(Id("robot_id", m.robot_id));
  if (m.stamp_ns < 0) return Invalid{"stamp_ns", "is " + std::to_string(m.stamp_ns) + ", negative"};
  WARDFLEET_CHECK(Field("v_f", Range(m.v_f, -lim.max_wheel_speed, lim.max_wheel_speed)));
  WARDFLEET_CHECK(Field("v_r", Range(m.v_r, -lim.max_wheel_speed, lim.max_wheel_speed)));
  WARDFLEET_CHECK(Field("delta_f", Range(m.delta_f, -lim.max_steering, lim.max_steering)));
  WARDFLEET_CHECK(Field("delta_r", Range(m.delta_r, -lim.max_steering, lim.max_steering)));
  if (const long long mode = Raw(m.mode);
      mode < wardfleet_msg_MODE_IDLE || mode > wardfleet_msg_MODE_ERROR) {
    return Invalid{"mode", "is " + std::to_string(mode) + ", not a RobotMode"};
  }
  WARDFLEET_CHECK(Field("battery", Range(m.battery, 0.0, 1.0)));
  if (m.last_command_seq > 0) {
    if (m.last_command_applied_ns < 0) {
      return Invalid{"last_command_applied_ns",
                     "is " + std::to_string(m.last_command_applied_ns) + ", negative"};
    }
    if (m.last_command_applied_ns > m.stamp_ns) {
      return Invalid{"last_command_applied_ns",
                     "is " + std::to_string(m.last_command_applied_ns) +
                         ", later than stamp_ns " + std::to_string(m.stamp_ns)};
    }
  }
  return std::nullopt;
}

std::optional<Invalid> Check(const wardfleet_msg_IsnDetections& m, const ValidationLimits& lim) {
  WARDFLEET_CHECK(Id("isn_id", m.isn_id));
  if (m.stamp_ns < 0) return Invalid{"stamp_ns", "is " + std::to_string(m.stamp_ns) + ", negative"};
  if (m.detections._length > 0 && m.detections._buffer == nullptr) {
    return Invalid{"detections", "has a length but no buffer"};
  }
  for (uint32_t i = 0; i < m.detections._length; ++i) {
    const wardfleet_msg_Detection& d = m.detections._buffer[i];
    const std::string at = "detections[" + std::to_string(i) + "].";
    if (const long long cls = Raw(d.object_class);
        cls < wardfleet_msg_OBJECT_PERSON || cls > wardfleet_msg_OBJECT_OTHER) {
      return Invalid{at + "object_class", "is " + std::to_string(cls) + ", not an ObjectClass"};
    }
    WARDFLEET_CHECK(Field(at + "x", Range(d.x, -lim.max_coordinate, lim.max_coordinate)));
    WARDFLEET_CHECK(Field(at + "y", Range(d.y, -lim.max_coordinate, lim.max_coordinate)));
    WARDFLEET_CHECK(Field(at + "heading", Range(d.heading, -1.0e3, 1.0e3)));
    WARDFLEET_CHECK(Field(at + "length", Positive(d.length, lim.max_extent)));
    WARDFLEET_CHECK(Field(at + "width", Positive(d.width, lim.max_extent)));
    WARDFLEET_CHECK(Field(at + "cov_xx", Positive(d.cov_xx, lim.max_variance)));
    WARDFLEET_CHECK(Field(at + "cov_yy", Positive(d.cov_yy, lim.max_variance)));
    WARDFLEET_CHECK(Field(at + "cov_xy", Range(d.cov_xy, -lim.max_variance, lim.max_variance)));
    if (d.cov_xx * d.cov_yy - d.cov_xy * d.cov_xy <= 0.0) {
      return Invalid{at + "cov_xy", "is " + Num(d.cov_xy) +
                                        ": the covariance is not positive definite"};
    }
    // robot_id may be empty (not a robot), but it must be terminated.
    bool terminated = false;
    for (char c : d.robot_id) terminated = terminated || c == '\0';
    if (!terminated) return Invalid{at + "robot_id", "is not NUL-terminated"};
    for (uint32_t j = 0; j < i && d.robot_id[0] != '\0'; ++j) {
      if (std::string_view(m.detections._buffer[j].robot_id) == std::string_view(d.robot_id)) {
        return Invalid{at + "robot_id", "'" + std::string(d.robot_id) + "' repeats detections[" +
                                            std::to_string(j) + "]"};
      }
    }
  }
  return std::nullopt;
}

std::optional<Invalid> Check(const wardfleet_msg_IsnCloud& m, const ValidationLimits& lim) {
  WARDFLEET_CHECK(Id("isn_id", m.isn_id));
  if (m.stamp_ns < 0) return Invalid{"stamp_ns", "is " + std::to_string(m.stamp_ns) + ", negative"};
  WARDFLEET_CHECK(Field("origin_x", Range(m.origin_x, -lim.max_coordinate, lim.max_coordinate)));
  WARDFLEET_CHECK(Field("origin_y", Range(m.origin_y, -lim.max_coordinate, lim.max_coordinate)));
  WARDFLEET_CHECK(Field("origin_z", Range(m.origin_z, -lim.max_coordinate, lim.max_coordinate)));
  if (m.points._length > 0 && m.points._buffer == nullptr) {
    return Invalid{"points", "has a length but no buffer"};
  }
  for (uint32_t i = 0; i < m.points._length; ++i) {
    const wardfleet_msg_Point3f& p = m.points._buffer[i];
    const std::string at = "points[" + std::to_string(i) + "].";
    WARDFLEET_CHECK(Field(at + "x", Range(p.x, -lim.max_coordinate, lim.max_coordinate)));
    WARDFLEET_CHECK(Field(at + "y", Range(p.y, -lim.max_coordinate, lim.max_coordinate)));
    WARDFLEET_CHECK(Field(at + "z", Range(p.z, -lim.max_coordinate, lim.max_coordinate)));
  }
  return std::nullopt;
}

std::optional<Invalid> Check(const wardfleet_msg_FleetState& m, const ValidationLimits& lim) {
  WARDFLEET_CHECK(Id("server_id", m.server_id));
  if (m.robots._length > 0 && m.robots._buffer == nullptr) {
    return Invalid{"robots", "has a length but no buffer"};
  }
  for (uint32_t i = 0; i < m.robots._length; ++i) {
    const wardfleet_msg_RobotState& r = m.robots._buffer[i];
    const std::string at = "robots[" + std::to_string(i) + "].";
    WARDFLEET_CHECK(Id(at + "robot_id", r.robot_id));
    WARDFLEET_CHECK(Field(at + "x", Range(r.x, -lim.max_coordinate, lim.max_coordinate)));
    WARDFLEET_CHECK(Field(at + "y", Range(r.y, -lim.max_coordinate, lim.max_coordinate)));
    WARDFLEET_CHECK(Field(at + "heading", Range(r.heading, -1.0e3, 1.0e3)));
    WARDFLEET_CHECK(Field(at + "speed", Range(r.speed, -lim.max_wheel_speed, lim.max_wheel_speed)));
  }
  return std::nullopt;
}

std::optional<Invalid> Check(const wardfleet_msg_JobRequest& m, const ValidationLimits&) {
  WARDFLEET_CHECK(Id("request_id", m.request_id));
  WARDFLEET_CHECK(Text("job_id", m.job_id));  // empty: the store assigns one
  WARDFLEET_CHECK(Enum("kind", Raw(m.kind), wardfleet_msg_JOB_PATIENT_TRANSFER,
                       wardfleet_msg_JOB_MATERIAL, "JobKind"));
  WARDFLEET_CHECK(Enum("priority", Raw(m.priority), wardfleet_msg_PRIORITY_ROUTINE,
                       wardfleet_msg_PRIORITY_STAT, "JobPriority"));
  // Empty ones are the job manager's to name ("no requester", "unknown place ''").
  WARDFLEET_CHECK(Text("requester", m.requester));
  WARDFLEET_CHECK(Text("pickup", m.pickup));
  WARDFLEET_CHECK(Text("dropoff", m.dropoff));
  WARDFLEET_CHECK(OptionalTime("has_earliest_start", m.has_earliest_start,
                               "earliest_start_relative", m.earliest_start_relative,
                               "earliest_start", m.earliest_start));
  WARDFLEET_CHECK(OptionalTime("has_deadline", m.has_deadline, "deadline_relative",
                               m.deadline_relative, "deadline", m.deadline));
  return std::nullopt;
}

std::optional<Invalid> Check(const wardfleet_msg_JobCommand& m, const ValidationLimits&) {
  WARDFLEET_CHECK(Id("command_id", m.command_id));
  const long long kind = Raw(m.kind);
  WARDFLEET_CHECK(Enum("kind", kind, wardfleet_msg_COMMAND_CANCEL,
                       wardfleet_msg_COMMAND_REMOVED, "JobCommandKind"));
  WARDFLEET_CHECK(Id("actor", m.actor));
  // A target names a job or a robot, except for the emergency stop (empty: the whole fleet) and
  // its release (none).
  if (kind == wardfleet_msg_COMMAND_EMERGENCY_STOP ||
      kind == wardfleet_msg_COMMAND_RELEASE_EMERGENCY) {
    WARDFLEET_CHECK(Text("target", m.target));
  } else {
    WARDFLEET_CHECK(Id("target", m.target));
  }
  return std::nullopt;
}

std::optional<Invalid> Check(const wardfleet_msg_JobReply& m, const ValidationLimits&) {
  WARDFLEET_CHECK(Id("request_id", m.request_id));
  WARDFLEET_CHECK(Bool("accepted", m.accepted));
  WARDFLEET_CHECK(Bool("created", m.created));
  WARDFLEET_CHECK(Text("job_id", m.job_id));
  WARDFLEET_CHECK(Enum("state", Raw(m.state), wardfleet_msg_JOB_QUEUED, wardfleet_msg_JOB_CANCELLED,
                       "JobState"));
  WARDFLEET_CHECK(Text("reason", m.reason));
  return std::nullopt;
}

std::optional<Invalid> Check(const wardfleet_msg_JobStatus& m, const ValidationLimits&) {
  WARDFLEET_CHECK(Id("job_id", m.job_id));
  WARDFLEET_CHECK(Text("server_id", m.server_id));
  WARDFLEET_CHECK(Enum("kind", Raw(m.kind), wardfleet_msg_JOB_PATIENT_TRANSFER,
                       wardfleet_msg_JOB_MATERIAL, "JobKind"));
  WARDFLEET_CHECK(Enum("priority", Raw(m.priority), wardfleet_msg_PRIORITY_ROUTINE,
                       wardfleet_msg_PRIORITY_STAT, "JobPriority"));
  WARDFLEET_CHECK(Enum("state", Raw(m.state), wardfleet_msg_JOB_QUEUED, wardfleet_msg_JOB_CANCELLED,
                       "JobState"));
  WARDFLEET_CHECK(Text("robot_id", m.robot_id));
  WARDFLEET_CHECK(Text("pickup", m.pickup));
  WARDFLEET_CHECK(Text("dropoff", m.dropoff));
  WARDFLEET_CHECK(Text("requester", m.requester));
  WARDFLEET_CHECK(Text("failure_reason", m.failure_reason));
  WARDFLEET_CHECK(Field("submitted_at", Range(m.submitted_at, 0.0, 1.0e11)));
  WARDFLEET_CHECK(
      OptionalTime("has_earliest_start", m.has_earliest_start, "earliest_start", m.earliest_start));
  WARDFLEET_CHECK(OptionalTime("has_deadline", m.has_deadline, "deadline", m.deadline));
  WARDFLEET_CHECK(Field("last_transition_at", Range(m.last_transition_at, 0.0, 1.0e11)));
  WARDFLEET_CHECK(Text("last_cause", m.last_cause));
  WARDFLEET_CHECK(Text("last_actor", m.last_actor));
  return std::nullopt;
}

std::optional<Invalid> Check(const wardfleet_msg_FleetAlarm& m, const ValidationLimits&) {
  WARDFLEET_CHECK(Id("alarm_id", m.alarm_id));
  WARDFLEET_CHECK(Text("server_id", m.server_id));
  WARDFLEET_CHECK(Field("raised_at", Range(m.raised_at, 0.0, 1.0e11)));
  WARDFLEET_CHECK(Text("robot_id", m.robot_id));
  WARDFLEET_CHECK(Text("job_id", m.job_id));
  WARDFLEET_CHECK(Text("what", m.what));
  WARDFLEET_CHECK(Bool("open", m.open));
  if (!m.open) WARDFLEET_CHECK(Field("closed_at", Range(m.closed_at, 0.0, 1.0e11)));
  WARDFLEET_CHECK(Text("closed_by", m.closed_by));
  return std::nullopt;
}

}  // namespace wardfleet::server
